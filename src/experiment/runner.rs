//! `list` and `run`: prepare a spec (resolve its `[params]`, let its study check them), run the
//! study on every seed (in parallel), evaluate the claims, and publish the run directory
//! atomically ([`super::run_dir`]).

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Instant, SystemTime};

use rayon::prelude::*;

use super::claims::{self, ClaimResult, SeedClaims};
use super::identity::Identity;
use super::inputs::InputFiles;
use super::progress::{Progress, ProgressMode};
use super::provenance::{self, Provenance};
use super::run_dir;
use super::spec::{self, ResolvedSpec, Spec};
use super::study::{self, PreparedStudy, RunCtx, RunOutput, SeedFailure};
use super::table;
use super::{
    check_jobs, check_seed, to_json, to_toml, write_file, ExperimentError, Registry, Result,
};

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
    /// The working directory: relative paths given on the command line (`--set`) resolve
    /// against it, and so do a spec's that has no file (default: the current directory). A spec
    /// file's own resolve against its experiment root ([`spec::root_of`]).
    pub base_dir: PathBuf,
    /// Seeds run in parallel on this many threads (default: all cores). Timing claims (C1, C2)
    /// are measured while other seeds run: use `--jobs 1` to time a seed alone.
    pub jobs: Option<usize>,
    /// Run the studies' true-model baselines ([`RunCtx::true_model`]); `None`: yes for one
    /// experiment, no for `all` (they cost minutes; `run all` stays quick).
    pub true_model: Option<bool>,
    /// The input files, read once for everything run with these options (clones share them):
    /// the bytes the identity hashes are the bytes every seed uses.
    pub inputs: InputFiles,
    /// Progress on stderr: a bar on a terminal, a line per finished seed elsewhere, or nothing
    /// (`--quiet`).
    pub progress: ProgressMode,
    /// `--label NAME`: the run id carries it after the time stamp
    /// (`<stamp>-<label>-<seeds>-<hash>`) and `provenance.toml` records it.
    pub label: Option<String>,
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
            true_model: None,
            inputs: InputFiles::new(),
            progress: ProgressMode::Auto,
            label: None,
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
        writeln!(out, "no experiments in {} (*.toml)", dir.display())
            .map_err(ExperimentError::Output)?;
    }
    let mut specs = files
        .iter()
        .map(|f| Spec::load(f))
        .collect::<Result<Vec<_>>>()?;
    spec::refuse_duplicate_names(&specs)?;
    spec::sort_in_claim_order(&mut specs);
    for s in specs {
        writeln!(
            out,
            "{}  ({} seeds)  {}",
            s.name,
            s.seeds.len(),
            s.description
        )
        .map_err(ExperimentError::Output)?;
        for (id, c) in &s.claims {
            let paper = c
                .paper
                .as_deref()
                .map(|p| format!("  [{p}]"))
                .unwrap_or_default();
            writeln!(
                out,
                "    {id:<4} {}  (value {} {}){paper}",
                c.words(),
                c.comparison.as_str(),
                claims::fmt_value(c.threshold)
            )
            .map_err(ExperimentError::Output)?;
        }
    }
    Ok(())
}

/// A spec ready to run: its resolved `[params]` and its study holding them, deserialised and
/// checked once.
#[derive(Clone)]
pub struct Prepared {
    /// The resolved spec (what `spec.resolved.toml` records).
    pub resolved: ResolvedSpec,
    /// The study with its checked params.
    pub study: Arc<dyn PreparedStudy>,
    /// The experiment root of the spec's file ([`spec::root_of`]); `None` for a spec without
    /// one (its paths resolve against the working directory).
    pub root: Option<PathBuf>,
    /// The simulator's name and version the registry's studies run on
    /// ([`Registry::with_engine`]), for `provenance.toml`.
    pub engine: String,
}

impl std::fmt::Debug for Prepared {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Prepared")
            .field("resolved", &self.resolved)
            .finish_non_exhaustive()
    }
}

/// Prepares a spec: looks its study up, resolves `[params]` (the study's defaults < the spec's
/// `[params]` < `overrides`), then deserialises and checks them. Nothing runs; an unknown key or
/// a bad value is an error naming the key.
pub fn prepare(spec: &Spec, registry: &Registry, overrides: &[String]) -> Result<Prepared> {
    let study = registry
        .get(&spec.study)
        .ok_or_else(|| ExperimentError::UnknownStudy {
            experiment: spec.name.clone(),
            study: spec.study.clone(),
            available: registry.names().to_vec(),
        })?;
    let defaults = study
        .default_params()
        .map_err(|source| ExperimentError::DefaultParams {
            study: spec.study.clone(),
            source,
        })?;
    let origin = match &spec.source {
        Some(p) => p.display().to_string(),
        None => format!("experiment `{}`", spec.name),
    };
    super::overrides::reject_moved(&spec.params, &origin, overrides, registry.moved_keys())?;
    let resolved = spec.resolve_with_inert(&defaults, overrides, &|p| study.inert_keys(p))?;
    let prepared =
        study
            .prepare(&resolved.spec.params)
            .map_err(|e| ExperimentError::InvalidParams {
                experiment: spec.name.clone(),
                key: e.key,
                source: e.cause,
            })?;
    Ok(Prepared {
        engine: registry.engine().to_string(),
        root: spec.source.as_deref().map(spec::root_of),
        resolved,
        study: prepared,
    })
}

