//! What the studies share: the arm set-up from `[params]`, targets, the check of the loop's
//! settings, and the tables they write.

use std::path::{Path, PathBuf};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::agent::{Agent, AgentConfig, Record};
use crate::env::{Arm, ArmConfig};
use crate::error::SettingError;
use crate::experiment::study::columns as col;
use crate::experiment::study::{Cell, RunCtx, StudyError, Table};
use crate::experiment::MovedKey;
use crate::util::{limits, Checked, Validate};

/// The arm a study runs on.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ArmSetup {
    /// MJCF file, relative to the experiment root (a spec file's folder, or the folder above an
    /// `experiments/` folder; see `experiment::spec::root_of`), or to the working directory when
    /// given on the command line (default: `models/pr2_right_arm.xml`).
    pub model: String,
    /// Initial pose of the controlled joints (empty: the model's reference pose clamped into
    /// range, see [`initial_pose`]).
    pub initial_q: Vec<f64>,
    /// The simulated arm: its controlled joints (`env.joints`, [`ArmConfig::joints`]), control
    /// period, velocity limit, counterbalance.
    pub env: ArmConfig,
}

impl Default for ArmSetup {
    fn default() -> Self {
        Self {
            model: "models/pr2_right_arm.xml".into(),
            initial_q: Vec::new(),
            env: ArmConfig::default(),
        }
    }
}

impl ArmSetup {
    /// The paper's 2-joint setting (Sec. IV-D, IV-E): the PR2's shoulder pan and shoulder lift,
    /// the other motor-driven joints locked at the home pose.
    pub fn two_joint() -> Self {
        Self {
            env: ArmConfig {
                joints: vec![
                    "r_shoulder_pan_joint".into(),
                    "r_shoulder_lift_joint".into(),
                ],
                ..ArmConfig::default()
            },
            ..Self::default()
        }
    }
}

/// How targets are chosen.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TargetsConfig {
    /// Explicit target positions, one list per target (rad or m, one value per controlled
    /// joint). When empty, `count` seeded targets are drawn.
    pub explicit: Vec<Vec<f64>>,
    /// Number of seeded targets when `explicit` is empty (default: 4).
    pub count: usize,
    /// Size of each seeded step from the previous target, per joint (rad; default: 0.5, the
    /// step of the learning study's reaching claim C3). The sign is random; a step that would leave the
    /// joint's usable range (less `margin`; the soft limits where its safety controller has them,
    /// see [`crate::env::JointInfo::usable_range`]) goes the other way. Continuous joints have no
    /// range.
    pub step: f64,
    /// Distance kept from the joint limits when drawing targets (rad; default: 0.15).
    pub margin: f64,
    /// Control iterations spent on each target (default: 15 = 7.5 s at 0.5 s).
    pub iterations: usize,
    /// A hinge joint has reached its target when within this distance and staying there (rad;
    /// default: 0.05, the reaching claim C3's tolerance).
    pub tolerance: f64,
    /// The same for a slide joint (m; default: 0.02, what a 0.05 rad error moves a point 0.4 m
    /// from the joint's axis, the PR2's upper arm and forearm lengths). An error on an arm
    /// without slide joints when set.
    pub tolerance_m: f64,
}

/// [`TargetsConfig::tolerance_m`]'s default.
pub const DEFAULT_TOLERANCE_M: f64 = 0.02;

impl Default for TargetsConfig {
    fn default() -> Self {
        Self {
            explicit: Vec::new(),
            count: 4,
            step: 0.5,
            margin: 0.15,
            iterations: 15,
            tolerance: 0.05,
            tolerance_m: DEFAULT_TOLERANCE_M,
        }
    }
}

