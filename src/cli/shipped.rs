//! The named experiments (`experiments/*.toml`) and the models (`models/`, the PR2 arm) that the
//! binary carries, so that it runs them from any folder.
//!
//! Shipped in the binary rather than found beside it: `cargo install --path .` copies the
//! binary alone into `~/.cargo/bin`, so nothing would be beside it, and the shipped files are
//! the ones the binary was built (and tested) with. `build.rs` lists them; each is
//! `include_bytes!`'d. MuJoCo compiles a model from a path (an MJCF's `<include>` and meshes
//! resolve beside it) and a run records the paths it read, so the tree is written out to a
//! folder named by its content, `$XDG_CACHE_HOME/sensorimotor/shipped-<version>-<hash>/` (else
//! `~/.cache/sensorimotor/`, else the temporary folder), laid out as the repository is:
//! `experiments/` beside `models/`, where the specs' `models/pr2_right_arm.xml` resolves
//! (`experiment::spec::root_of`). A file there that is missing or differs from the shipped
//! bytes is written again (atomically), so every run reads what the binary ships.

use std::path::PathBuf;

use anyhow::Context;

include!(concat!(env!("OUT_DIR"), "/shipped.rs"));

/// The folder of the spec files: `--experiments DIR` as given; without the flag,
/// `experiments/` in the working directory, or, when there is none, the shipped experiments
/// (written out by [`tree`], with a note on stderr saying where).
pub fn experiments_dir(given: Option<PathBuf>) -> anyhow::Result<PathBuf> {
    if let Some(d) = given {
        return Ok(d);
    }
    let local = PathBuf::from("experiments");
    if local.is_dir() {
        return Ok(local);
    }
    let dir = tree()?.join("experiments");
    eprintln!(
        "note: no experiments/ folder here: using the experiments shipped in sensorimotor {} ({}; copy one to change it)",
        env!("CARGO_PKG_VERSION"),
        dir.display()
    );
    Ok(dir)
}

/// The folder of the experiments directory a `run` or `sweep` of `target` needs: none for a
/// spec file given by path (it reads no experiments directory), else [`experiments_dir`].
pub fn experiments_dir_for(target: &str, given: Option<PathBuf>) -> anyhow::Result<PathBuf> {
    if given.is_none() && sensorimotor::experiment::spec::is_path_target(target) {
        return Ok(PathBuf::from("experiments"));
    }
    experiments_dir(given)
}

/// The shipped tree on disk (see the module doc): its folder, with every shipped file in it.
pub fn tree() -> anyhow::Result<PathBuf> {
    let mut all = Vec::new();
    for (rel, bytes) in SHIPPED {
        all.extend_from_slice(rel.as_bytes());
        all.push(0);
        all.extend_from_slice(&(bytes.len() as u64).to_le_bytes());
        all.extend_from_slice(bytes);
    }
    let dir = cache_dir().join(format!(
        "shipped-{}-{}",
        env!("CARGO_PKG_VERSION"),
        sensorimotor::util::short_hash(&all)
    ));
    for (rel, bytes) in SHIPPED {
        let path = dir.join(rel);
        if std::fs::read(&path).ok().as_deref() == Some(*bytes) {
            continue;
        }
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).with_context(|| {
                format!(
                    "writing out the shipped experiments: creating {} (set XDG_CACHE_HOME to a writable folder)",
                    parent.display()
                )
            })?;
        }
        sensorimotor::util::write_atomic(&path, bytes).with_context(|| {
            format!(
                "writing out the shipped experiments: {} (set XDG_CACHE_HOME to a writable folder)",
                path.display()
            )
        })?;
    }
    Ok(dir)
}

/// `$XDG_CACHE_HOME/sensorimotor`, else `$HOME/.cache/sensorimotor`, else the temporary
/// folder's `sensorimotor` (the XDG base directory rules: a relative value is ignored).
fn cache_dir() -> PathBuf {
    let absolute = |var: &str| {
        std::env::var_os(var)
            .map(PathBuf::from)
            .filter(|p| p.is_absolute())
    };
    absolute("XDG_CACHE_HOME")
        .or_else(|| absolute("HOME").map(|h| h.join(".cache")))
        .unwrap_or_else(std::env::temp_dir)
        .join("sensorimotor")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The binary ships every spec of `experiments/` and every file of `models/`, byte for byte.
    #[test]
    fn the_shipped_files_are_the_trees_files() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let mut on_disk = Vec::new();
        for dir in ["experiments", "models"] {
            for e in std::fs::read_dir(root.join(dir)).unwrap() {
                let p = e.unwrap().path();
                if dir == "models" || p.extension().is_some_and(|x| x == "toml") {
                    let rel = format!("{dir}/{}", p.file_name().unwrap().to_string_lossy());
                    on_disk.push((rel, std::fs::read(&p).unwrap()));
                }
            }
        }
        on_disk.sort();
        let shipped: Vec<(String, Vec<u8>)> = SHIPPED
            .iter()
            .map(|(r, b)| (r.to_string(), b.to_vec()))
            .collect();
        assert_eq!(shipped, on_disk);
        assert!(shipped.iter().any(|(r, _)| r == "models/pr2_right_arm.xml"));
    }
}