/// Builds a rayon pool with `jobs` threads (None: rayon's default, all cores).
pub(crate) fn pool(jobs: Option<usize>) -> Result<rayon::ThreadPool> {
    check_jobs(jobs)?;
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(j) = jobs {
        b = b.num_threads(j);
    }
    b.build()
        .map_err(|source| ExperimentError::ThreadPool { jobs, source })
}

/// The context of one seed of `prepared`.
pub(crate) fn ctx<'a>(prepared: &'a Prepared, seed: u64, opts: &'a RunOptions) -> RunCtx<'a> {
    RunCtx {
        experiment: &prepared.resolved.spec.name,
        seed,
        model_override: opts.model.as_deref(),
        root: prepared.root.as_deref().unwrap_or(&opts.base_dir),
        cwd: &opts.base_dir,
        cli_overrides: &prepared.resolved.overrides,
        true_model: opts.true_model.unwrap_or(true),
        inputs: Some(&opts.inputs),
        work: None,
    }
}

/// Runs every seed on the pool; the first failure (in seed order) is the error.
fn run_seeds(
    prepared: &Prepared,
    seeds: &[u64],
    opts: &RunOptions,
) -> Result<Vec<(u64, RunOutput)>> {
    let name = &prepared.resolved.spec.name;
    let pb = Progress::new(
        opts.progress,
        seeds.len(),
        "seeds",
        name,
        "{prefix} [{elapsed_precise}] {wide_bar} {pos}/{len} seeds (eta {eta})",
    );
    let work = || -> Vec<(u64, std::result::Result<RunOutput, SeedFailure>)> {
        seeds
            .par_iter()
            .map(|&s| {
                let work = pb.work_reporter(format!("seed {s}"));
                let c = RunCtx {
                    work: work.as_ref(),
                    ..ctx(prepared, s, opts)
                };
                let r = study::run_seed(prepared.study.as_ref(), &c);
                pb.item_done(&format!("seed {s}"), r.is_err());
                (s, r)
            })
            .collect()
    };
    // Inside the pool of [`run_all_prepared`] the seeds join its queue (so no thread idles
    // while another experiment's slowest seed finishes); on their own they get a pool.
    let outputs = if rayon::current_thread_index().is_some() {
        work()
    } else {
        pool(opts.jobs)?.install(work)
    };
    pb.finish();
    outputs
        .into_iter()
        .map(|(seed, r)| {
            r.map(|o| (seed, o))
                .map_err(|source| ExperimentError::StudyFailed {
                    experiment: name.clone(),
                    seed,
                    source: Box::new(source),
                })
        })
        .collect()
}

/// The seeds a run takes: `--seed N` or the spec's, each checked against the bounds.
fn run_seeds_of(spec: &Spec, opts: &RunOptions) -> Result<Vec<u64>> {
    let seeds: Vec<u64> = match opts.seed {
        Some(s) => vec![s],
        None => spec.seeds.clone(),
    };
    for &s in &seeds {
        check_seed(
            if opts.seed.is_some() {
                "--seed"
            } else {
                "seeds"
            },
            s,
        )?;
    }
    Ok(seeds)
}

/// An error for the first claim on a metric (`metric = "..."`) that is not among `written`
/// (the names of the metrics the seeds wrote), naming the closest names written.
pub(crate) fn check_claim_metrics<'a>(
    spec: &Spec,
    written: impl IntoIterator<Item = &'a String>,
) -> Result<()> {
    let written: std::collections::BTreeSet<&String> = written.into_iter().collect();
    match claims::unknown_metrics(&spec.claims, &written)
        .into_iter()
        .next()
    {
        Some((claim, metric, close)) => Err(ExperimentError::UnknownClaimMetric {
            experiment: spec.name.clone(),
            claim,
            metric,
            close,
            count: written.len(),
        }),
        None => Ok(()),
    }
}

