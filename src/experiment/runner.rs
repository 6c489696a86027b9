//! `list` and `run`: resolve a spec, run its study on every seed (in parallel), evaluate the
//! claims, and publish the run directory atomically.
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

use std::collections::BTreeMap;
use std::io::Write;
use std::panic::AssertUnwindSafe;
use std::path::{Path, PathBuf};
use std::time::{Instant, SystemTime};

use rayon::prelude::*;

use super::claims::{self, ClaimResult, SeedClaims};
use super::provenance::{self, Provenance};
use super::spec::{self, ResolvedSpec, Spec};
use super::study::{RunOutput, Study, StudyInput};
use super::table;
use super::{panic_message, write_file, ExperimentError, Registry, Result};

/// What a run command concluded (errors are the `Err` side: exit code 2).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// Every claim passed (or, for `check`, nothing regressed).
    Pass,
    /// A claim failed (or, for `check`, a metric moved out of tolerance).
    Fail,
}

impl Outcome {
    /// 0 for [`Outcome::Pass`], 1 for [`Outcome::Fail`].
    pub fn exit_code(self) -> u8 {
        match self {
            Outcome::Pass => 0,
            Outcome::Fail => 1,
        }
    }
}

/// The process exit code for a command's result: 0 pass, 1 fail, 2 error (ripgrep's convention).
pub fn exit_code<E>(r: &std::result::Result<Outcome, E>) -> u8 {
    match r {
        Ok(o) => o.exit_code(),
        Err(_) => 2,
    }
}

/// Options of `sensorimotor run`.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Where experiment specs are found by name (default `experiments`).
    pub experiments_dir: PathBuf,
    /// Output directory (`--out`, default `runs`).
    pub out: PathBuf,
    /// `--seed N`: run only this seed instead of the spec's seeds.
    pub seed: Option<u64>,
    /// `--set key=value` arguments (keys relative to `[params]`).
    pub overrides: Vec<String>,
    /// `--model other.xml`.
    pub model: Option<PathBuf>,
    /// Directory relative paths in `[params]` are resolved against (default: the current
    /// directory, i.e. run from the crate root).
    pub base_dir: PathBuf,
    /// Seeds run in parallel on this many threads (default: all cores). Timing claims (C1, C2)
    /// are measured while other seeds run: use `--jobs 1` to time a seed alone.
    pub jobs: Option<usize>,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            experiments_dir: PathBuf::from("experiments"),
            out: PathBuf::from("runs"),
            seed: None,
            overrides: Vec::new(),
            model: None,
            base_dir: std::env::current_dir().unwrap_or_else(|_| PathBuf::from(".")),
            jobs: None,
        }
    }
}

/// The result of one experiment's run.
#[derive(Debug, Clone)]
pub struct RunReport {
    /// Experiment name.
    pub experiment: String,
    /// The published run directory.
    pub run_dir: PathBuf,
    /// The claims, evaluated over all seeds.
    pub claims: Vec<ClaimResult>,
    /// Per seed metrics.
    pub metrics: Vec<(u64, BTreeMap<String, f64>)>,
    /// Provenance as written.
    pub provenance: Provenance,
}

impl RunReport {
    /// Whether every claim passed.
    pub fn passed(&self) -> bool {
        self.claims.iter().all(|c| c.passed)
    }
}

/// `sensorimotor list`: every experiment in `dir` with its claims (id, description, threshold),
/// in claim order (the paper's order: C1 first).
pub fn list(dir: &Path, out: &mut dyn Write) -> Result<()> {
    let files = spec::spec_files(dir)?;
    if files.is_empty() {
        let _ = writeln!(out, "no experiments in {} (*.toml)", dir.display());
    }
    let mut specs = files
        .iter()
        .map(|f| Spec::load(f))
        .collect::<Result<Vec<_>>>()?;
    spec::sort_in_claim_order(&mut specs);
    for s in specs {
        let _ = writeln!(
            out,
            "{}  ({} seeds)  {}",
            s.name,
            s.seeds.len(),
            s.description
        );
        for (id, c) in &s.claims {
            let paper = c
                .paper
                .as_deref()
                .map(|p| format!("  [{p}]"))
                .unwrap_or_default();
            let _ = writeln!(
                out,
                "    {id:<4} {}  (value {} {}){paper}",
                c.description,
                c.comparison.as_str(),
                claims::fmt_value(c.threshold)
            );
        }
    }
    Ok(())
}

