//! `sensorimotor fit` and `sensorimotor predict`.
//!
//! `fit` trains the forward model on logged data and prints, per output, the log marginal
//! likelihood, `sf`, `sn`, every `lambda_j` by input name and the kept inputs. With `--out` it
//! writes JSON:
//!
//! ```text
//! { "fit_seconds": f64,
//!   "inputs": [name..], "output_names": [name..],
//!   "outputs": [ { "name", "log_marginal_likelihood" (the kept-input model's),
//!                  "log_marginal_likelihood_full" (before relevance pruning, all inputs),
//!                  "signal_var" (sf), "noise_std" (sn),
//!                  "inv_sq_lengthscales": { input name: lambda }, "kept_inputs": [input name..],
//!                  "n_samples", "jitter", "relevance_weights": { input name: weight } } .. ],
//!   "model": <the ForwardModel: hyperparameters, training sets, settings> }
//! ```
//!
//! `lambda` of a dropped input is the value it had at the fit that dropped it. `predict` reads
//! `model` back and writes `<output>.mean` and `<output>.var` (latent variance) per row.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::Context;
use clap::Args;
use serde::{Deserialize, Serialize};

use sensorimotor::data::{write_csv, Table};
use sensorimotor::model::{ForwardModel, ForwardModelConfig};
use sensorimotor::util::limits;

#[derive(Debug, Args)]
pub struct FitArgs {
    /// CSV of logged data with a header row.
    pub data: PathBuf,
    /// Input columns, comma-separated.
    #[arg(long, value_delimiter = ',', required = true)]
    pub inputs: Vec<String>,
    /// Output columns, comma-separated.
    #[arg(long, value_delimiter = ',', required = true)]
    pub outputs: Vec<String>,
    /// Where to write the fitted model (JSON).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Keep every input (no relevance determination).
    #[arg(long)]
    pub no_relevance: bool,
    /// Random starts of each output's hyperparameter fit beyond the data-scaled, linear-regime
    /// and polish starts (a count, >= 0). Fits of at most 50 rows run at least 8 (they take
    /// milliseconds; the library's `small_restarts`).
    #[arg(long, value_name = "N", default_value_t = ForwardModelConfig::default().fit.restarts,
          value_parser = parse_restarts, allow_hyphen_values = true)]
    pub restarts: usize,
    /// Rprop iteration budget of each start (iterations, >= 1; one iteration is one evaluation
    /// of the log marginal likelihood and its gradient).
    #[arg(long, value_name = "N", default_value_t = ForwardModelConfig::default().fit.rprop.max_iters,
          value_parser = parse_max_iters, allow_hyphen_values = true)]
    pub max_iters: usize,
    /// Drop an input whose relevance weight (its sensitivity relative to the strongest input's,
    /// unitless) is below this; in [0, 1), 0 keeps every input that matters at all.
    #[arg(long, value_name = "W", default_value_t = ForwardModelConfig::default().relevance_threshold,
          value_parser = parse_relevance_threshold, allow_hyphen_values = true)]
    pub relevance_threshold: f64,
    /// Seed of the random starts (an integer in [0, 2^64)); output i uses seed + i. The same
    /// data and seed give the same model, bit for bit, whatever the thread count.
    #[arg(long, value_name = "SEED", default_value_t = ForwardModelConfig::default().fit.seed,
          value_parser = parse_seed, allow_hyphen_values = true)]
    pub seed: u64,
    /// Sample budget: data with more rows is refused (the exact GP's fit costs O(N^3) per
    /// likelihood evaluation), unless `--subsample` (rows, 2..=2000).
    #[arg(long, value_name = "N", default_value_t = limits::FIT_DEFAULT_MAX_SAMPLES,
          value_parser = parse_max_samples, allow_hyphen_values = true)]
    pub max_samples: usize,
    /// Above the sample budget, fit a random subset of `--max-samples` rows (drawn from
    /// `--seed`, kept in file order) instead of refusing.
    #[arg(long)]
    pub subsample: bool,
}

