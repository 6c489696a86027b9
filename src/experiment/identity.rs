//! The identity of a result: everything that determines it. A run id, a run's
//! `spec.resolved.toml` and `provenance.toml`, a sweep's `sweep.toml` and every cell file carry
//! it, and a result whose identity differs is never reused: a sweep reruns the cell, or refuses
//! a directory that holds another sweep.
//!
//! The identity is the experiment's name, the resolved spec (its hash), `--model` (path), every
//! file the study reads ([`super::study::Study::inputs`], with `--model` among them) by its path
//! *and* the SHA-256 of its contents, and the crate's version. A path inside the experiment root
//! ([`super::spec::root_of`]: the repository for its `experiments/`) is recorded relative to
//! it, so two byte-identical copies of a tree at different places (a cluster's node-local
//! scratch folders) give one identity and their shards merge; a path outside it is absolute.
//! What it cannot see: files those files include (an MJCF `<include>`), and code changes within
//! one crate version.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::inputs::InputFiles;
use super::runner::Prepared;
use super::study::RunCtx;
use super::{ExperimentError, Result};

/// One file a result depends on.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct InputFile {
    /// Its path relative to the experiment root when it lies inside it, else absolute
    /// (canonical either way; files written before identities were relative hold absolute
    /// paths, which readers only display).
    pub path: String,
    /// SHA-256 of its contents (64 hex digits).
    pub sha256: String,
}

/// Everything that determines a result (see the module doc).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Identity {
    /// Experiment name.
    pub experiment: String,
    /// The resolved spec's hash ([`ResolvedSpec::hash`]).
    pub spec_hash: String,
    /// `--model`, if given: relative to the experiment root inside it, else absolute.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model_override: Option<String>,
    /// The files the study reads, sorted by path.
    pub inputs: Vec<InputFile>,
    /// This crate's version.
    pub crate_version: String,
}

/// The canonical path `path` as an identity records it: relative to `root` (canonical too) when
/// inside it, else absolute.
fn as_recorded(path: &Path, root: &Path) -> String {
    let root = crate::util::canonical_path(root);
    match path.strip_prefix(&root) {
        Ok(rel) if !rel.as_os_str().is_empty() => rel.display().to_string(),
        _ => path.display().to_string(),
    }
}

impl Identity {
    /// The identity of a prepared experiment run with `--model` = `model` (command-line paths
    /// relative to `cwd`): hashes every input file now. A file that cannot be read is an error
    /// naming it.
    pub fn of(prepared: &Prepared, model: Option<&Path>, cwd: &Path) -> Result<Identity> {
        Identity::of_read(prepared, model, cwd, &InputFiles::new())
    }

    /// As [`Identity::of`], hashing the input files as `files` holds them (read now if it does
    /// not yet): the bytes a run's seeds then use.
    pub fn of_read(
        prepared: &Prepared,
        model: Option<&Path>,
        cwd: &Path,
        files: &InputFiles,
    ) -> Result<Identity> {
        let resolved = &prepared.resolved;
        let name = &resolved.spec.name;
        let seed = resolved.spec.seeds.first().copied().unwrap_or(0);
        let root = prepared.root.as_deref().unwrap_or(cwd);
        let ctx = RunCtx {
            experiment: name,
            seed,
            model_override: model,
            root,
            cwd,
            cli_overrides: &resolved.overrides,
            // only the input files are asked for here; they do not depend on the baselines
            true_model: false,
            inputs: None,
            work: None,
        };
        let mut paths: Vec<PathBuf> = prepared.study.inputs(&ctx);
        if let Some(m) = model {
            paths.push(m.to_path_buf());
        }
        let mut inputs: Vec<InputFile> = Vec::new();
        for p in paths {
            let p = if p.is_absolute() { p } else { cwd.join(p) };
            let canon = crate::util::canonical_path(&p);
            let path = as_recorded(&canon, root);
            if inputs.iter().any(|i| i.path == path) {
                continue;
            }
            let bytes = files.read(&canon).map_err(|error| ExperimentError::Input {
                experiment: name.clone(),
                path: p.clone(),
                error,
            })?;
            let sha256 = crate::util::sha256_hex(&bytes);
            inputs.push(InputFile { path, sha256 });
        }
        inputs.sort_by(|a, b| a.path.cmp(&b.path));
        Ok(Identity {
            experiment: name.clone(),
            spec_hash: resolved.hash(),
            model_override: model.map(|m| as_recorded(&crate::util::canonical_path(m), root)),
            inputs,
            crate_version: super::provenance::crate_version().to_string(),
        })
    }