/// The claims over the seeds; a claim value the spec does not declare is reported and ignored.
fn evaluate_claims(spec: &Spec, ok: &[(u64, RunOutput)]) -> Vec<ClaimResult> {
    for (seed, o) in ok {
        for id in o.claim_values.keys() {
            if !spec.claims.contains_key(id) {
                eprintln!(
                    "warning: {} seed {seed}: the study measured claim {id}, which the spec does not declare (ignored)",
                    spec.name
                );
            }
        }
    }
    let seed_claims: Vec<SeedClaims> = ok
        .iter()
        .map(|(seed, o)| SeedClaims::of(*seed, o))
        .collect();
    claims::evaluate(&spec.claims, &seed_claims)
}

/// [`study::Study::preflight`] of a prepared experiment on the inputs of a run with `opts`
/// (`seed` the run's first): what cannot run fails before anything does.
pub(crate) fn preflight(prepared: &Prepared, seed: u64, opts: &RunOptions) -> Result<()> {
    let name = &prepared.resolved.spec.name;
    prepared
        .study
        .preflight(&ctx(prepared, seed, opts))
        .map_err(|source| ExperimentError::Unfit {
            experiment: name.clone(),
            source: Box::new(source),
        })
}

/// Runs several prepared experiments on one pool of `opts.jobs` threads and returns each one's
/// report (or error) in the given order. Every seed of every experiment is one task of the
/// pool, so at most `jobs` seeds run at once, as in one experiment's run, but a thread that
/// finishes its experiment's seeds takes the next experiment's instead of waiting for the
/// slowest seed (a 5-seed experiment on 2 threads otherwise leaves one idle for a third of it).
pub fn run_all_prepared(
    prepared: &[Prepared],
    opts: &RunOptions,
) -> Result<Vec<Result<RunReport>>> {
    check_jobs(opts.jobs)?;
    Ok(pool(opts.jobs)?.install(|| prepared.par_iter().map(|p| run_prepared(p, opts)).collect()))
}

/// Runs one prepared experiment and publishes its run directory. Seeds run in parallel.
pub fn run_prepared(prepared: &Prepared, opts: &RunOptions) -> Result<RunReport> {
    let resolved = &prepared.resolved;
    let spec = &resolved.spec;
    check_jobs(opts.jobs)?;
    let seeds = run_seeds_of(spec, opts)?;
    if let Some(&first) = seeds.first() {
        preflight(prepared, first, opts)?;
    }
    let identity = Identity::of_read(
        prepared,
        opts.model.as_deref(),
        &opts.base_dir,
        &opts.inputs,
    )?;
    let start = SystemTime::now();
    let t0 = Instant::now();
    let hash = resolved.hash();
    let identity_hash = identity.hash();
    let label = match &opts.label {
        Some(l) => {
            super::check_label(l)?;
            format!("{l}-")
        }
        None => String::new(),
    };
    let base_id = format!(
        "{}-{label}{}-{}",
        provenance::compact_stamp(start),
        run_dir::seeds_label(&seeds),
        &identity_hash[..8]
    );
    let exp_dir = opts.out.join(&spec.name);
    for note in run_dir::clean_stale_partials(&exp_dir) {
        eprintln!("note: {note}");
    }
    let (mut run_id, partial) = run_dir::reserve(&exp_dir, &base_id)?;
    let result = (|| -> Result<RunReport> {
        // The seeds, then their files.
        let ok = run_seeds(prepared, &seeds, opts)?;
        for (seed, o) in &ok {
            run_dir::write_seed(&partial, &spec.name, *seed, o)?;
        }
        // The run-level files: metrics, claims, the resolved spec.
        check_claim_metrics(spec, ok.iter().flat_map(|(_, o)| o.metrics.keys()))?;
        let claims = evaluate_claims(spec, &ok);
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
        write_file(
            &partial.join("claims.json"),
            &to_json("claims.json", &claims)?,
        )?;
        write_file(
            &partial.join("spec.resolved.toml"),
            resolved.to_toml_string_with(&identity).as_bytes(),
        )?;
        // Provenance, and publication under a name no other run has taken.
        let (git_revision, git_dirty) = provenance::git_revision(&opts.base_dir);
        let mut prov = Provenance {
            experiment: spec.name.clone(),
            run_id: run_id.clone(),
            seeds: seeds.clone(),
            git_revision,
            git_dirty,
            mujoco_version: prepared.engine.clone(),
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
            identity: identity_hash.clone(),
            inputs: identity.inputs.clone(),
            label: opts.label.clone(),
        };
        let prov_path = partial.join("provenance.toml");
        write_file(&prov_path, to_toml("provenance.toml", &prov)?.as_bytes())?;
        let run_dir = run_dir::publish(&partial, &exp_dir, &base_id, &mut run_id, |id| {
            prov.run_id = id.to_string();
            write_file(&prov_path, to_toml("provenance.toml", &prov)?.as_bytes())
        })?;
        prov.run_id = run_id.clone();
        Ok(RunReport {
            experiment: spec.name.clone(),
            run_dir,
            claims,
            metrics,
            provenance: prov,
        })
    })();
    if result.is_err() {
        let _ = std::fs::remove_dir_all(&partial);
    }
    result
}

