//! Run directories: a fresh run id, a seed's files, and atomic publication.
//!
//! Layout (see `docs/FORMATS.md`):
//! ```text
//! DIR/<experiment>/<run-id>/
//!     spec.resolved.toml   provenance.toml   metrics.csv (one row per seed)   claims.json
//!     seed-<n>/trajectory.csv   seed-<n>/<table>.csv   seed-<n>/metrics.csv (one row)
//! ```
//! Everything is written into `DIR/<experiment>/.<run-id>.partial/` (each file through
//! [`crate::util::write_atomic`]) and renamed to `<run-id>` at the end: a failed or interrupted
//! run leaves at most a hidden `.partial` directory, never a half-written run, and a run id is
//! never reused.

use std::path::{Path, PathBuf};

use super::study::RunOutput;
use super::table;
use super::{write_file, ExperimentError, Result};

/// The seeds part of a run id: `s3`, `s0-4` (a contiguous range), `n3` (three others).
pub(crate) fn seeds_label(seeds: &[u64]) -> String {
    match seeds {
        [s] => format!("s{s}"),
        [first, .., last] if seeds.windows(2).all(|w| w[1] == w[0] + 1) => {
            format!("s{first}-{last}")
        }
        _ => format!("n{}", seeds.len()),
    }
}

/// Reserves a fresh run id under `exp_dir`: creates `.<id>.partial` (atomic: `create_dir` fails
/// if it exists) for an id whose final directory does not exist either.
pub(crate) fn reserve(exp_dir: &Path, base: &str) -> Result<(String, PathBuf)> {
    std::fs::create_dir_all(exp_dir).map_err(|e| ExperimentError::io("creating", exp_dir, e))?;
    for k in 1..10_000u32 {
        let id = if k == 1 {
            base.to_string()
        } else {
            format!("{base}-{k}")
        };
        if exp_dir.join(&id).exists() {
            continue;
        }
        let partial = exp_dir.join(format!(".{id}.partial"));
        match std::fs::create_dir(&partial) {
            Ok(()) => return Ok((id, partial)),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(ExperimentError::io("creating", &partial, e)),
        }
    }
    Err(ExperimentError::io(
        "reserving a run directory in",
        exp_dir,
        std::io::Error::other("10000 run ids with this stamp already exist"),
    ))
}

/// Whether a study's table name can be a file name next to `trajectory.csv`.
fn is_table_name(name: &str) -> bool {
    !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        && name != "trajectory"
        && name != "metrics"
}

/// Writes one seed's files into `dir/seed-<n>/`.
pub(crate) fn write_seed(dir: &Path, experiment: &str, seed: u64, out: &RunOutput) -> Result<()> {
    let sd = dir.join(format!("seed-{seed}"));
    if !out.trajectory.columns.is_empty() {
        write_file(
            &sd.join("trajectory.csv"),
            &table::table_to_csv("trajectory", &out.trajectory)?,
        )?;
    }
    for (name, t) in &out.tables {
        if !is_table_name(name) {
            return Err(ExperimentError::BadTableName {
                experiment: experiment.to_string(),
                seed,
                name: name.clone(),
            });
        }
        write_file(
            &sd.join(format!("{name}.csv")),
            &table::table_to_csv(name, t)?,
        )?;
    }
    write_file(
        &sd.join("metrics.csv"),
        &table::rows_to_csv(&["seed"], &[(vec![seed.to_string()], out.metrics.clone())])?,
    )
}

/// Renames `partial` to `exp_dir/<run_id>`; when a concurrent run took that name, to
/// `<base_id>-r<k>` for the first free `k`, calling `rename_to` with the new id first (the run's
/// files that name it are rewritten). Returns the published directory.
pub(crate) fn publish(
    partial: &Path,
    exp_dir: &Path,
    base_id: &str,
    run_id: &mut String,
    mut rename_to: impl FnMut(&str) -> Result<()>,
) -> Result<PathBuf> {
    let mut k = 1u32;
    loop {
        let final_dir = exp_dir.join(&*run_id);
        if !final_dir.exists() {
            match std::fs::rename(partial, &final_dir) {
                Ok(()) => return Ok(final_dir),
                // Taken between the check and the rename: try the next name.
                Err(_) if final_dir.exists() => {}
                Err(e) => return Err(ExperimentError::io("publishing the run as", &final_dir, e)),
            }
        }
        k += 1;
        *run_id = format!("{base_id}-r{k}");
        rename_to(run_id)?;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_labels() {
        assert_eq!(seeds_label(&[3]), "s3");
        assert_eq!(seeds_label(&[0, 1, 2, 3, 4]), "s0-4");
        assert_eq!(seeds_label(&[0, 2, 5]), "n3");
    }

    #[test]
    fn reserve_never_reuses_an_id() {
        let d = tempfile::tempdir().unwrap();
        let (a, pa) = reserve(d.path(), "x").unwrap();
        let (b, _) = reserve(d.path(), "x").unwrap();
        assert_ne!(a, b);
        std::fs::rename(&pa, d.path().join(&a)).unwrap();
        let (c, _) = reserve(d.path(), "x").unwrap();
        assert!(c != a && c != b);
    }

    #[test]
    fn publish_moves_to_a_free_name() {
        let d = tempfile::tempdir().unwrap();
        std::fs::create_dir(d.path().join("x")).unwrap();
        let (_, partial) = reserve(d.path(), "y").unwrap();
        let mut id = "x".to_string();
        let mut renamed = Vec::new();
        let dir = publish(&partial, d.path(), "x", &mut id, |n| {
            renamed.push(n.to_string());
            Ok(())
        })
        .unwrap();
        assert_eq!(id, "x-r2");
        assert_eq!(renamed, ["x-r2"]);
        assert!(dir.is_dir() && !partial.exists());
    }
}
