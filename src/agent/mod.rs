//! The closed loop of [Paper] Algorithm 1: babble, fit, then for each target optionally plan,
//! steer step by step, execute in the simulator, evaluate the prediction and update the model
//! (Algorithm 2), replanning when the arm leaves the path.
//!
//! ```text
//! S, A, dS <- MotorBabbling()                       Agent::start
//! TrainForwardModel(S, A, dS)                       Agent::start
//! while S_t != S*:                                  Agent::go_to
//!     P <- PlanPathToGoal(S_t, S*)                  (planned mode) Agent::plan_to
//!     for each waypoint S*_{t+1} in P:
//!         A_t <- SteerToState(S_t, S*_{t+1})        control::select_action
//!         ExecuteAction(A_t); S_{t+1} <- state      env::Arm::step
//!         S^_{t+1} <- F(S_t, A_t)                   the selection's prediction
//!         if prediction poor: UpdateForwardModel    model::ForwardModel::update (Algorithm 2)
//! ```
//!
//! Every iteration yields a [`Record`]: robot time, phase, per joint `q`, `qd`, `tau`, target,
//! predicted next `q` and `qd`, the prediction error, model size, samples added and replaced so
//! far, inputs kept per output, and the wall time of the decision split into update, refit,
//! selection and planning.
//!
//! The loop itself lives here; its settings in `config.rs`, the per-iteration records in
//! `record.rs`, a move's outcome in `outcome.rs` and planned moves (replanning) in `planned.rs`.

mod config;
mod outcome;
mod planned;
mod record;
mod steer;

pub use config::{AfterPlan, AgentConfig, DynamicsKind, LearnThreshold, LoopUse};
pub use outcome::{settle_and_overshoot, MoveOutcome};
pub use record::{Phase, Record, TrueBest};

use std::time::Instant;
pub use steer::{step_not_past, NotPast, StepChoice};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::control::{select_action_checked, ActionBounds, SelectConfig};
use crate::dynamics::Dynamics;
use crate::env::{Arm, JointBabble, Tolerance, TrueModel, MIN_ACTION_SPREAD};
use crate::model::{ForwardModel, UpdateReport};
use crate::plan::RrtStarConfig;
use crate::util::work::Work;
use crate::util::Checked;

/// The learning agent wrapped around a simulated arm.
pub struct Agent {
    /// The simulated arm.
    pub arm: Arm,
    /// The model the loop acts on (`cfg.dynamics`).
    acting: Acting,
    /// Settings.
    pub cfg: Checked<AgentConfig>,
    /// Every iteration so far, babbling included.
    pub records: Vec<Record>,
    /// Robot time of the babbling, s.
    pub babble_robot_s: f64,
    /// Wall time of the first fit, s (0 with `dynamics = "true"`: no fit).
    pub first_fit_s: f64,
    /// Per babbling sample and joint: the safety controller (velocity limit, soft limits) cut the
    /// effort during the sample ([`crate::env::Samples::limited`]).
    pub babble_limited: Vec<Vec<bool>>,
    /// Per joint, what babbling did (amplitude, envelope, spread, fallbacks;
    /// [`crate::env::JointBabble`]).
    pub babble_joints: Vec<crate::env::JointBabble>,
    /// The joints babbling did not move, with the reason ([`crate::env::Samples::unmoved`]).
    pub babble_unmoved: Vec<(String, String)>,
    rng: ChaCha8Rng,
    /// The random stream of the diagnostic searches ([`AgentConfig::diagnose_true_best`]).
    diag_rng: ChaCha8Rng,
    // The sections the hot paths use, checked with `cfg`.
    select: Checked<SelectConfig>,
    /// The selection that steps along a plan: the planner's own (`planner.select`), the one
    /// that built the plan's edges.
    plan_select: Checked<SelectConfig>,
    planner: Checked<RrtStarConfig>,
    schedule: Vec<(f64, f64)>,
    bounds: Vec<(f64, f64)>,
    iterations: usize,
    /// The move under way, for progress: its number (from 1), its first record and its
    /// iterations.
    current_move: (usize, usize, usize),
}

/// The model the loop acts on. One per agent, built once: the variants' sizes do not matter.
#[allow(clippy::large_enum_variant)]
enum Acting {
    /// The learned forward model, fitted to the babbling and updated by Algorithm 2.
    Learned(ForwardModel),
    /// The simulator ([`DynamicsKind::True`]): nothing is learned.
    Simulator(TrueModel),
}