/// Prepares a spec and runs it (one experiment).
pub fn run_spec(spec: &Spec, registry: &Registry, opts: &RunOptions) -> Result<RunReport> {
    run_prepared(&prepare(spec, registry, &opts.overrides)?, opts)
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
        spec::refuse_duplicate_names(&specs)?;
        spec::sort_in_claim_order(&mut specs);
        Ok(specs)
    } else {
        Ok(vec![Spec::load(&spec::locate(target, dir)?)?])
    }
}

/// Prints one experiment's claims table.
pub fn print_report(r: &RunReport, out: &mut dyn Write) -> Result<()> {
    let seeds: Vec<String> = r.provenance.seeds.iter().map(|s| s.to_string()).collect();
    writeln!(
        out,
        "\n{}  (seeds {}; {:.1} s)  -> {}",
        r.experiment,
        seeds.join(","),
        r.provenance.duration_s,
        r.run_dir.display()
    )
    .map_err(ExperimentError::Output)?;
    if r.claims.is_empty() {
        writeln!(out, "  (no claims declared)").map_err(ExperimentError::Output)?;
    } else {
        write!(out, "{}", claims::format_table(&r.claims)).map_err(ExperimentError::Output)?;
    }
    Ok(())
}

/// `sensorimotor run <name|all|path.toml>`: prepares every named spec first (a bad spec stops
/// everything before anything runs), then runs each, printing its claims table.
/// Returns [`Outcome::Fail`] if any claim failed.
pub fn run_target(
    target: &str,
    registry: &Registry,
    opts: &RunOptions,
    out: &mut dyn Write,
) -> Result<Outcome> {
    check_jobs(opts.jobs)?;
    if let Some(l) = &opts.label {
        super::check_label(l)?;
    }
    let specs = specs_for_target(target, &opts.experiments_dir)?;
    let prepared = specs
        .iter()
        .map(|s| prepare(s, registry, &opts.overrides))
        .collect::<Result<Vec<_>>>()?;
    // After the keys are checked: a wrong key is the first thing to fix.
    if let Some(s) = specs.iter().find(|s| s.claims.is_empty() && !s.no_claims) {
        return Err(ExperimentError::InvalidKey {
            origin: s
                .source
                .as_ref()
                .map_or_else(|| format!("experiment `{}`", s.name), |p| p.display().to_string()),
            key: "claims".into(),
            reason: "declares no claims, so its run would pass on nothing; add a `[claims.NAME]` table (see docs/FORMATS.md), or set `no_claims = true` at the top to run it as a measurement only".into(),
        });
    }
    for p in &prepared {
        run_seeds_of(&p.resolved.spec, opts)?;
    }
    let mut outcome = Outcome::Pass;
    let t0 = Instant::now();
    let opts = &RunOptions {
        true_model: opts.true_model.or(Some(target != "all")),
        ..opts.clone()
    };
    if opts.true_model == Some(false) {
        writeln!(
            out,
            "(true-model baselines skipped: `--true-model true` runs them, about a second per decision)"
        )
.map_err(ExperimentError::Output)?;
    }
    for r in run_all_prepared(&prepared, opts)? {
        let r = r?;
        print_report(&r, out)?;
        if !r.passed() {
            outcome = Outcome::Fail;
        }
    }
    if prepared.len() > 1 {
        writeln!(
            out,
            "\n{} experiments in {:.1} s: {}",
            prepared.len(),
            t0.elapsed().as_secs_f64(),
            if outcome == Outcome::Pass {
                "all claims pass"
            } else {
                "some claims FAIL"
            }
        )
        .map_err(ExperimentError::Output)?;
    }
    Ok(outcome)
}

/// `run --print-spec`: the resolved spec(s) as TOML, without running (each checked by its study).
pub fn print_resolved(
    target: &str,
    registry: &Registry,
    opts: &RunOptions,
    out: &mut dyn Write,
) -> Result<()> {
    for s in specs_for_target(target, &opts.experiments_dir)? {
        let p = prepare(&s, registry, &opts.overrides)?;
        let identity = Identity::of(&p, opts.model.as_deref(), &opts.base_dir)?;
        writeln!(out, "{}", p.resolved.to_toml_string_with(&identity))
            .map_err(ExperimentError::Output)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exit_codes() {
        assert_eq!(exit_code::<()>(&Ok(Outcome::Pass)), 0);
        assert_eq!(exit_code::<()>(&Ok(Outcome::Fail)), 1);
        assert_eq!(exit_code(&Err::<Outcome, _>(())), 2);
    }
}