    /// The identity as canonical text (what [`Identity::hash`] hashes).
    fn canonical_text(&self) -> String {
        let mut s = format!(
            "experiment={}\nspec={}\nmodel_override={}\n",
            self.experiment,
            self.spec_hash,
            self.model_override.as_deref().unwrap_or("-")
        );
        for i in &self.inputs {
            s.push_str(&format!("input={} sha256={}\n", i.path, i.sha256));
        }
        s.push_str(&format!("crate_version={}\n", self.crate_version));
        s
    }

    /// What a result was computed on besides its spec: the input files by content (`--model`'s
    /// among them, so the same file on two machines matches) and the crate version (a cell
    /// file's `inputs`, compared by `merge`).
    pub fn inputs_label(&self) -> String {
        let mut parts: Vec<String> = self
            .inputs
            .iter()
            .map(|i| format!("sha256:{}", &i.sha256[..12.min(i.sha256.len())]))
            .collect();
        parts.push(format!("sensorimotor {}", self.crate_version));
        parts.join("; ")
    }

    /// 16 hex digits of the SHA-256 of the identity: equal identities, equal hashes.
    pub fn hash(&self) -> String {
        crate::util::short_hash(self.canonical_text().as_bytes())
    }

    /// Comment lines for the head of `spec.resolved.toml` (the file stays a valid spec).
    pub fn header(&self) -> String {
        let mut s = String::new();
        if let Some(m) = &self.model_override {
            s.push_str(&format!(
                "# --model {m} (replaces the params' model for this run)\n"
            ));
        }
        for i in &self.inputs {
            s.push_str(&format!("# input {} sha256:{}\n", i.path, i.sha256));
        }
        s.push_str(&format!(
            "# identity {} (experiment, this spec, the inputs above, sensorimotor {})\n",
            self.hash(),
            self.crate_version
        ));
        s
    }

    /// What differs from `other`, in words (empty if nothing does).
    pub fn differences(&self, other: &Identity) -> Vec<String> {
        let mut d = Vec::new();
        if self.experiment != other.experiment {
            d.push(format!(
                "experiment `{}`, not `{}`",
                other.experiment, self.experiment
            ));
        }
        if self.spec_hash != other.spec_hash {
            d.push(format!(
                "resolved spec {}, not {}",
                other.spec_hash, self.spec_hash
            ));
        }
        if self.model_override != other.model_override {
            let f = |m: &Option<String>| m.clone().unwrap_or_else(|| "(none)".into());
            d.push(format!(
                "--model {}, not {}",
                f(&other.model_override),
                f(&self.model_override)
            ));
        }
        if self.inputs != other.inputs {
            let f = |v: &[InputFile]| {
                v.iter()
                    .map(|i| {
                        format!(
                            "{} (sha256 {})",
                            i.path,
                            &i.sha256[..12.min(i.sha256.len())]
                        )
                    })
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            d.push(format!(
                "input files {}, not {}",
                f(&other.inputs),
                f(&self.inputs)
            ));
        }
        if self.crate_version != other.crate_version {
            d.push(format!(
                "sensorimotor {}, not {}",
                other.crate_version, self.crate_version
            ));
        }
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn id(sha: &str) -> Identity {
        Identity {
            experiment: "e".into(),
            spec_hash: "0123456789abcdef".into(),
            model_override: None,
            inputs: vec![InputFile {
                path: "/m.xml".into(),
                sha256: sha.into(),
            }],
            crate_version: "0.1.0".into(),
        }
    }

    #[test]
    fn a_path_inside_the_root_is_recorded_relative_to_it_one_outside_absolute() {
        let d = tempfile::tempdir().unwrap();
        let root = crate::util::canonical_path(d.path());
        let inside = root.join("models/arm.xml");
        assert_eq!(as_recorded(&inside, &root), "models/arm.xml");
        assert_eq!(as_recorded(&inside, d.path()), "models/arm.xml");
        let outside = Path::new("/elsewhere/arm.xml");
        assert_eq!(as_recorded(outside, &root), "/elsewhere/arm.xml");
        // The same file in two copies of a tree: one recorded path, one identity.
        let at = |r: &Path| Identity {
            inputs: vec![InputFile {
                path: as_recorded(&r.join("models/arm.xml"), r),
                sha256: "a".repeat(64),
            }],
            ..id(&"a".repeat(64))
        };
        assert_eq!(
            at(Path::new("/scratch/a")).hash(),
            at(Path::new("/scratch/b")).hash()
        );
    }

    #[test]
    fn the_hash_covers_the_inputs_contents() {
        let a = id(&"a".repeat(64));
        let b = id(&"b".repeat(64));
        assert_eq!(a.hash(), id(&"a".repeat(64)).hash());
        assert_ne!(a.hash(), b.hash());
        assert_eq!(a.hash().len(), 16);
        let d = a.differences(&b);
        assert_eq!(d.len(), 1, "{d:?}");
        assert!(d[0].contains("/m.xml"), "{d:?}");
        assert!(a.header().contains("sha256:aaaa"), "{}", a.header());
    }
}