fn parse_max_samples(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(v) if (2..=limits::MAX_MODEL_SAMPLES).contains(&v) => Ok(v),
        Ok(v) => Err(format!(
            "{v} is outside 2..={} (MAX_MODEL_SAMPLES: the exact GP's fit costs O(N^3) per likelihood evaluation)",
            limits::MAX_MODEL_SAMPLES
        )),
        Err(_) => Err(format!(
            "`{s}` is not a whole number of rows in 2..={} (e.g. 1000)",
            limits::MAX_MODEL_SAMPLES
        )),
    }
}

fn parse_restarts(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(v) if v <= limits::MAX_FIT_RESTARTS => Ok(v),
        Ok(v) => Err(format!(
            "{v} is above MAX_FIT_RESTARTS = {} (random starts per output)",
            limits::MAX_FIT_RESTARTS
        )),
        Err(_) => Err(format!(
            "`{s}` is not a count of starts: give a whole number in 0..={} (e.g. 8)",
            limits::MAX_FIT_RESTARTS
        )),
    }
}

fn parse_seed(s: &str) -> Result<u64, String> {
    s.parse::<u64>()
        .map_err(|_| format!("`{s}` is not a seed: give a whole number in [0, 2^64) (e.g. 0)"))
}

fn parse_max_iters(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(0) => Err("must be at least 1 (Rprop iterations per start)".into()),
        Ok(v) if v > limits::MAX_FIT_ITERS => Err(format!(
            "{v} is above MAX_FIT_ITERS = {} (Rprop iterations per start)",
            limits::MAX_FIT_ITERS
        )),
        Ok(v) => Ok(v),
        Err(_) => Err(format!(
            "`{s}` is not a whole number of iterations in 1..={} (e.g. 200)",
            limits::MAX_FIT_ITERS
        )),
    }
}

fn parse_relevance_threshold(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if (0.0..1.0).contains(&v) => Ok(v),
        Ok(v) => Err(format!(
            "{v} is outside [0, 1): the threshold is a fraction of the strongest input's weight (e.g. 0.01)"
        )),
        Err(_) => Err(format!("`{s}` is not a number (e.g. 0.01)")),
    }
}

#[derive(Debug, Args)]
pub struct PredictArgs {
    /// A model written by `sensorimotor fit --out`.
    pub model: PathBuf,
    /// CSV with (at least) the model's input columns.
    pub data: PathBuf,
    /// Output CSV: `<output>.mean` and `<output>.var` per row (`.var` the latent variance, of the
    /// noise-free function: add `noise_std^2` from the model JSON for a new observation's).
    #[arg(long)]
    pub out: PathBuf,
}

/// One output's summary in `model.json`.
#[derive(Debug, Serialize, Deserialize)]
struct OutputSummary {
    name: String,
    log_marginal_likelihood: f64,
    /// Before relevance pruning; absent in files written before it was recorded.
    #[serde(default)]
    log_marginal_likelihood_full: Option<f64>,
    signal_var: f64,
    noise_std: f64,
    inv_sq_lengthscales: BTreeMap<String, f64>,
    kept_inputs: Vec<String>,
    n_samples: usize,
    jitter: f64,
    relevance_weights: BTreeMap<String, f64>,
}

/// The whole `model.json`.
#[derive(Debug, Serialize, Deserialize)]
struct ModelFile {
    fit_seconds: f64,
    inputs: Vec<String>,
    output_names: Vec<String>,
    outputs: Vec<OutputSummary>,
    model: ForwardModel,
}

/// Refuses an output path that is one of the command's inputs (it would be replaced).
fn check_out_not_input(
    flag: &str,
    out: &std::path::Path,
    inputs: &[&std::path::Path],
) -> anyhow::Result<()> {
    for input in inputs {
        if sensorimotor::util::same_file(out, input) {
            anyhow::bail!(
                "{flag} {}: is the input {}; writing there would replace it: choose another output path",
                out.display(),
                input.display()
            );
        }
    }
    Ok(())
}

/// A seeded random subset of `k` of the indices `0..n`, in increasing order.
fn subsample_rows(n: usize, k: usize, seed: u64) -> Vec<usize> {
    use rand::seq::index::sample;
    use rand::SeedableRng;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_5ab5_a3b1_e000);
    let mut idx = sample(&mut rng, n, k).into_vec();
    idx.sort_unstable();
    idx
}