impl Validate for TargetsConfig {
    type Error = SettingError;
    fn validate(&self) -> Result<(), SettingError> {
        let t = self;
        if t.explicit.is_empty() && t.count == 0 {
            return Err(SettingError::rule(
                "count",
                "= 0 with no explicit targets: give at least one",
            ));
        }
        if t.iterations == 0 {
            return Err(SettingError::rule("iterations", "must be at least 1"));
        }
        if t.iterations > limits::MAX_TARGET_ITERATIONS {
            return Err(SettingError::rule(
                "iterations",
                format!(
                    "= {} is above MAX_TARGET_ITERATIONS = {}: each iteration is a control period of simulation and a decision",
                    t.iterations,
                    limits::MAX_TARGET_ITERATIONS
                ),
            ));
        }
        if t.len() > limits::MAX_TARGETS {
            return Err(SettingError::rule(
                if t.explicit.is_empty() {
                    "count"
                } else {
                    "explicit"
                },
                format!(
                    "{} targets are above MAX_TARGETS = {}",
                    t.len(),
                    limits::MAX_TARGETS
                ),
            ));
        }
        if let Some(reason) = limits::over(
            t.len().saturating_mul(t.iterations),
            "MAX_RUN_ITERATIONS",
            limits::MAX_RUN_ITERATIONS,
            "control iterations over the targets (targets x iterations), a period of simulation and a decision each",
        ) {
            return Err(SettingError::rule("iterations", reason));
        }
        if !(t.tolerance.is_finite() && t.tolerance > 0.0) {
            return Err(SettingError::rule(
                "tolerance",
                format!("= {}: must be finite and > 0 (rad)", t.tolerance),
            ));
        }
        if !(t.tolerance_m.is_finite() && t.tolerance_m > 0.0) {
            return Err(SettingError::rule(
                "tolerance_m",
                format!("= {}: must be finite and > 0 (m)", t.tolerance_m),
            ));
        }
        if !(t.step.is_finite() && t.step > 0.0) {
            return Err(SettingError::rule(
                "step",
                format!("= {}: must be finite and > 0 (rad)", t.step),
            ));
        }
        if !(t.margin.is_finite() && t.margin >= 0.0) {
            return Err(SettingError::rule(
                "margin",
                format!("= {}: must be finite and >= 0 (rad)", t.margin),
            ));
        }
        let width = t.explicit.first().map_or(0, Vec::len);
        for (i, target) in t.explicit.iter().enumerate() {
            if target.is_empty() || target.len() != width {
                return Err(SettingError::rule(
                    format!("explicit[{i}]"),
                    format!(
                        "has {} values, target 0 has {width}: give one value per controlled joint in every target",
                        target.len()
                    ),
                ));
            }
            if let Some(v) = target.iter().find(|v| !v.is_finite()) {
                return Err(SettingError::rule(
                    format!("explicit[{i}]"),
                    format!("holds {v}: every target position must be finite"),
                ));
            }
        }
        Ok(())
    }
}

impl TargetsConfig {
    /// The settle tolerance by joint kind (`tolerance` for hinges, `tolerance_m` for slides).
    pub fn tolerance(&self) -> crate::env::Tolerance {
        crate::env::Tolerance {
            rad: self.tolerance,
            m: self.tolerance_m,
        }
    }

    /// The keys (relative to this section) that have no effect with these settings: with
    /// explicit targets, those that shape the seeded ones.
    pub fn inert(&self) -> Vec<crate::util::Inert> {
        if self.explicit.is_empty() {
            return Vec::new();
        }
        ["count", "step", "margin"]
            .into_iter()
            .map(|k| {
                crate::util::Inert::by(
                    k,
                    "explicit",
                    "the targets are the explicit ones, not seeded steps",
                )
            })
            .collect()
    }

    /// How many targets a run visits.
    pub fn len(&self) -> usize {
        if self.explicit.is_empty() {
            self.count
        } else {
            self.explicit.len()
        }
    }

