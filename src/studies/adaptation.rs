//! `adaptation`: [Paper] Sec. IV-E, Fig. 6, claim C6. In the 2-joint setting the arm visits two
//! targets and holds the second; then a payload (about 300 g) is put into the gripper while the
//! arm holds still. The mismatch must be detected (samples replaced by Algorithm 2), both targets
//! re-acquired within a few iterations, and the holding torque must change.
//!
//! Beside the learned loop, the same sequence with the simulator as the model (`true model`,
//! with `--true-model true`) gives C6b's and C6c's references: what the greedy controller does
//! when its model is exact (it has nothing to adapt: the simulator carries the payload).

use serde::{Deserialize, Serialize};

use super::baselines::{self, Baselines};
use super::common::{self, ArmSetup, RunSettings, TargetsConfig};
use crate::agent::{Agent, AgentConfig};
use crate::error::SettingError;
use crate::experiment::study::{RunCtx, RunOutput, Study, StudyError};
use crate::util::{Checked, Validate};

/// `[params]` of `adaptation`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AdaptationParams {
    /// The arm (default: PR2 shoulder pan and lift).
    pub arm: ArmSetup,
    /// The loop.
    pub agent: AgentConfig,
    /// The two targets (`count` is 2; explicit targets must be two).
    pub targets: TargetsConfig,
    /// Payload put into the gripper, kg (default: 0.3, [Paper] Sec. IV-E).
    pub payload_kg: f64,
    /// Iterations held at the second target before the payload arrives, and again after it,
    /// before the targets are visited again (default: 10).
    pub hold_iterations: usize,
    /// Iterations over which the holding torque is averaged (default: 5).
    pub torque_window: usize,
    /// The true-model reference ([`Baselines`]; its `pid` is not used here).
    pub baselines: Baselines,
}

impl Default for AdaptationParams {
    fn default() -> Self {
        Self {
            arm: ArmSetup::two_joint(),
            agent: AgentConfig::default(),
            targets: TargetsConfig {
                count: 2,
                iterations: 15,
                ..TargetsConfig::default()
            },
            payload_kg: 0.3,
            hold_iterations: 10,
            torque_window: 5,
            baselines: Baselines::default(),
        }
    }
}

/// The `adaptation` study.
pub struct Adaptation;

/// The checked `[params]` of `adaptation`.
#[derive(Debug, Clone)]
pub struct AdaptationRun {
    /// The loop's settings.
    pub run: RunSettings,
    /// Payload, kg.
    pub payload_kg: f64,
    /// See [`AdaptationParams::hold_iterations`].
    pub hold_iterations: usize,
    /// See [`AdaptationParams::torque_window`].
    pub torque_window: usize,
    /// The references.
    pub baselines: Checked<Baselines>,
}

impl Study for Adaptation {
    const NAME: &'static str = "adaptation";
    type Params = AdaptationParams;
    type Ready = AdaptationRun;

    fn inert(&self, p: &AdaptationParams) -> Vec<crate::util::Inert> {
        common::control_inert(
            &p.agent,
            Default::default(),
            &p.targets,
            &p.baselines,
            false,
        )
    }

    fn preflight(&self, p: &AdaptationRun, ctx: &RunCtx) -> Result<(), StudyError> {
        let arm = common::preflight_loop(ctx, &p.run)?;
        // A payload that changes nothing (no body, one no controlled joint carries, the body's
        // own mass) fails here, before any seed runs.
        arm.check_payload(p.payload_kg)
            .map_err(|e| StudyError::Unfit {
                key: "arm.env.payload_body".into(),
                reason: format!("{e} (payload_kg = {})", p.payload_kg),
            })?;
        common::note_env(ctx, &p.run.arm, &arm, None)
    }

    fn check(&self, p: AdaptationParams) -> Result<AdaptationRun, SettingError> {
        // Each component's own check (and bounds) first, then this study's rules.
        let run = common::check_run_settings(p.arm.clone(), p.agent.clone(), p.targets.clone())?;
        if !(0.0..=2.0).contains(&p.payload_kg) {
            return Err(SettingError::rule(
                "payload_kg",
                format!("= {}: must be within 0..=2 kg", p.payload_kg),
            ));
        }
        if p.targets.explicit.len() != 2 && (!p.targets.explicit.is_empty() || p.targets.count != 2)
        {
            return Err(SettingError::rule(
                if p.targets.explicit.is_empty() {
                    "targets.count"
                } else {
                    "targets.explicit"
                },
                "the adaptation study needs exactly two targets",
            ));
        }
        if let Some(reason) = crate::util::limits::over(
            p.hold_iterations,
            "MAX_TARGET_ITERATIONS",
            crate::util::limits::MAX_TARGET_ITERATIONS,
            "control iterations held at the target, twice",
        ) {
            return Err(SettingError::rule("hold_iterations", reason));
        }
        if p.torque_window == 0 || p.torque_window > p.hold_iterations {
            return Err(SettingError::rule(
                "torque_window",
                "must be within 1..=hold_iterations",
            ));
        }
        Ok(AdaptationRun {
            run,
            payload_kg: p.payload_kg,
            hold_iterations: p.hold_iterations,
            torque_window: p.torque_window,
            baselines: p.baselines.checked().map_err(|e| e.under("baselines"))?,
        })
    }

    fn inputs(&self, p: &AdaptationRun, ctx: &RunCtx) -> Vec<std::path::PathBuf> {
        p.run.inputs(ctx)
    }