/// Progress of a fit on stderr: a bar on a terminal; otherwise, for large data, a line per
/// output (a fit of N rows costs O(N^3) per likelihood evaluation: minutes at N = 1000).
struct FitProgress {
    bar: Option<indicatif::ProgressBar>,
    lines: bool,
    n: usize,
    done: std::sync::atomic::AtomicUsize,
    t0: Instant,
    names: Vec<String>,
}

impl FitProgress {
    fn new(rows: usize, names: &[String]) -> Self {
        use std::io::IsTerminal;
        let terminal = std::io::stderr().is_terminal();
        let bar = terminal.then(|| {
            let pb = indicatif::ProgressBar::new(names.len() as u64);
            if let Ok(style) = indicatif::ProgressStyle::with_template(
                "fit [{elapsed_precise}] {wide_bar} {pos}/{len} outputs",
            ) {
                pb.set_style(style);
            }
            pb
        });
        let lines = !terminal && rows >= 500;
        if lines {
            eprintln!(
                "fit: {} outputs on {rows} rows (the fit costs O(N^3) per evaluation: this can take minutes)",
                names.len()
            );
        }
        FitProgress {
            bar,
            lines,
            n: names.len(),
            done: Default::default(),
            t0: Instant::now(),
            names: names.to_vec(),
        }
    }