/// Input names of the forward model: `q.<j>`, `qd.<j>`, `tau.<j>`.
pub fn input_names(joints: &[String]) -> Vec<String> {
    let mut v: Vec<String> = joints.iter().map(|j| format!("q.{j}")).collect();
    v.extend(joints.iter().map(|j| format!("qd.{j}")));
    v.extend(joints.iter().map(|j| format!("tau.{j}")));
    v
}

/// Output names of the forward model: `dq.<j>`, `dqd.<j>`.
pub fn output_names(joints: &[String]) -> Vec<String> {
    let mut v: Vec<String> = joints.iter().map(|j| format!("dq.{j}")).collect();
    v.extend(joints.iter().map(|j| format!("dqd.{j}")));
    v
}

impl Agent {
    /// Babbles `cfg.babble_samples` samples from the arm's current state (seeded) and fits the
    /// forward model ([Paper] Algorithm 1, lines 1–2); with `dynamics = "true"` it babbles (the
    /// same state and random stream as the learned loop) and acts on the simulator, unfitted.
    pub fn start(mut arm: Arm, cfg: Checked<AgentConfig>, seed: u64) -> crate::Result<Agent> {
        let t0 = arm.time();
        let samples = arm.babble(cfg.babble_samples, seed)?;
        let babble_robot_s = arm.time() - t0;
        let joints: Vec<String> = arm.joints().iter().map(|j| j.name.clone()).collect();
        let n = joints.len();
        let x: Vec<Vec<f64>> = samples
            .s
            .iter()
            .zip(&samples.a)
            .map(|(s, a)| s.iter().chain(a.iter()).copied().collect())
            .collect();
        if cfg.dynamics == DynamicsKind::Gp {
            arm.report_work(Work::Fit { samples: x.len() });
        }
        let start = Instant::now();
        let acting = match cfg.dynamics {
            DynamicsKind::Gp => Acting::Learned(ForwardModel::fit(
                &x,
                &samples.ds,
                input_names(&joints),
                output_names(&joints),
                cfg.model_config(n),
            )?),
            DynamicsKind::True => {
                Acting::Simulator(TrueModel::with_step_factor(&arm, cfg.true_step_factor)?)
            }
        };
        let first_fit_s = match acting {
            Acting::Learned(_) => start.elapsed().as_secs_f64(),
            Acting::Simulator(_) => 0.0,
        };
        let full: Vec<(f64, f64)> = arm.joints().iter().map(|j| j.action_bounds).collect();
        let bounds = loop_bounds(&full, &samples.per_joint, cfg.select.bounds);
        let mut records = Vec::with_capacity(samples.s.len());
        let mut time = t0;
        let dt = arm.control_period();
        for k in 0..samples.s.len() {
            time += dt;
            let s1: Vec<f64> = samples.s[k]
                .iter()
                .zip(&samples.ds[k])
                .map(|(s, d)| s + d)
                .collect();
            records.push(Record {
                time,
                phase: Phase::Babble,
                q: s1[..n].to_vec(),
                qd: s1[n..].to_vec(),
                tau: samples.a[k].clone(),
                target: vec![f64::NAN; n],
                pred_q: vec![f64::NAN; n],
                pred_qd: vec![f64::NAN; n],
                pred_err: f64::NAN,
                model_size: 0.0,
                added: 0,
                replaced: 0,
                kept: vec![0; 2 * n],
                payload_kg: arm.payload(),
                update_s: 0.0,
                refit_s: 0.0,
                select_s: 0.0,
                plan_s: 0.0,
                cost_pred: f64::NAN,
                true_best: None,
            });
        }
        Ok(Agent {
            arm,
            acting,
            select: Checked::part_of_checked(cfg.select.clone()),
            plan_select: Checked::part_of_checked(cfg.planner.select.clone()),
            planner: Checked::part_of_checked(cfg.planner.clone()),
            cfg,
            records,
            babble_robot_s,
            first_fit_s,
            babble_limited: samples.limited.clone(),
            babble_joints: samples.per_joint.clone(),
            babble_unmoved: samples.unmoved(),
            // A stream of its own for the action search, split from the run's seed.
            rng: ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_a9e7_0000_0001),
            diag_rng: ChaCha8Rng::seed_from_u64(seed ^ 0xd1a9_0000_0000_0007),
            schedule: Vec::new(),
            bounds,
            iterations: 0,
            current_move: (0, 0, 0),
        })
    }

    /// Schedules a payload change: from robot time `at_s` on, the gripper holds `kg`.
    pub fn schedule_payload(&mut self, at_s: f64, kg: f64) {
        self.schedule.push((at_s, kg));
        self.schedule.sort_by(|a, b| a.0.total_cmp(&b.0));
    }

    /// The learned forward model; `None` with `dynamics = "true"` (the loop acts on the
    /// simulator and learns nothing).
    pub fn learned(&self) -> Option<&ForwardModel> {
        match &self.acting {
            Acting::Learned(m) => Some(m),
            Acting::Simulator(_) => None,
        }
    }

    /// The learned forward model, or an error naming `dynamics` for a caller that studies it.
    pub fn learned_model(&self) -> crate::Result<&ForwardModel> {
        self.learned().ok_or_else(|| {
            crate::control::ControlError::InvalidConfig {
                key: "dynamics".into(),
                reason: "= \"true\": the loop acts on the simulator and has no learned model"
                    .into(),
            }
            .into()
        })
    }

    /// Samples Algorithm 2 has added so far, summed over outputs (0 without a learned model).
    pub fn total_added(&self) -> usize {
        self.learned().map_or(0, ForwardModel::total_added)
    }

    /// Samples Algorithm 2 has replaced so far, summed over outputs (0 without a learned model).
    pub fn total_replaced(&self) -> usize {
        self.learned().map_or(0, ForwardModel::total_replaced)
    }

    /// Puts the simulator the loop acts on (if it does) at the arm's current state.
    fn sync_truth(&mut self) -> crate::Result<()> {
        if let Acting::Simulator(t) = &mut self.acting {
            t.sync(&self.arm)?;
        }
        Ok(())
    }

    /// The action box the loop searches, per joint (`agent.select.bounds`).
    pub fn action_bounds(&self) -> &[(f64, f64)] {
        &self.bounds
    }

    /// Control iterations so far (babbling excluded).
    pub fn iterations(&self) -> usize {
        self.iterations
    }

    /// Number of controlled joints.
    pub fn n_joints(&self) -> usize {
        self.arm.n_joints()
    }

    fn apply_schedule(&mut self) -> crate::Result<()> {
        let now = self.arm.time();
        while let Some(&(at, kg)) = self.schedule.first() {
            if at <= now + 1e-9 {
                self.arm.set_payload(kg)?;
                self.schedule.remove(0);
            } else {
                break;
            }
        }
        Ok(())
    }

    /// One iteration: steer from the current state toward `steer_to` (a full state), execute,
    /// evaluate the prediction and update the model. `target` is the move's final target
    /// position (recorded). With `plan_origin` (following a plan whose no-overshoot constraint
    /// takes its direction of travel from these positions) the step is chosen under that
    /// constraint ([`step_not_past`]). `planned`: the iteration belongs to a planned move, which
    /// steers with the planner's selection (`planner.select`) instead of the loop's.
    fn iterate(
        &mut self,
        steer_to: &[f64],
        target: &[f64],
        (phase, planned): (Phase, bool),
        plan_s: f64,
        plan_origin: Option<&[f64]>,
    ) -> crate::Result<()> {
        let (number, first, budget) = self.current_move;
        self.arm.report_work(Work::Iteration {
            target: number,
            iteration: self.records.len() - first + 1,
            iterations: budget,
        });
        self.apply_schedule()?;
        let n = self.arm.n_joints();
        let s = self.arm.state();
        let t_sel = Instant::now();
        let previous = self
            .records
            .last()
            .filter(|r| r.phase != Phase::Babble)
            .map(|r| r.tau.clone());
        self.sync_truth()?;
        let model: &dyn Dynamics = match &self.acting {
            Acting::Learned(m) => m,
            Acting::Simulator(t) => t,
        };
        // A planned move (its steps along the plan and its hold) is steered as the plan's edges
        // were; a greedy move with the loop's selection.
        let select = if planned {
            &self.plan_select
        } else {
            &self.select
        };
        let sel = select_action_checked(
            model,
            &s,
            steer_to,
            &self.bounds,
            select,
            previous.as_deref(),
            &mut self.rng,
        )?;
        let sel = match plan_origin {
            Some(origin) => {
                let c = NotPast {
                    origin,
                    goal: target,
                    tolerance: self.cfg.overshoot_tolerance,
                };
                step_not_past(model, &s, steer_to, &self.bounds, select, &c, sel).0
            }
            None => sel,
        };
        let select_s = t_sel.elapsed().as_secs_f64();
        let true_best = if self.cfg.diagnose_true_best {
            self.true_best(&s, steer_to, previous.as_deref())?
        } else {
            None
        };
        let payload_kg = self.arm.payload();
        let s1 = self.arm.step(&sel.action)?;
        let tau = sel.action.clone();
        // EvaluatePrediction: the selection's predicted next state against the observed one.
        let pred_err = sel
            .predicted_state
            .iter()
            .zip(&s1)
            .map(|(p, o)| (p - o).abs())
            .fold(0.0, f64::max);
        let x: Vec<f64> = s.iter().chain(sel.action.iter()).copied().collect();
        let ds: Vec<f64> = s1.iter().zip(&s).map(|(a, b)| a - b).collect();
        let rep = match &mut self.acting {
            Acting::Learned(m) => m.update(&x, &ds)?,
            Acting::Simulator(_) => UpdateReport::default(),
        };
        self.iterations += 1;
        // What the model holds: nothing with the simulator (as while babbling).
        let (model_size, added, replaced, kept) = match &self.acting {
            Acting::Learned(m) => {
                let n_out = m.n_outputs();
                (
                    (0..n_out).map(|i| m.n_samples(i)).sum::<usize>() as f64 / n_out as f64,
                    m.total_added(),
                    m.total_replaced(),
                    (0..n_out).map(|i| m.kept_inputs(i).len()).collect(),
                )
            }
            Acting::Simulator(_) => (0.0, 0, 0, vec![0; 2 * n]),
        };
        self.records.push(Record {
            time: self.arm.time(),
            phase,
            q: s1[..n].to_vec(),
            qd: s1[n..].to_vec(),
            tau,
            target: target.to_vec(),
            pred_q: sel.predicted_state[..n].to_vec(),
            pred_qd: sel.predicted_state[n..].to_vec(),
            pred_err,
            model_size,
            added,
            replaced,
            kept,
            payload_kg,
            update_s: rep.update_s,
            refit_s: rep.refit_s,
            select_s,
            plan_s,
            cost_pred: sel.cost,
            true_best,
        });
        Ok(())
    }

    /// [`AgentConfig::diagnose_true_best`]: the same search on the simulator from state `s`,
    /// with a random stream of its own (the learned loop's choices do not change); `None` when
    /// the loop already acts on the simulator.
    fn true_best(
        &mut self,
        s: &[f64],
        steer_to: &[f64],
        previous: Option<&[f64]>,
    ) -> crate::Result<Option<TrueBest>> {
        let Acting::Learned(model) = &self.acting else {
            return Ok(None);
        };
        let truth = TrueModel::of(&self.arm)?;
        let sel = select_action_checked(
            &truth,
            s,
            steer_to,
            &self.bounds,
            &self.select,
            previous,
            &mut self.diag_rng,
        )?;
        // The model's cost of the simulator's choice, of the kind the loop's search minimises,
        // so that it compares with the loop's own `cost_pred`.
        let cost_pred = crate::control::action_cost(model, s, steer_to, &sel.action, &self.select);
        Ok(Some(TrueBest {
            action: sel.action,
            cost_true: sel.cost,
            cost_pred,
        }))
    }

    /// A target must give one finite position per controlled joint (a user's `targets.explicit`
    /// reaches here unchecked against the arm, whose joints are known only once it is loaded).
    fn check_target(&self, target_q: &[f64]) -> crate::Result<()> {
        let n = self.n_joints();
        let reason = if target_q.len() != n {
            format!(
                "has {} positions but the arm has {n} controlled joints: give one per joint (e.g. `targets.explicit` in a spec)",
                target_q.len()
            )
        } else if let Some(v) = target_q.iter().find(|v| !v.is_finite()) {
            format!("holds {v}: every target position must be finite")
        } else {
            return Ok(());
        };
        Err(crate::control::ControlError::InvalidConfig {
            key: "target".into(),
            reason,
        }
        .into())
    }

    /// Greedy steering ([Paper] Sec. IV-B): `iterations` one-step decisions toward the target
    /// position `target_q` at rest.
    pub fn go_to(
        &mut self,
        target_q: &[f64],
        iterations: usize,
        tolerance: impl Into<Tolerance>,
    ) -> crate::Result<MoveOutcome> {
        self.check_target(target_q)?;
        let first = self.records.len();
        self.begin_move(first, iterations);
        let start_q = self.arm.state()[..self.n_joints()].to_vec();
        let goal = goal_state(target_q);
        for _ in 0..iterations {
            self.iterate(&goal, target_q, (Phase::Control, false), 0.0, None)?;
        }
        Ok(self.outcome(first, &start_q, target_q, tolerance.into(), 0, None))
    }

    /// A move to a new target starts at record `first` with `iterations` to spend (for the
    /// progress its iterations report).
    fn begin_move(&mut self, first: usize, iterations: usize) {
        self.current_move = (self.current_move.0 + 1, first, iterations);
    }

    /// Mean commanded torque over the last `k` records, per joint.
    pub fn mean_recent_torque(&self, k: usize) -> Vec<f64> {
        let n = self.n_joints();
        let recs = &self.records[self.records.len().saturating_sub(k)..];
        let mut m = vec![0.0; n];
        for r in recs {
            for (mj, tau) in m.iter_mut().zip(&r.tau) {
                *mj += tau / recs.len() as f64;
            }
        }
        m
    }

    /// The learned model's prediction (mean, variance) at the current state for an action (for
    /// diagnostics); `None` without a learned model.
    pub fn predict(&self, a: &[f64]) -> Option<(Vec<f64>, Vec<f64>)> {
        let model = self.learned()?;
        let s = self.arm.state();
        let mut mean = vec![0.0; s.len()];
        let mut var = vec![0.0; s.len()];
        model.predict_mean_var(&s, a, &mut mean, &mut var);
        Some((mean, var))
    }
}

