//! `sensorimotor fit` and `sensorimotor predict`.
//!
//! `fit` trains the forward model on logged data and prints, per output, the log marginal
//! likelihood, `sf`, `sn`, every `lambda_j` by input name and the kept inputs. With `--out` it
//! writes JSON:
//!
//! ```text
//! { "fit_seconds": f64,
//!   "inputs": [name..], "output_names": [name..],
//!   "outputs": [ { "name", "log_marginal_likelihood", "signal_var" (sf), "noise_std" (sn),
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
}

#[derive(Debug, Args)]
pub struct PredictArgs {
    /// A model written by `sensorimotor fit --out`.
    pub model: PathBuf,
    /// CSV with (at least) the model's input columns.
    pub data: PathBuf,
    /// Output CSV: `<output>.mean` and `<output>.var` per row.
    #[arg(long)]
    pub out: PathBuf,
}

/// One output's summary in `model.json`.
#[derive(Debug, Serialize, Deserialize)]
struct OutputSummary {
    name: String,
    log_marginal_likelihood: f64,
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

pub fn run_fit(a: FitArgs) -> anyhow::Result<ExitCode> {
    check_names("inputs", &a.inputs)?;
    check_names("outputs", &a.outputs)?;
    let table = Table::read(&a.data)?;
    let x = table.numeric(&a.inputs)?;
    let y = table.numeric(&a.outputs)?;
    let mut cfg = ForwardModelConfig {
        relevance: !a.no_relevance,
        ..Default::default()
    };
    cfg.max_samples = cfg.max_samples.max(x.len());
    let t = Instant::now();
    let model = ForwardModel::fit(&x, &y, a.inputs.clone(), a.outputs.clone(), cfg)
        .with_context(|| format!("fitting {}", a.data.display()))?;
    let fit_seconds = t.elapsed().as_secs_f64();
    let mut outputs = Vec::new();
    for (i, name) in a.outputs.iter().enumerate() {
        let gp = model.gp(i);
        let lam = model.inv_sq_lengthscales_full(i);
        let w = model.relevance_weights(i);
        let s = OutputSummary {
            name: name.clone(),
            log_marginal_likelihood: gp.log_marginal_likelihood(),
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
            "output {}: n_samples {}, log_marginal_likelihood {:.6}, sf {:.6e}, sn {:.6e}{}",
            s.name,
            s.n_samples,
            s.log_marginal_likelihood,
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
    if let Some(out) = &a.out {
        let file = ModelFile {
            fit_seconds,
            inputs: a.inputs.clone(),
            output_names: a.outputs.clone(),
            outputs,
            model,
        };
        let json = serde_json::to_vec_pretty(&file)?;
        sensorimotor::util::write_atomic(out, &json)
            .with_context(|| format!("writing {}", out.display()))?;
        println!("wrote {}", out.display());
    }
    Ok(ExitCode::SUCCESS)
}

pub fn run_predict(a: PredictArgs) -> anyhow::Result<ExitCode> {
    let text = std::fs::read_to_string(&a.model)
        .with_context(|| format!("reading {}", a.model.display()))?;
    let file: ModelFile = serde_json::from_str(&text).with_context(|| {
        format!(
            "{} is not a model written by `sensorimotor fit --out`",
            a.model.display()
        )
    })?;
    let model = file.model;
    let table = Table::read(&a.data)?;
    let x = table.numeric(model.input_names())?;
    let preds = model.predict_batch(&x);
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