    /// Whether there are none (never, once checked).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// The `[params]` keys of the studies' loop settings that have moved, and where each setting is
/// now: the GP fit's settings are one section of the forward model's, `agent.model.fit` (the
/// GP's own [`crate::gp::GpFitConfig`]), whose Rprop budget is the initial fit's
/// ([`crate::model::MOVED_INTO_FIT`]); the choice of the model the loop acts on is the
/// agent's (`agent.dynamics`, `agent.true_step_factor`; [`crate::model::MOVED_TO_AGENT`]).
pub fn moved_keys() -> Vec<MovedKey> {
    let into_fit = crate::model::MOVED_INTO_FIT
        .iter()
        .map(|(old, new)| MovedKey {
            old: format!("agent.model.{old}"),
            new: format!("agent.model.{new}"),
        });
    let to_agent = crate::model::MOVED_TO_AGENT
        .iter()
        .map(|(old, new)| MovedKey {
            old: format!("agent.model.{old}"),
            new: format!("agent.{new}"),
        });
    // The controlled joints are the environment's (`ArmConfig::joints`).
    let joints = MovedKey {
        old: "arm.joints".into(),
        new: "arm.env.joints".into(),
    };
    into_fit
        .chain(to_agent)
        .chain(std::iter::once(joints))
        .collect()
}

/// The settings every study's loop runs with, each checked by its component: the arm's
/// environment (`params.arm.env`), the agent (`params.agent`) and the targets
/// (`params.targets`).
#[derive(Debug, Clone)]
pub struct RunSettings {
    /// The arm (its `env` checked).
    pub arm: ArmSetup,
    /// The agent's settings.
    pub agent: Checked<AgentConfig>,
    /// The targets.
    pub targets: Checked<TargetsConfig>,
}

impl RunSettings {
    /// The files a run reads: the MJCF model ([`model_path`]); part of the result's identity
    /// ([`crate::experiment::study::Study::inputs`]).
    pub fn inputs(&self, ctx: &RunCtx) -> Vec<PathBuf> {
        vec![model_path(ctx, &self.arm)]
    }
}

/// Checks the loop's settings once; the error's key is relative to `[params]`.
pub fn check_run_settings(
    arm: ArmSetup,
    agent: AgentConfig,
    targets: TargetsConfig,
) -> Result<RunSettings, SettingError> {
    arm.env
        .validate()
        .map_err(|e| SettingError::of(e).under("env").under("arm"))?;
    Ok(RunSettings {
        arm,
        agent: agent.checked().map_err(|e| e.under("agent"))?,
        targets: targets.checked().map_err(|e| e.under("targets"))?,
    })
}

/// The inert keys of a study's loop sections (`arm`, `agent`, `targets`), relative to
/// `[params]`.
pub fn loop_inert(
    agent: &AgentConfig,
    uses: crate::agent::LoopUse,
    targets: &TargetsConfig,
) -> Vec<crate::util::Inert> {
    let mut out = crate::util::Inert::all_under(agent.inert(uses), "agent");
    out.extend(crate::util::Inert::all_under(targets.inert(), "targets"));
    out
}

/// The inert keys of a control study: its loop sections ([`loop_inert`]) and its `baselines`
/// section (`runs_pid`: whether the study runs the stock-PID baseline at all). The loop's
/// `true_model_baseline` use is the baselines' own switch.
pub fn control_inert(
    agent: &AgentConfig,
    uses: crate::agent::LoopUse,
    targets: &TargetsConfig,
    baselines: &super::baselines::Baselines,
    runs_pid: bool,
) -> Vec<crate::util::Inert> {
    let uses = crate::agent::LoopUse {
        true_model_baseline: baselines.true_model,
        ..uses
    };
    let mut out = loop_inert(agent, uses, targets);
    out.extend(crate::util::Inert::all_under(
        baselines.inert(runs_pid),
        "baselines",
    ));
    out
}

/// The preflight of a study's loop ([`crate::experiment::study::Study::preflight`]): the arm
/// loads, and it can reach the targets. Returns the loaded arm for the study's own checks.
pub fn preflight_loop(ctx: &RunCtx, run: &RunSettings) -> Result<Arm, StudyError> {
    let arm = load_arm(ctx, &run.arm)?;
    check_targets(&arm, &run.targets, "targets")?;
    Ok(arm)
}

/// The last step of a study's preflight, once everything passed: notes what the environment
/// applies to the arm ([`crate::env::EnvReport`]), for [`flush_env_notes`] to print when a seed
/// starts (so that a preflight that fails later, e.g. another sweep cell's, prints only its
/// error). Each distinct report is printed once per process (a sweep prepares each cell, `run
/// all` each experiment). `pid_gains` are the spec's stock-PID gains (`None`: the study runs no
/// PID reference).
pub fn note_env(
    ctx: &RunCtx,
    setup: &ArmSetup,
    arm: &Arm,
    pid_gains: Option<&std::collections::BTreeMap<String, crate::env::PidGains>>,
) -> Result<(), StudyError> {
    let report = arm.env_report(pid_gains.unwrap_or(&Default::default()))?;
    let mut text = format!(
        "arm {} ({} controlled joints: {}):\n",
        model_path(ctx, setup).display(),
        arm.n_joints(),
        arm.joint_names().join(", ")
    );
    for line in report.summary(pid_gains.is_some()).lines() {
        text.push_str(&format!("  {line}\n"));
    }
    let mut notes = ENV_NOTES.lock().unwrap_or_else(|e| e.into_inner());
    if !notes.0.contains(&text) {
        notes.0.push(text);
    }
    Ok(())
}

/// The environment reports noted by [`note_env`] and how many of them were printed.
static ENV_NOTES: std::sync::Mutex<(Vec<String>, usize)> = std::sync::Mutex::new((Vec::new(), 0));

/// Prints (stderr) the environment reports noted since the last call; the first step of every
/// study's seed.
pub fn flush_env_notes() {
    let mut notes = ENV_NOTES.lock().unwrap_or_else(|e| e.into_inner());
    let (texts, printed) = &mut *notes;
    for t in &texts[*printed..] {
        eprint!("{t}");
    }
    *printed = texts.len();
}

/// Resolves the model path of a study (the `--model` override wins).
pub fn model_path(ctx: &RunCtx, setup: &ArmSetup) -> PathBuf {
    match ctx.model_override {
        Some(p) => p.to_path_buf(),
        None => ctx.resolve("arm.model", Path::new(&setup.model)),
    }
}

/// Loads the arm of a study and puts it at its initial pose.
pub fn load_arm(ctx: &RunCtx, setup: &ArmSetup) -> crate::Result<Arm> {
    let path = model_path(ctx, setup);
    // The run's snapshot of the file: every seed compiles the bytes the run hashed.
    let xml = ctx
        .read_input(&path)
        .map_err(|e| crate::mujoco::MjError::Io {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
    let mut cfg = setup.env.clone();
    if ctx.model_override.is_some() && !cfg.joints.is_empty() {
        // With --model on another arm, a joint subset that names none of its motor-driven joints
        // (a study's PR2 names) does not apply: every motor-driven joint is controlled, and a
        // note says so. A subset that names some of them (`--set arm.env.joints=[...]`) applies,
        // and one that also names a joint the arm lacks is an error naming it.
        let motor = Arm::motor_joints_of_text(&path, &xml)?;
        if !cfg.joints.iter().any(|n| motor.contains(n)) {
            note_subset_not_applied(&cfg.joints, &path, &motor);
            cfg.joints.clear();
        }
    }
    let mut arm = Arm::from_text_at(&path, &xml, cfg)?;
    arm.set_work_reporter(ctx.work.cloned());
    let q0 = if setup.initial_q.is_empty() || ctx.model_override.is_some() {
        initial_pose(&arm)
    } else {
        setup.initial_q.clone()
    };
    arm.reset(&q0)?;
    Ok(arm)
}

/// Prints, once per process for each (subset, model), that a joint subset naming none of the
/// `--model` arm's motor-driven joints is not applied (a sweep loads the arm once per cell).
fn note_subset_not_applied(joints: &[String], path: &Path, motor: &[String]) {
    static SEEN: std::sync::Mutex<Vec<String>> = std::sync::Mutex::new(Vec::new());
    let key = format!("{joints:?} {}", path.display());
    let mut seen = SEEN.lock().unwrap_or_else(|e| e.into_inner());
    if !seen.contains(&key) {
        eprintln!(
            "note: arm.env.joints {joints:?} names none of the motor-driven joints of {} ({}): \
             every one of them is controlled",
            path.display(),
            motor.join(", ")
        );
        seen.push(key);
    }
}

/// The default initial pose: 0 clamped into each joint's range, moved to the middle of the
/// range when 0 is within 0.3 rad of a limit (so steps of 0.5 rad fit both ways).
pub fn initial_pose(arm: &Arm) -> Vec<f64> {
    arm.joints()
        .iter()
        .map(|j| match j.usable_range {
            None => 0.0,
            Some((lo, hi)) => {
                if lo + 0.3 <= 0.0 && 0.0 <= hi - 0.3 {
                    0.0
                } else {
                    0.5 * (lo + hi)
                }
            }
        })
        .collect()
}

/// Whether the arm can reach every target `cfg` asks for, checked once the arm is loaded and
/// before anything runs: explicit targets inside each joint's usable range, one position per
/// joint; seeded targets need a range wider than twice `margin` (`key` names the section,
/// relative to `[params]`, e.g. `targets`).
pub fn check_targets(arm: &Arm, cfg: &TargetsConfig, key: &str) -> Result<(), StudyError> {
    let joints = arm.joints();
    let unfit = |k: String, reason: String| Err(StudyError::Unfit { key: k, reason });
    if cfg.tolerance_m != DEFAULT_TOLERANCE_M
        && !joints
            .iter()
            .any(|j| j.kind == crate::env::JointKind::Slide)
    {
        return unfit(
            format!("{key}.tolerance_m"),
            format!(
                "= {} m applies to slide joints and the arm has none (its joints are hinges, whose tolerance is `{key}.tolerance`, rad): remove it",
                cfg.tolerance_m
            ),
        );
    }
    if cfg.explicit.is_empty() {
        for j in joints {
            if let Some((lo, hi)) = j.usable_range {
                if hi - lo <= 2.0 * cfg.margin {
                    return unfit(
                        format!("{key}.margin"),
                        format!(
                            "= {} rad leaves no room for targets on joint `{}`, whose usable range [{lo:.4}, {hi:.4}] is {:.4} wide: lower the margin below half the range, or give `{key}.explicit` targets",
                            cfg.margin,
                            j.name,
                            hi - lo
                        ),
                    );
                }
            }
        }
        return Ok(());
    }
    for (i, t) in cfg.explicit.iter().enumerate() {
        if t.len() != joints.len() {
            return unfit(
                format!("{key}.explicit[{i}]"),
                format!(
                    "has {} positions but the arm has {} controlled joints ({}): give one per joint",
                    t.len(),
                    joints.len(),
                    joints.iter().map(|j| j.name.as_str()).collect::<Vec<_>>().join(", ")
                ),
            );
        }
        for (v, j) in t.iter().zip(joints) {
            if let Some((lo, hi)) = j.usable_range {
                if !(lo..=hi).contains(v) {
                    return unfit(
                        format!("{key}.explicit[{i}]"),
                        format!(
                            "puts joint `{}` at {v}, outside its usable range [{lo:.4}, {hi:.4}]: the arm cannot reach it",
                            j.name
                        ),
                    );
                }
            }
        }
    }
    Ok(())
}

/// The study's targets: explicit, or seeded steps from the current pose, each inside the usable
/// range shrunk by `margin` ([`check_targets`] has made sure there is room).
pub fn make_targets(arm: &Arm, cfg: &TargetsConfig, seed: u64) -> Vec<Vec<f64>> {
    if !cfg.explicit.is_empty() {
        return cfg.explicit.clone();
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x007a_29e7_0000_0003);
    let n = arm.n_joints();
    let mut prev = arm.state()[..n].to_vec();
    let mut out = Vec::with_capacity(cfg.count);
    for _ in 0..cfg.count {
        let mut t = prev.clone();
        for (j, info) in arm.joints().iter().enumerate() {
            let sign = if rng.gen::<bool>() { 1.0 } else { -1.0 };
            let mut v = prev[j] + sign * cfg.step;
            if let Some((lo, hi)) = info.usable_range {
                let (lo, hi) = (lo + cfg.margin, hi - cfg.margin);
                if v < lo || v > hi {
                    v = prev[j] - sign * cfg.step;
                }
                // Never an inverted interval: with no room (refused by `check_targets` before a
                // run) the middle of the range.
                v = if lo <= hi {
                    v.clamp(lo, hi)
                } else {
                    0.5 * (lo + hi)
                };
            }
            t[j] = v;
        }
        out.push(t.clone());
        prev = t;
    }
    out
}

/// Names of the controlled joints.
pub fn joint_names(arm: &Arm) -> Vec<String> {
    arm.joints().iter().map(|j| j.name.clone()).collect()
}

/// The agent's records as `trajectory.csv` (format in `docs/FORMATS.md`).
pub fn trajectory_table(joints: &[String], outputs: &[String], recs: &[Record]) -> Table {
    let mut columns = vec![col::TIME.to_string(), col::PHASE.to_string()];
    for j in joints {
        for p in [
            col::Q,
            col::QD,
            col::TAU,
            col::TARGET,
            col::PRED_Q,
            col::PRED_QD,
        ] {
            columns.push(col::joint(p, j));
        }
    }
    for c in [
        col::PRED_ERR,
        col::MODEL_SIZE,
        col::ADDED,
        col::REPLACED,
        col::PAYLOAD_KG,
        col::DECIDE_S,
        col::UPDATE_S,
        col::REFIT_S,
        col::SELECT_S,
        col::PLAN_S,
    ] {
        columns.push(c.to_string());
    }
    for o in outputs {
        columns.push(col::joint(col::KEPT, o));
    }
    let rows = recs
        .iter()
        .map(|r| {
            let mut row = vec![Cell::F(r.time), Cell::S(r.phase.as_str().to_string())];
            for j in 0..joints.len() {
                row.push(Cell::F(r.q[j]));
                row.push(Cell::F(r.qd[j]));
                row.push(Cell::F(r.tau[j]));
                row.push(Cell::F(r.target[j]));
                row.push(Cell::F(r.pred_q[j]));
                row.push(Cell::F(r.pred_qd[j]));
            }
            row.push(Cell::F(r.pred_err));
            row.push(Cell::F(r.model_size));
            row.push(Cell::I(r.added as i64));
            row.push(Cell::I(r.replaced as i64));
            row.push(Cell::F(r.payload_kg));
            row.push(Cell::F(r.decide_s()));
            row.push(Cell::F(r.update_s));
            row.push(Cell::F(r.refit_s));
            row.push(Cell::F(r.select_s));
            row.push(Cell::F(r.plan_s));
            for k in &r.kept {
                row.push(Cell::I(*k as i64));
            }
            row
        })
        .collect();
    Table { columns, rows }
}

/// The forward model's normalised relevance weights as rows of `ard.csv`.
pub fn ard_rows(agent: &Agent, iteration: usize, table: &mut Table) {
    if table.columns.is_empty() {
        table.columns = ["iteration", "output", "input", "weight"]
            .map(String::from)
            .to_vec();
    }
    let joints = joint_names(&agent.arm);
    let ins = crate::agent::input_names(&joints);
    let outs = crate::agent::output_names(&joints);
    // Without a learned model (`dynamics = "true"`) there are no weights.
    let Some(model) = agent.learned() else {
        return;
    };
    for (i, o) in outs.iter().enumerate() {
        let w = model.relevance_weights(i);
        for (j, name) in ins.iter().enumerate() {
            table.rows.push(vec![
                Cell::I(iteration as i64),
                Cell::S(o.clone()),
                Cell::S(name.clone()),
                Cell::F(w.get(j).copied().unwrap_or(0.0)),
            ]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_babbling_phase_is_the_one_the_figures_shade() {
        assert_eq!(crate::agent::Phase::Babble.as_str(), col::BABBLE);
    }

    /// A change to the loop's default settings.
    type Change = fn(&mut ArmSetup, &mut AgentConfig, &mut TargetsConfig);

    /// The key of the first setting `check_run_settings` rejects, relative to `[params]`.
    fn rejected(f: impl FnOnce(&mut ArmSetup, &mut AgentConfig, &mut TargetsConfig)) -> String {
        let (mut arm, mut agent, mut targets) = Default::default();
        f(&mut arm, &mut agent, &mut targets);
        check_run_settings(arm, agent, targets).unwrap_err().key
    }

    #[test]
    fn check_run_settings_names_the_full_key_of_each_component() {
        let (arm, agent, targets) = Default::default();
        assert!(check_run_settings(arm, agent, targets).is_ok());
        let cases: [(&str, Change); 9] = [
            ("arm.env.control_period_s", |a, _, _| {
                a.env.control_period_s = -1.0
            }),
            ("arm.env.velocity_gain", |a, _, _| {
                a.env.velocity_gain = f64::NAN
            }),
            ("agent.babble_samples", |_, g, _| g.babble_samples = 1),
            ("agent.model.tau_k", |_, g, _| g.model.tau_k = 2.0),
            ("agent.model.fit.rprop.max_iters", |_, g, _| {
                g.model.fit.rprop.max_iters = 0
            }),
            ("agent.model.fit.start_noise_frac", |_, g, _| {
                g.model.fit.start_noise_frac = 0.0
            }),
            ("agent.select.rprop.tol_value", |_, g, _| {
                g.select.rprop.tol_value = -1.0
            }),
            ("agent.planner.goal_bias", |_, g, _| {
                g.planner.goal_bias = 2.0
            }),
            ("targets.tolerance", |_, _, t| t.tolerance = 0.0),
        ];
        for (key, f) in cases {
            assert_eq!(rejected(f), key);
        }
        // The planner's own action selection, one level further down.
        let k = rejected(|_, g, _| g.planner.select.position_weight = -1.0);
        assert!(k.starts_with("agent.planner."), "{k}");
    }
}