/// The action box the loop searches ([`ActionBounds`]): the actuators' control ranges, or per
/// joint the envelope babbling used, inside the control range (a joint whose envelope spans
/// less than [`MIN_ACTION_SPREAD`] of its range keeps the range).
fn loop_bounds(
    full: &[(f64, f64)],
    babble: &[JointBabble],
    which: ActionBounds,
) -> Vec<(f64, f64)> {
    full.iter()
        .enumerate()
        .map(|(j, &(lo, hi))| match (which, babble.get(j)) {
            (ActionBounds::Babbled, Some(b)) => {
                let (elo, ehi) = (b.envelope.0.clamp(lo, hi), b.envelope.1.clamp(lo, hi));
                if ehi - elo >= MIN_ACTION_SPREAD * (hi - lo) {
                    (elo, ehi)
                } else {
                    (lo, hi)
                }
            }
            _ => (lo, hi),
        })
        .collect()
}

/// The goal state of a move: the target positions at rest.
pub fn goal_state(target_q: &[f64]) -> Vec<f64> {
    let mut g = target_q.to_vec();
    g.extend(std::iter::repeat_n(0.0, target_q.len()));
    g
}

#[cfg(test)]
mod tests {
    use super::*;

    fn babbled(envelope: (f64, f64)) -> JointBabble {
        JointBabble {
            envelope,
            ..JointBabble::default()
        }
    }

    #[test]
    fn the_paper_box_is_the_control_range_and_the_babbled_box_its_envelope_inside_it() {
        let full = [(-7.0, 7.0), (-3.0, 3.0), (-0.5, 0.5)];
        let babble = [
            babbled((-0.07, 0.1)),
            // An envelope past the range is clamped to it.
            babbled((-4.0, 0.2)),
            // An envelope narrower than MIN_ACTION_SPREAD of the range keeps the range.
            babbled((-1e-4, 1e-4)),
        ];
        assert_eq!(
            loop_bounds(&full, &babble, ActionBounds::Paper),
            full.to_vec()
        );
        assert_eq!(
            loop_bounds(&full, &babble, ActionBounds::Babbled),
            vec![(-0.07, 0.1), (-3.0, 0.2), (-0.5, 0.5)]
        );
        // A joint babbling did not report on keeps its range.
        assert_eq!(
            loop_bounds(&full, &babble[..1], ActionBounds::Babbled),
            vec![(-0.07, 0.1), (-3.0, 3.0), (-0.5, 0.5)]
        );
    }
}