/// Looks up a spec's study.
pub fn study_for(spec: &Spec, registry: &Registry) -> Result<Box<dyn Study>> {
    registry
        .get(&spec.study)
        .ok_or_else(|| ExperimentError::UnknownStudy {
            experiment: spec.name.clone(),
            study: spec.study.clone(),
            available: registry.names().to_vec(),
        })
}

/// Runs a study once, turning an error or a panic into a message.
pub fn run_study_once(
    study: &dyn Study,
    input: &StudyInput,
) -> std::result::Result<RunOutput, String> {
    match std::panic::catch_unwind(AssertUnwindSafe(|| study.run(input))) {
        Ok(Ok(out)) => Ok(out),
        Ok(Err(e)) => Err(e.to_string()),
        Err(p) => Err(panic_message(p.as_ref())),
    }
}

/// Builds a rayon pool with `jobs` threads (None: rayon's default, all cores).
pub(crate) fn pool(jobs: Option<usize>) -> Result<rayon::ThreadPool> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(j) = jobs {
        if j == 0 {
            return Err(ExperimentError::Sweep("--jobs must be at least 1".into()));
        }
        b = b.num_threads(j);
    }
    b.build().map_err(|e| {
        ExperimentError::Sweep(format!("could not start {jobs:?} worker threads: {e}"))
    })
}

/// The `StudyInput` for one seed.
pub fn study_input(resolved: &ResolvedSpec, seed: u64, opts: &RunOptions) -> StudyInput {
    StudyInput {
        experiment: resolved.spec.name.clone(),
        params: toml::Value::Table(resolved.spec.params.clone()),
        seed,
        model_override: opts.model.clone(),
        base_dir: opts.base_dir.clone(),
    }
}