    fn output_done(&self, i: usize) {
        let k = self.done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        if let Some(b) = &self.bar {
            b.inc(1);
        }
        if self.lines {
            eprintln!(
                "fit: output {} done ({k}/{}, {:.1} s)",
                self.names[i],
                self.n,
                self.t0.elapsed().as_secs_f64()
            );
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

fn check_names(kind: &str, names: &[String]) -> anyhow::Result<()> {
    for (i, n) in names.iter().enumerate() {
        if n.trim().is_empty() {
            anyhow::bail!("--{kind}: name {} is empty", i + 1);
        }
        if names[..i].contains(n) {
            anyhow::bail!("--{kind}: `{n}` is given twice");
        }
    }
    Ok(())
}

pub fn run_fit(a: FitArgs, given: &super::Given) -> anyhow::Result<ExitCode> {
    if a.no_relevance {
        given.refuse(
            &[("relevance_threshold", "--relevance-threshold")],
            "with --no-relevance (every input is kept, so none is dropped below a threshold)",
        )?;
    }
    check_names("inputs", &a.inputs)?;
    check_names("outputs", &a.outputs)?;
    if let Some(both) = a.outputs.iter().find(|o| a.inputs.contains(o)) {
        anyhow::bail!(
            "`{both}` is in both --inputs and --outputs: a model that predicts a column from itself means nothing; give each column one role"
        );
    }
    if let Some(out) = &a.out {
        check_out_not_input("--out", out, &[&a.data])?;
    }
    let table = Table::read(&a.data)?;
    let mut x = table.numeric(&a.inputs)?;
    let mut y = table.numeric(&a.outputs)?;
    if x.len() > a.max_samples {
        if !a.subsample {
            anyhow::bail!(
                "{} has {} rows, above the sample budget of {} (--max-samples, at most MAX_MODEL_SAMPLES = {}; the fit costs O(N^3) per likelihood evaluation): pass --subsample to fit a seeded random subset of {} rows, or raise --max-samples",
                a.data.display(),
                x.len(),
                a.max_samples,
                limits::MAX_MODEL_SAMPLES,
                a.max_samples
            );
        }
        let keep = subsample_rows(x.len(), a.max_samples, a.seed);
        eprintln!(
            "note: fitting a random subset of {} of the {} rows of {} (--subsample, seed {})",
            keep.len(),
            x.len(),
            a.data.display(),
            a.seed
        );
        x = keep.iter().map(|&i| x[i].clone()).collect();
        y = keep.iter().map(|&i| y[i].clone()).collect();
    }
    check_fittable(&a.data, &x, &a.inputs, &y, &a.outputs)?;
    let mut cfg = ForwardModelConfig {
        relevance: !a.no_relevance,
        relevance_threshold: a.relevance_threshold,
        ..Default::default()
    };
    cfg.fit.restarts = a.restarts;
    cfg.fit.rprop.max_iters = a.max_iters;
    cfg.fit.seed = a.seed;
    cfg.max_samples = cfg.max_samples.max(x.len());
    let t = Instant::now();
    let progress = FitProgress::new(x.len(), &a.outputs);
    let model =
        ForwardModel::fit_with_progress(&x, &y, a.inputs.clone(), a.outputs.clone(), cfg, &|i| {
            progress.output_done(i)
        });
    progress.finish();
    let model = model.with_context(|| format!("fitting {}", a.data.display()))?;
    let fit_seconds = t.elapsed().as_secs_f64();
    let mut outputs = Vec::new();
    for (i, name) in a.outputs.iter().enumerate() {
        let gp = model.gp(i);
        let lam = model.inv_sq_lengthscales_full(i);
        let w = model.relevance_weights(i);
        let s = OutputSummary {
            name: name.clone(),
            log_marginal_likelihood: gp.log_marginal_likelihood(),
            log_marginal_likelihood_full: Some(model.log_marginal_likelihood_full(i))
                .filter(|v| v.is_finite()),
            signal_var: gp.signal_var(),
            noise_std: gp.noise_std(),
            inv_sq_lengthscales: a.inputs.iter().cloned().zip(lam.iter().cloned()).collect(),
            kept_inputs: model
                .kept_inputs(i)
                .iter()
                .map(|&k| a.inputs[k].clone())
                .collect(),
            n_samples: model.n_samples(i),
            jitter: gp.jitter(),
            relevance_weights: a.inputs.iter().cloned().zip(w.iter().cloned()).collect(),
        };
        println!(
            "output {}: n_samples {}, log_marginal_likelihood {:.6} (before pruning {:.6}), sf {:.6e}, sn {:.6e}{}",
            s.name,
            s.n_samples,
            s.log_marginal_likelihood,
            model.log_marginal_likelihood_full(i),
            s.signal_var,
            s.noise_std,
            if s.jitter > 0.0 {
                format!(", jitter {:.3e}", s.jitter)
            } else {
                String::new()
            }
        );
        let lam_txt: Vec<String> = a
            .inputs
            .iter()
            .zip(lam)
            .map(|(n, l)| format!("{n} {l:.4e}"))
            .collect();
        println!("  lambda: {}", lam_txt.join(", "));
        println!("  kept: {}", s.kept_inputs.join(", "));
        outputs.push(s);
    }
    println!("fit_seconds {fit_seconds:.4}");
    let file = ModelFile {
        fit_seconds,
        inputs: a.inputs.clone(),
        output_names: a.outputs.clone(),
        outputs,
        model,
    };
    // What is written is what `predict` accepts: the file read back passes its checks and
    // predicts the training inputs finitely.
    let json = serde_json::to_vec_pretty(&file)?;
    usable_model(&json, &x, &a.data)?;
    if let Some(out) = &a.out {
        sensorimotor::util::write_atomic_output(out, &json)
            .with_context(|| format!("writing {}", out.display()))?;
        println!("wrote {}", out.display());
    } else {
        // The summary above is all a fit without `--out` leaves: say so, and how to keep it.
        eprintln!(
            "note: the model was not saved (no --out); give --out model.json to save it for `predict`"
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// Largest magnitude of a value `fit` accepts: the GP squares differences and values, and the
/// square of anything larger overflows (f64 reaches about 1.8e308).
const MAX_FIT_MAGNITUDE: f64 = 1e150;

/// Refuses data no GP fit can make meaningful, naming the column: fewer than two rows, values
/// whose squares overflow, an input or output that never varies.
fn check_fittable(
    data: &std::path::Path,
    x: &[Vec<f64>],
    inputs: &[String],
    y: &[Vec<f64>],
    outputs: &[String],
) -> anyhow::Result<()> {
    if x.len() < 2 {
        anyhow::bail!(
            "{}: {} data row(s): a fit needs at least 2 (the GP's scales come from the data's spread)",
            data.display(),
            x.len()
        );
    }
    for (rows, names, kind) in [(x, inputs, "input"), (y, outputs, "output")] {
        for (j, name) in names.iter().enumerate() {
            let col = rows.iter().map(|r| r[j]);
            let (lo, hi) = col.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            });
            let big = lo.abs().max(hi.abs());
            if big > MAX_FIT_MAGNITUDE {
                anyhow::bail!(
                    "{}: {kind} column `{name}` holds {:e}, beyond {MAX_FIT_MAGNITUDE:e} in magnitude: the fit squares its values, which then overflow; rescale the column (e.g. to SI units)",
                    data.display(),
                    if hi.abs() >= lo.abs() { hi } else { lo }
                );
            }
            if lo == hi {
                anyhow::bail!(
                    "{}: {kind} column `{name}` is {lo} in every row: {}",
                    data.display(),
                    if kind == "input" {
                        "it tells the fit nothing; leave it out of --inputs"
                    } else {
                        "there is nothing to fit; leave it out of --outputs"
                    }
                );
            }
        }
    }
    Ok(())
}

/// Refuses to write a model that `predict` would reject: `json` read back must pass
/// [`check_model_file`], have a finite likelihood per output and predict every training input
/// finitely.
fn usable_model(json: &[u8], x: &[Vec<f64>], data: &std::path::Path) -> anyhow::Result<()> {
    let fail = |what: String| {
        anyhow::anyhow!(
            "fitting {}: {what}; no model written: rescale or clean the data (see `sensorimotor fit --help`)",
            data.display()
        )
    };
    let file: ModelFile = serde_json::from_slice(json)
        .map_err(|e| fail(format!("the model does not read back ({e})")))?;
    check_model_file(&file, data).map_err(|e| fail(format!("the model would be refused: {e}")))?;
    if let Some(o) = file
        .outputs
        .iter()
        .find(|o| !o.log_marginal_likelihood.is_finite())
    {
        return Err(fail(format!(
            "output `{}` has no finite log marginal likelihood",
            o.name
        )));
    }
    for (r, (m, v)) in file.model.predict_batch(x).iter().enumerate() {
        if let Some(k) =
            (0..m.len()).find(|&k| !(m[k].is_finite() && v[k].is_finite() && v[k] >= 0.0))
        {
            return Err(fail(format!(
                "output `{}` predicts row {} non-finitely (mean {}, variance {})",
                file.output_names[k],
                r + 1,
                m[k],
                v[k]
            )));
        }
    }
    Ok(())
}

/// The model file's summary must describe its model (an edited file is refused, not used).
fn check_model_file(file: &ModelFile, path: &std::path::Path) -> anyhow::Result<()> {
    let m = &file.model;
    let bad = |what: String| {
        anyhow::anyhow!(
            "{}: {what}: the file was edited or truncated; refit it with `sensorimotor fit`",
            path.display()
        )
    };
    m.validate()
        .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    // Each prediction solves against every output's training set.
    for i in 0..m.n_outputs() {
        if m.n_samples(i) > limits::MAX_MODEL_SAMPLES {
            return Err(bad(format!(
                "output `{}` has {} training samples, above MAX_MODEL_SAMPLES = {}",
                m.output_names()[i],
                m.n_samples(i),
                limits::MAX_MODEL_SAMPLES
            )));
        }
    }
    if m.input_names().len() > limits::MAX_CSV_COLUMNS {
        return Err(bad(format!(
            "{} inputs, above MAX_CSV_COLUMNS = {}",
            m.input_names().len(),
            limits::MAX_CSV_COLUMNS
        )));
    }
    if file.inputs != m.input_names() {
        return Err(bad(format!(
            "`inputs` {:?} differ from the model's input names {:?}",
            file.inputs,
            m.input_names()
        )));
    }
    if file.output_names != m.output_names() {
        return Err(bad(format!(
            "`output_names` {:?} differ from the model's {:?}",
            file.output_names,
            m.output_names()
        )));
    }
    if file.outputs.len() != m.n_outputs() {
        return Err(bad(format!(
            "{} output summaries for {} outputs",
            file.outputs.len(),
            m.n_outputs()
        )));
    }
    for (i, o) in file.outputs.iter().enumerate() {
        let kept: Vec<String> = m
            .kept_inputs(i)
            .iter()
            .map(|&k| m.input_names()[k].clone())
            .collect();
        if o.name != m.output_names()[i] || o.kept_inputs != kept {
            return Err(bad(format!(
                "output summary {} (`{}`, kept {:?}) does not match the model's output `{}` (kept {:?})",
                i + 1,
                o.name,
                o.kept_inputs,
                m.output_names()[i],
                kept
            )));
        }
    }
    Ok(())
}

/// Parses a model file; an error names the field (`model.outputs[0].gp`) and says what it
/// should hold in JSON's words, not Rust's (`a number`, not `f64`).
fn read_model_file(text: &str) -> Result<ModelFile, String> {
    let mut v: serde_json::Value =
        serde_json::from_str(text).map_err(|e| format!("not JSON ({e})"))?;
    if !v.is_object() {
        return Err(
            "the top level is not a JSON object with the keys fit_seconds, inputs, output_names, outputs and model"
                .to_string(),
        );
    }
    if let Some(cfg) = v.pointer_mut("/model/cfg") {
        ForwardModelConfig::upgrade_flat_json(cfg);
    }
    serde_path_to_error::deserialize(v).map_err(|e| {
        let path = e.path().to_string();
        let what = sensorimotor::util::plain_serde_message(&e.into_inner().to_string());
        if path == "." {
            what
        } else {
            format!("`{path}`: {what}")
        }
    })
}

pub fn run_predict(a: PredictArgs) -> anyhow::Result<ExitCode> {
    check_out_not_input("--out", &a.out, &[&a.model, &a.data])?;
    // A model of MAX_MODEL_SAMPLES rows per output is a few MB of JSON; refuse what would not
    // fit in memory before reading it.
    let size = std::fs::metadata(&a.model)
        .with_context(|| format!("reading {}", a.model.display()))?
        .len();
    if size > limits::MAX_CSV_BYTES {
        anyhow::bail!(
            "{}: {size} bytes is larger than a model written by `sensorimotor fit` can be (at most MAX_CSV_BYTES = {} bytes)",
            a.model.display(),
            limits::MAX_CSV_BYTES
        );
    }
    let text = std::fs::read_to_string(&a.model)
        .with_context(|| format!("reading {}", a.model.display()))?;
    let file = read_model_file(&text).map_err(|e| {
        anyhow::anyhow!(
            "{} is not a model written by `sensorimotor fit --out`: {e}; refit it with `sensorimotor fit`",
            a.model.display()
        )
    })?;
    check_model_file(&file, &a.model)?;
    let model = file.model;
    let table = Table::read(&a.data)?;
    let x = table.numeric(model.input_names())?;
    let preds = model.predict_batch(&x);
    if preds.len() != x.len() {
        anyhow::bail!(
            "predicted {} rows for the {} rows of {} (a bug)",
            preds.len(),
            x.len(),
            a.data.display()
        );
    }
    for (r, (m, v)) in preds.iter().enumerate() {
        let bad = m
            .iter()
            .zip(v)
            .position(|(mi, vi)| !(mi.is_finite() && vi.is_finite() && *vi >= 0.0));
        if let Some(o) = bad {
            anyhow::bail!(
                "{}: row {} gives a non-finite or negative prediction for output `{}` (mean {}, variance {}) from model {}: refit the model (`sensorimotor fit`)",
                a.data.display(),
                r + 1,
                model.output_names()[o],
                m[o],
                v[o],
                a.model.display()
            );
        }
    }
    let header: Vec<String> = model
        .output_names()
        .iter()
        .flat_map(|n| [format!("{n}.mean"), format!("{n}.var")])
        .collect();
    let rows: Vec<Vec<f64>> = preds
        .iter()
        .map(|(m, v)| m.iter().zip(v).flat_map(|(mi, vi)| [*mi, *vi]).collect())
        .collect();
    write_csv(&a.out, &header, &rows)?;
    println!("wrote {} rows to {}", rows.len(), a.out.display());
    Ok(ExitCode::SUCCESS)
}
