//! `sensorimotor model info` and `sensorimotor babble`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::{Args, Subcommand};

use sensorimotor::env::{Arm, ArmConfig, BabbleDraw, JointKind};

#[derive(Debug, Subcommand)]
pub enum ModelCommand {
    /// Print the controlled joints (name, range, action bounds, usable effort), the timestep, the
    /// control period, and what the environment applies with the default `arm.env` settings:
    /// gravity compensation, the safety controller, the payload body and the stock PID's gains.
    Info {
        /// Path to the MJCF file.
        mjcf: PathBuf,
    },
}

#[derive(Debug, Args)]
pub struct BabbleArgs {
    /// Path to the MJCF file.
    #[arg(long)]
    pub model: PathBuf,
    /// Number of (S, A, dS) samples (one per control period).
    #[arg(long, value_parser = super::args::babble_samples, allow_hyphen_values = true)]
    pub samples: usize,
    /// Seed of the random actions (same seed, same CSV, bit for bit).
    #[arg(long, default_value_t = 0, value_parser = super::args::seed, allow_hyphen_values = true)]
    pub seed: u64,
    /// Output CSV (columns q.<joint>, qd.<joint>, tau.<joint>, dq.<joint>, dqd.<joint>).
    #[arg(long)]
    pub out: PathBuf,
    /// Payload in the gripper (kg, 0..=2; needs a body named "payload").
    #[arg(long, default_value_t = 0.0, value_parser = super::args::payload_kg, allow_hyphen_values = true)]
    pub payload_kg: f64,
    /// Control period (s); default 0.5.
    #[arg(long, value_parser = super::args::control_period_s, allow_hyphen_values = true)]
    pub control_period_s: Option<f64>,
    /// How each joint's action is drawn (`arm.env.babble_draw`): `sensed` (default: an
    /// amplitude per joint learned from the safety controller's cuts), `usable_effort` (within
    /// the effort `model info` prints), `uniform` (the paper's, over the bounds) or `log_uniform`.
    #[arg(long, default_value = "sensed", value_parser = parse_draw)]
    pub draw: BabbleDraw,
}

fn parse_draw(s: &str) -> Result<BabbleDraw, String> {
    s.parse()
}

fn load(path: &std::path::Path, cfg: ArmConfig) -> anyhow::Result<Arm> {
    let arm = Arm::from_file(path, cfg).map_err(anyhow::Error::from)?;
    for w in arm.load_warnings() {
        eprintln!("warning: MuJoCo, loading {}: {w}", path.display());
    }
    Ok(arm)
}

fn fmt_range(r: Option<(f64, f64)>) -> String {
    match r {
        Some((lo, hi)) => format!("[{lo:.4}, {hi:.4}]"),
        None => "continuous".to_string(),
    }
}

pub fn run_model(c: ModelCommand) -> anyhow::Result<ExitCode> {
    match c {
        ModelCommand::Info { mjcf } => {
            let arm = load(&mjcf, ArmConfig::default())?;
            let mut out = String::new();
            out.push_str(&format!("model: {}\n", mjcf.display()));
            out.push_str(&format!(
                "mujoco: {}\n",
                sensorimotor::mujoco::version_string().unwrap_or_else(|_| "?".into())
            ));
            out.push_str(&format!("timestep: {} s\n", arm.timestep()));
            out.push_str(&format!(
                "control period: {} s ({} steps)\n",
                arm.control_period(),
                arm.substeps()
            ));
            out.push_str(&format!("payload: {} kg\n", arm.payload()));
            out.push_str(&format!("controlled joints: {}\n", arm.n_joints()));
            let usable = arm.usable_effort()?;
            let rows: Vec<Vec<String>> = arm
                .joints()
                .iter()
                .zip(&usable)
                .map(|(j, u)| {
                    let kind = match j.kind {
                        JointKind::Hinge => "hinge",
                        JointKind::Slide => "slide",
                    };
                    let (lo, hi) = j.action_bounds;
                    vec![
                        j.name.clone(),
                        kind.to_string(),
                        fmt_range(j.range),
                        format!("[{lo}, {hi}]"),
                        format!("{u:.4}"),
                        j.actuator_name.clone(),
                    ]
                })
                .collect();
            let header = [
                "name",
                "kind",
                "range",
                "action bounds",
                "usable effort",
                "actuator",
            ];
            // The joints' table, indented under "controlled joints".
            for line in sensorimotor::util::text_table(&header, &rows).lines() {
                out.push_str(&format!("  {line}\n"));
            }
            out.push_str(
                "usable effort: the effort (N m or N) that takes the joint from rest to the velocity limit within one control period (inertia at the home pose with armature, damping), capped by the bound; the `usable_effort` babbling draw uses it\n",
            );
            // What the environment applies to the arm (default `arm.env` settings).
            out.push_str(&arm.env_report(&Default::default())?.detailed());
            let other = arm.uncontrolled_joints();
            if !other.is_empty() {
                out.push_str(&format!(
                    "uncontrolled joints (no motor actuator; not in the state): {}\n",
                    other.join(", ")
                ));
            }
            print!("{out}");
            Ok(ExitCode::SUCCESS)
        }
    }
}

pub fn run_babble(a: BabbleArgs) -> anyhow::Result<ExitCode> {
    if a.samples == 0 {
        anyhow::bail!("--samples must be at least 1");
    }
    let max = sensorimotor::util::limits::MAX_BABBLE_SAMPLES;
    if a.samples > max {
        anyhow::bail!(
            "--samples {} is above MAX_BABBLE_SAMPLES = {max}: each sample is one control period of simulation (its cost: the bounds table of docs/FORMATS.md); babble in several files with other --seed values",
            a.samples
        );
    }
    if sensorimotor::util::same_file(&a.out, &a.model) {
        anyhow::bail!(
            "--out {}: is the model file; writing there would replace it: choose another output path",
            a.out.display()
        );
    }
    let mut cfg = ArmConfig {
        babble_draw: a.draw,
        ..ArmConfig::default()
    };
    if let Some(p) = a.control_period_s {
        cfg.control_period_s = p;
    }
    let mut arm = load(&a.model, cfg)?;
    if a.payload_kg != 0.0 {
        arm.set_payload(a.payload_kg)?;
    }
    // Long babbling (up to MAX_BABBLE_SAMPLES periods) says where it is.
    arm.set_work_reporter(Some(
        sensorimotor::experiment::progress::command_work_reporter("babble"),
    ));
    let samples = arm.babble(a.samples, a.seed)?;
    samples
        .write_csv(&a.out)
        .with_context(|| "writing the babbling samples".to_string())?;
    let unmoved = samples.unmoved();
    for (joint, why) in &unmoved {
        eprintln!("warning: babbling did not move joint `{joint}`: {why}");
    }
    eprintln!(
        "wrote {} samples ({} joints, {:.3} s of simulated time, {} draw) to {}{}",
        samples.len(),
        arm.n_joints(),
        arm.time(),
        a.draw.as_str(),
        a.out.display(),
        if unmoved.is_empty() {
            String::new()
        } else {
            format!("; {} of the joints did not move", unmoved.len())
        }
    );
    Ok(ExitCode::SUCCESS)
}
