//! `adaptation`: [Paper] Sec. IV-E, Fig. 6, claim C6. In the 2-joint setting the arm visits two
//! targets and holds the second; then a payload (about 300 g) is put into the gripper while the
//! arm holds still. The mismatch must be detected (samples replaced by Algorithm 2), both targets
//! re-acquired within a few iterations, and the holding torque must change.

use serde::{Deserialize, Serialize};

use super::common::{self, ArmSetup, Loop, TargetsConfig};
use crate::agent::{Agent, AgentConfig};
use crate::error::SettingError;
use crate::experiment::study::{RunCtx, RunOutput, Study, StudyError};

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
        }
    }
}

/// The `adaptation` study.
pub struct Adaptation;

/// The checked `[params]` of `adaptation`.
#[derive(Debug, Clone)]
pub struct AdaptationRun {
    /// The loop's settings.
    pub run: Loop,
    /// Payload, kg.
    pub payload_kg: f64,
    /// See [`AdaptationParams::hold_iterations`].
    pub hold_iterations: usize,
    /// See [`AdaptationParams::torque_window`].
    pub torque_window: usize,
}

impl Study for Adaptation {
    const NAME: &'static str = "adaptation";
    type Params = AdaptationParams;
    type Ready = AdaptationRun;

    fn check(&self, p: AdaptationParams) -> Result<AdaptationRun, SettingError> {
        if !(0.0..=2.0).contains(&p.payload_kg) {
            return Err(SettingError::rule(
                "payload_kg",
                format!("= {}: must be within 0..=2 kg", p.payload_kg),
            ));
        }
        if p.targets.explicit.len() != 2 && (!p.targets.explicit.is_empty() || p.targets.count != 2)
        {
            return Err(SettingError::rule(
                "targets",
                "the adaptation study needs exactly two targets",
            ));
        }
        if p.torque_window == 0 || p.torque_window > p.hold_iterations {
            return Err(SettingError::rule(
                "torque_window",
                "must be within 1..=hold_iterations",
            ));
        }
        Ok(AdaptationRun {
            run: common::check_loop(p.arm, p.agent, p.targets)?,
            payload_kg: p.payload_kg,
            hold_iterations: p.hold_iterations,
            torque_window: p.torque_window,
        })
    }

    fn inputs(&self, p: &AdaptationRun, ctx: &RunCtx) -> Vec<std::path::PathBuf> {
        p.run.inputs(ctx)
    }

    fn run(&self, p: &AdaptationRun, ctx: &RunCtx) -> Result<RunOutput, StudyError> {
        let arm = common::load_arm(ctx, &p.run.arm)?;
        let mut agent = Agent::start(arm, p.run.agent.clone(), ctx.seed)?;
        let targets = common::make_targets(&agent.arm, &p.run.targets, ctx.seed);
        let (a, b) = (&targets[0], &targets[1]);
        let tol = p.run.targets.tolerance;
        let it = p.run.targets.iterations;
        // Before: A, B, hold B.
        agent.go_to(a, it, tol)?;
        agent.go_to(b, it, tol)?;
        agent.go_to(b, p.hold_iterations, tol)?;
        let torque_before = agent.mean_recent_torque(p.torque_window);
        let replaced_before = agent.model.total_replaced();
        let added_before = agent.model.total_added();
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
        let reacquire_worst = settle(&hold, p.hold_iterations)
            .max(settle(&again_a, it))
            .max(settle(&again_b, it));
        let dtau: Vec<f64> = torque_after
            .iter()
            .zip(&torque_before)
            .map(|(x, y)| x - y)
            .collect();
        let dtau_max = dtau.iter().map(|d| d.abs()).fold(0.0, f64::max);
        let replaced_after = agent.model.total_replaced() - replaced_before;
        let mut out = RunOutput::default();
        let joints = common::joint_names(&agent.arm);
        let m = &mut out.metrics;
        m.insert("load_time_s".into(), load_time);
        m.insert("replaced_after_loading".into(), replaced_after as f64);
        m.insert("replaced_before_loading".into(), replaced_before as f64);
        m.insert(
            "added_after_loading".into(),
            (agent.model.total_added() - added_before) as f64,
        );
        m.insert("reacquire_iters_worst".into(), reacquire_worst as f64);
        m.insert(
            "hold_settle_iters".into(),
            settle(&hold, p.hold_iterations) as f64,
        );
        m.insert("holding_torque_change_max_nm".into(), dtau_max);
        for (j, name) in joints.iter().enumerate() {
            m.insert(format!("holding_torque_before.{name}"), torque_before[j]);
            m.insert(format!("holding_torque_after.{name}"), torque_after[j]);
        }
        out.claim_values.insert("C6a".into(), replaced_after as f64);
        out.claim_values
            .insert("C6b".into(), reacquire_worst as f64);
        out.claim_values.insert("C6c".into(), dtau_max);
        out.trajectory = common::trajectory_table(
            &joints,
            &crate::agent::output_names(&joints),
            &agent.records,
        );
        Ok(out)
    }
}