fn seeds_label(seeds: &[u64]) -> String {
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
fn reserve(exp_dir: &Path, base: &str) -> Result<(String, PathBuf)> {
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

/// Writes one seed's files into `dir/seed-<n>/`.
fn write_seed(dir: &Path, seed: u64, out: &RunOutput) -> Result<()> {
    let sd = dir.join(format!("seed-{seed}"));
    if !out.trajectory.columns.is_empty() {
        write_file(
            &sd.join("trajectory.csv"),
            &table::table_to_csv("trajectory", &out.trajectory)?,
        )?;
    }
    for (name, t) in &out.tables {
        let ok = !name.is_empty()
            && name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
            && name != "trajectory"
            && name != "metrics";
        if !ok {
            return Err(ExperimentError::StudyFailed {
                experiment: String::new(),
                seed,
                message: format!(
                    "table name `{name}` is not a plain file name (letters, digits, `_`, `-`; not `trajectory` or `metrics`)"
                ),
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

/// Runs one resolved experiment and publishes its run directory. Seeds run in parallel.
pub fn run_resolved(
    resolved: &ResolvedSpec,
    study: &dyn Study,
    opts: &RunOptions,
) -> Result<RunReport> {
    let spec = &resolved.spec;
    let seeds: Vec<u64> = match opts.seed {
        Some(s) => vec![s],
        None => spec.seeds.clone(),
    };
    let start = SystemTime::now();
    let t0 = Instant::now();
    let hash = resolved.hash();
    let base_id = format!(
        "{}-{}-{}",
        provenance::compact_stamp(start),
        seeds_label(&seeds),
        &hash[..8]
    );
    let exp_dir = opts.out.join(&spec.name);
    let (mut run_id, partial) = reserve(&exp_dir, &base_id)?;
    let result = (|| -> Result<RunReport> {
        let pool = pool(opts.jobs)?;
        let outputs: Vec<(u64, std::result::Result<RunOutput, String>)> = pool.install(|| {
            seeds
                .par_iter()
                .map(|&s| (s, run_study_once(study, &study_input(resolved, s, opts))))
                .collect()
        });
        let mut ok = Vec::with_capacity(outputs.len());
        for (seed, r) in outputs {
            match r {
                Ok(o) => ok.push((seed, o)),
                Err(message) => {
                    return Err(ExperimentError::StudyFailed {
                        experiment: spec.name.clone(),
                        seed,
                        message,
                    })
                }
            }
        }
        for (seed, o) in &ok {
            write_seed(&partial, *seed, o).map_err(|e| match e {
                ExperimentError::StudyFailed { seed, message, .. } => {
                    ExperimentError::StudyFailed {
                        experiment: spec.name.clone(),
                        seed,
                        message,
                    }
                }
                e => e,
            })?;
        }
        let seed_claims: Vec<SeedClaims> = ok
            .iter()
            .map(|(seed, o)| SeedClaims {
                seed: *seed,
                values: o.claim_values.clone(),
                notes: o.claim_notes.clone(),
            })
            .collect();
        for (seed, o) in &ok {
            for id in o.claim_values.keys() {
                if !spec.claims.contains_key(id) {
                    eprintln!(
                        "warning: {} seed {seed}: the study measured claim {id}, which the spec does not declare (ignored)",
                        spec.name
                    );
                }
            }
        }
        let claims = claims::evaluate(&spec.claims, &seed_claims);
        let metrics: Vec<(u64, BTreeMap<String, f64>)> =
            ok.iter().map(|(s, o)| (*s, o.metrics.clone())).collect();
        let rows: Vec<(Vec<String>, BTreeMap<String, f64>)> = metrics
            .iter()
            .map(|(s, m)| (vec![s.to_string()], m.clone()))
            .collect();
        write_file(
            &partial.join("metrics.csv"),
            &table::rows_to_csv(&["seed"], &rows)?,
        )?;
        let json = serde_json::to_vec_pretty(&claims)
            .map_err(|e| ExperimentError::Sweep(format!("serialising claims: {e}")))?;
        write_file(&partial.join("claims.json"), &json)?;
        write_file(
            &partial.join("spec.resolved.toml"),
            resolved.to_toml_string().as_bytes(),
        )?;
        let (git_revision, git_dirty) = provenance::git_revision(&opts.base_dir);
        let mut prov = Provenance {
            experiment: spec.name.clone(),
            run_id: run_id.clone(),
            seeds: seeds.clone(),
            git_revision,
            git_dirty,
            mujoco_version: provenance::mujoco_version(),
            crate_version: provenance::crate_version().to_string(),
            host: provenance::host(),
            start_time: provenance::rfc3339(start),
            duration_s: t0.elapsed().as_secs_f64(),
            spec_hash: hash.clone(),
            spec_source: spec
                .source
                .as_ref()
                .map(|p| p.display().to_string())
                .unwrap_or_default(),
            overrides: resolved.overrides.clone(),
            model_override: opts.model.as_ref().map(|p| p.display().to_string()),
        };
        let write_prov = |prov: &Provenance| -> Result<()> {
            let text = toml::to_string(prov)
                .map_err(|e| ExperimentError::Sweep(format!("serialising provenance: {e}")))?;
            write_file(&partial.join("provenance.toml"), text.as_bytes())
        };
        write_prov(&prov)?;
        // Publish: rename onto a name that does not exist (a concurrent run may have taken ours).
        let mut k = 1u32;
        loop {
            let final_dir = exp_dir.join(&run_id);
            if !final_dir.exists() {
                match std::fs::rename(&partial, &final_dir) {
                    Ok(()) => {
                        return Ok(RunReport {
                            experiment: spec.name.clone(),
                            run_dir: final_dir,
                            claims,
                            metrics,
                            provenance: prov,
                        })
                    }
                    Err(e) if final_dir.exists() => {
                        let _ = e;
                    }
                    Err(e) => {
                        return Err(ExperimentError::io("publishing the run as", &final_dir, e))
                    }
                }
            }
            k += 1;
            run_id = format!("{base_id}-r{k}");
            prov.run_id = run_id.clone();
            write_prov(&prov)?;
        }
    })();
    if result.is_err() {
        let _ = std::fs::remove_dir_all(&partial);
    }
    result
}

/// Resolves a spec against its study and runs it (one experiment).
pub fn run_spec(spec: &Spec, registry: &Registry, opts: &RunOptions) -> Result<RunReport> {
    let study = study_for(spec, registry)?;
    let resolved = spec::resolve_with_study(spec, study.as_ref(), &opts.overrides)?;
    run_resolved(&resolved, study.as_ref(), opts)
}

/// The specs a `run`/`check` target names: `all` (every spec in the experiments directory, in
/// claim order: [`spec::sort_in_claim_order`]), a name, or a path to a `.toml` file.
pub fn specs_for_target(target: &str, dir: &Path) -> Result<Vec<Spec>> {
    if target == "all" {
        let files = spec::spec_files(dir)?;
        if files.is_empty() {
            return Err(ExperimentError::UnknownExperiment {
                name: "all".into(),
                dir: dir.to_path_buf(),
                available: vec![],
            });
        }
        let mut specs = files
            .iter()
            .map(|f| Spec::load(f))
            .collect::<Result<Vec<_>>>()?;
        spec::sort_in_claim_order(&mut specs);
        Ok(specs)
    } else {
        Ok(vec![Spec::load(&spec::locate(target, dir)?)?])
    }
}

/// Prints one experiment's claims table.
pub fn print_report(r: &RunReport, out: &mut dyn Write) {
    let seeds: Vec<String> = r.provenance.seeds.iter().map(|s| s.to_string()).collect();
    let _ = writeln!(
        out,
        "\n{}  (seeds {}; {:.1} s)  -> {}",
        r.experiment,
        seeds.join(","),
        r.provenance.duration_s,
        r.run_dir.display()
    );
    if r.claims.is_empty() {
        let _ = writeln!(out, "  (no claims declared)");
    } else {
        let _ = write!(out, "{}", claims::format_table(&r.claims));
    }
}

/// `sensorimotor run <name|all|path.toml>`: resolves and validates every named spec first (a bad
/// spec stops everything before anything runs), then runs each, printing its claims table.
/// Returns [`Outcome::Fail`] if any claim failed.
pub fn run_target(
    target: &str,
    registry: &Registry,
    opts: &RunOptions,
    out: &mut dyn Write,
) -> Result<Outcome> {
    let specs = specs_for_target(target, &opts.experiments_dir)?;
    let mut prepared = Vec::with_capacity(specs.len());
    for s in &specs {
        let study = study_for(s, registry)?;
        let resolved = spec::resolve_with_study(s, study.as_ref(), &opts.overrides)?;
        prepared.push((resolved, study));
    }
    let mut outcome = Outcome::Pass;
    let t0 = Instant::now();
    for (resolved, study) in &prepared {
        let r = run_resolved(resolved, study.as_ref(), opts)?;
        print_report(&r, out);
        if !r.passed() {
            outcome = Outcome::Fail;
        }
    }
    if prepared.len() > 1 {
        let _ = writeln!(
            out,
            "\n{} experiments in {:.1} s: {}",
            prepared.len(),
            t0.elapsed().as_secs_f64(),
            if outcome == Outcome::Pass {
                "all claims pass"
            } else {
                "some claims FAIL"
            }
        );
    }
    Ok(outcome)
}

/// `run --print-spec`: the resolved spec(s) as TOML, without running.
pub fn print_resolved(
    target: &str,
    registry: &Registry,
    opts: &RunOptions,
    out: &mut dyn Write,
) -> Result<()> {
    for s in specs_for_target(target, &opts.experiments_dir)? {
        let study = study_for(&s, registry)?;
        let r = spec::resolve_with_study(&s, study.as_ref(), &opts.overrides)?;
        let _ = writeln!(out, "{}", r.to_toml_string());
    }
    Ok(())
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
    fn exit_codes() {
        assert_eq!(exit_code::<()>(&Ok(Outcome::Pass)), 0);
        assert_eq!(exit_code::<()>(&Ok(Outcome::Fail)), 1);
        assert_eq!(exit_code(&Err::<Outcome, _>(())), 2);
    }
}