    fn run(&self, p: &AdaptationRun, ctx: &RunCtx) -> Result<RunOutput, StudyError> {
        common::flush_env_notes();
        let (r, agent) = Sequence::run(p, ctx, &p.run.agent)?;
        let mut out = RunOutput::default();
        let joints = common::joint_names(&agent.arm);
        let m = &mut out.metrics;
        m.insert("load_time_s".into(), r.load_time);
        m.insert("replaced_after_loading".into(), r.replaced_after as f64);
        m.insert("replaced_before_loading".into(), r.replaced_before as f64);
        m.insert("added_after_loading".into(), r.added_after as f64);
        m.insert("reacquire_iters_worst".into(), r.reacquire_worst as f64);
        m.insert("hold_settle_iters".into(), r.hold_settle as f64);
        m.insert("holding_torque_change_max_nm".into(), r.dtau_max);
        for (j, name) in joints.iter().enumerate() {
            m.insert(format!("holding_torque_before.{name}"), r.torque_before[j]);
            m.insert(format!("holding_torque_after.{name}"), r.torque_after[j]);
        }
        out.claim_values
            .insert("C6a".into(), r.replaced_after as f64);
        out.claim_values
            .insert("C6b".into(), r.reacquire_worst as f64);
        out.claim_values.insert("C6c".into(), r.dtau_max);
        if r.never_settled > 0 {
            out.claim_censored.insert(
                "C6b".into(),
                format!(
                    "{} of the 3 moves after loading never settled (counted as their budget + 1)",
                    r.never_settled
                ),
            );
        }
        out.claim_params.insert(
            "C6b".into(),
            std::collections::BTreeMap::from([
                ("tolerance".into(), p.run.targets.tolerance),
                ("iterations".into(), p.run.targets.iterations as f64),
                ("hold_iterations".into(), p.hold_iterations as f64),
            ]),
        );
        out.trajectory = common::trajectory_table(
            &joints,
            &crate::agent::output_names(&joints),
            &agent.records,
        );
        // The same sequence with the simulator as the model.
        if p.baselines.true_model && ctx.true_model {
            let cfg = baselines::true_model_agent(&p.run.agent, &p.baselines);
            let (t, truth) = Sequence::run(p, ctx, &cfg)?;
            out.metrics.insert(
                "true_model.reacquire_iters_worst".into(),
                t.reacquire_worst as f64,
            );
            out.metrics
                .insert("true_model.holding_torque_change_max_nm".into(), t.dtau_max);
            for (id, v) in [("C6b", t.reacquire_worst as f64), ("C6c", t.dtau_max)] {
                out.references
                    .entry(id.into())
                    .or_default()
                    .insert("true model".into(), v);
            }
            out.tables.insert(
                "true_model_trajectory".into(),
                common::trajectory_table(
                    &joints,
                    &crate::agent::output_names(&joints),
                    &truth.records,
                ),
            );
        }
        Ok(out)
    }
}

/// What the adaptation sequence did (A, B, hold B, load, hold B, A, B).
struct Sequence {
    load_time: f64,
    replaced_before: usize,
    replaced_after: usize,
    added_after: usize,
    reacquire_worst: usize,
    /// Of the three moves after loading (hold, A, B), those that never settled.
    never_settled: usize,
    hold_settle: usize,
    torque_before: Vec<f64>,
    torque_after: Vec<f64>,
    dtau_max: f64,
}

impl Sequence {
    fn run(
        p: &AdaptationRun,
        ctx: &RunCtx,
        cfg: &Checked<AgentConfig>,
    ) -> crate::Result<(Sequence, Agent)> {
        let arm = common::load_arm(ctx, &p.run.arm)?;
        let mut agent = Agent::start(arm, cfg.clone(), ctx.seed)?;
        let targets = common::make_targets(&agent.arm, &p.run.targets, ctx.seed);
        let (a, b) = (&targets[0], &targets[1]);
        let tol = p.run.targets.tolerance();
        let it = p.run.targets.iterations;
        // Before: A, B, hold B.
        agent.go_to(a, it, tol)?;
        agent.go_to(b, it, tol)?;
        agent.go_to(b, p.hold_iterations, tol)?;
        let torque_before = agent.mean_recent_torque(p.torque_window);
        let replaced_before = agent.total_replaced();
        let added_before = agent.total_added();
        // Loading: the payload arrives while the arm holds B.
        agent.schedule_payload(agent.arm.time(), p.payload_kg);
        let load_time = agent.arm.time();
        let hold = agent.go_to(b, p.hold_iterations, tol)?;
        let torque_after = agent.mean_recent_torque(p.torque_window);
        // After: A and B again, loaded.
        let again_a = agent.go_to(a, it, tol)?;
        let again_b = agent.go_to(b, it, tol)?;
        let settle =
            |m: &crate::agent::MoveOutcome, budget: usize| m.settled_after.unwrap_or(budget + 1);
        let never_settled = [&hold, &again_a, &again_b]
            .iter()
            .filter(|m| m.settled_after.is_none())
            .count();
        let reacquire_worst = settle(&hold, p.hold_iterations)
            .max(settle(&again_a, it))
            .max(settle(&again_b, it));
        let dtau_max = torque_after
            .iter()
            .zip(&torque_before)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        let seq = Sequence {
            load_time,
            replaced_before,
            replaced_after: agent.total_replaced() - replaced_before,
            added_after: agent.total_added() - added_before,
            reacquire_worst,
            never_settled,
            hold_settle: settle(&hold, p.hold_iterations),
            torque_before,
            torque_after,
            dtau_max,
        };
        Ok((seq, agent))
    }
}
