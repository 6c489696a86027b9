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

/// The file in a `.partial` directory that names the process writing it: `pid host`.
const OWNER_FILE: &str = ".owner";

/// Removes the `.partial` directories under `exp_dir` that a run of this host left behind when it
/// was killed (its process no longer runs), and reports those it leaves alone (a run in
/// progress, one of another host, or one that recorded no owner). Returns one note per
/// directory, for stderr.
pub(crate) fn clean_stale_partials(exp_dir: &Path) -> Vec<String> {
    let Ok(rd) = std::fs::read_dir(exp_dir) else {
        return Vec::new();
    };
    let host = super::provenance::host();
    let mut notes = Vec::new();
    let mut dirs: Vec<PathBuf> = rd
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            p.is_dir()
                && p.file_name()
                    .and_then(|n| n.to_str())
                    .is_some_and(|n| n.starts_with('.') && n.ends_with(".partial"))
        })
        .collect();
    dirs.sort();
    for d in dirs {
        let owner = std::fs::read_to_string(d.join(OWNER_FILE)).ok();
        let parsed = owner.as_deref().and_then(|o| {
            let (pid, h) = o.trim().split_once(' ')?;
            Some((pid.parse::<u32>().ok()?, h.to_string()))
        });
        match parsed {
            Some((pid, h)) if h == host && !crate::util::process_alive(pid) => {
                match std::fs::remove_dir_all(&d) {
                    Ok(()) => notes.push(format!(
                        "removed {}, left by an interrupted run (process {pid}, no longer running)",
                        d.display()
                    )),
                    Err(e) => notes.push(format!(
                        "could not remove {}, left by an interrupted run (process {pid}): {e}",
                        d.display()
                    )),
                }
            }
            Some((pid, h)) if h == host => notes.push(format!(
                "{} is being written by process {pid} (a run in progress); left alone",
                d.display()
            )),
            Some((pid, h)) => notes.push(format!(
                "{} was left by process {pid} on host {h}; left alone (remove it if no run is in progress there)",
                d.display()
            )),
            None => notes.push(format!(
                "{} names no owner (an interrupted run of an earlier version?); left alone: remove it if no run is in progress",
                d.display()
            )),
        }
    }
    notes
}

/// Reserves a fresh run id under `exp_dir`: creates `.<id>.partial` (atomic: `create_dir` fails
/// if it exists) for an id whose final directory does not exist either, and records this process
/// as its owner (so a later run can tell an interrupted run's directory from one in progress).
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
            Ok(()) => {
                let owner = format!("{} {}\n", std::process::id(), super::provenance::host());
                write_file(&partial.join(OWNER_FILE), owner.as_bytes())?;
                return Ok((id, partial));
            }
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
    let _ = std::fs::remove_file(partial.join(OWNER_FILE));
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
    fn stale_partials_of_dead_processes_are_removed_others_reported() {
        let d = tempfile::tempdir().unwrap();
        let host = crate::experiment::provenance::host();
        let dead = d.path().join(".a.partial");
        std::fs::create_dir(&dead).unwrap();
        std::fs::write(dead.join(OWNER_FILE), format!("4194304 {host}\n")).unwrap();
        let (_, mine) = reserve(d.path(), "b").unwrap();
        let foreign = d.path().join(".c.partial");
        std::fs::create_dir(&foreign).unwrap();
        std::fs::write(foreign.join(OWNER_FILE), "1 elsewhere\n").unwrap();
        let notes = clean_stale_partials(d.path());
        assert_eq!(notes.len(), 3, "{notes:?}");
        assert!(!dead.exists() && mine.exists() && foreign.exists());
        assert!(notes[0].contains("removed") && notes[1].contains("in progress"));
        assert!(notes[2].contains("elsewhere"), "{notes:?}");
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
