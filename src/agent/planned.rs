//! Planned moves ([Paper] Sec. IV-F, Algorithm 1): plan with RRT*, follow every waypoint,
//! replan when the arm leaves the path or the plan ends short of the goal.

use std::time::Instant;

use crate::dynamics::Dynamics;
use crate::env::Tolerance;
use crate::plan::{
    in_goal, plan_checked_reporting, Constraint, JointRanges, NoOvershootFrom, Plan, VelocityLimit,
};

use super::{goal_state, Acting, AfterPlan, Agent, MoveOutcome, Phase};

impl Agent {
    /// Plans with RRT* from the current state to the target at rest.
    pub fn plan_to(&mut self, target_q: &[f64]) -> crate::Result<Plan> {
        let origin = self.arm.state()[..self.n_joints()].to_vec();
        self.plan_within_move(target_q, &origin)
    }

    /// Plans with RRT* from the current state to the target at rest, as part of a move that
    /// started at positions `origin`: the no-overshoot constraint keeps the move's direction of
    /// travel ([`NoOvershootFrom`]), so a replan from a state already past the target does not
    /// count going further past as "behind the start".
    fn plan_within_move(&mut self, target_q: &[f64], origin: &[f64]) -> crate::Result<Plan> {
        self.check_target(target_q)?;
        let s = self.arm.state();
        let goal = goal_state(target_q);
        let constraints = self.constraints(origin);
        self.sync_truth()?;
        let model: &dyn Dynamics = match &self.acting {
            Acting::Learned(m) => m,
            Acting::Simulator(t) => t,
        };
        Ok(plan_checked_reporting(
            model,
            &s,
            &goal,
            &self.bounds,
            &constraints,
            &self.planner,
            &mut self.rng,
            self.arm.work_reporter(),
        )?)
    }

    fn constraints(&self, origin: &[f64]) -> Vec<Box<dyn Constraint>> {
        let mut c: Vec<Box<dyn Constraint>> = vec![
            Box::new(NoOvershootFrom {
                origin: origin.to_vec(),
                tolerance: self.cfg.overshoot_tolerance,
            }),
            Box::new(JointRanges {
                ranges: self.arm.joints().iter().map(|j| j.usable_range).collect(),
            }),
        ];
        if let Some(v) = self.arm.config().velocity_limit_rad_s {
            c.push(Box::new(VelocityLimit { limit: v }));
        }
        c
    }

    /// Planned move ([Paper] Sec. IV-F, Algorithm 1): plan with RRT*, steer along the waypoints,
    /// replan when the arm leaves the path or (with [`AfterPlan::Replan`]) when the plan ends
    /// short of the goal, then hold the target greedily for the remaining iterations. At most
    /// `max_replans` plans after the first.
    pub fn go_to_planned(
        &mut self,
        target_q: &[f64],
        iterations: usize,
        tolerance: impl Into<Tolerance>,
    ) -> crate::Result<MoveOutcome> {
        self.check_target(target_q)?;
        let n = self.n_joints();
        let first = self.records.len();
        self.begin_move(first, iterations);
        let start_q = self.arm.state()[..n].to_vec();
        let goal = goal_state(target_q);
        let mut done = 0usize;
        let mut plans = 0usize;
        let mut first_plan = None;
        let mut following = true;
        while done < iterations {
            if following && plans <= self.cfg.max_replans {
                let t = Instant::now();
                // The origin of the plan's no-overshoot constraint (see `plan_within_move`),
                // which the steps along the plan keep too.
                let plan_origin = if self.cfg.replan_keeps_move_direction {
                    start_q.clone()
                } else {
                    self.arm.state()[..n].to_vec()
                };
                let p = if self.cfg.replan_keeps_move_direction {
                    self.plan_within_move(target_q, &start_q)?
                } else {
                    self.plan_to(target_q)?
                };
                let plan_s = t.elapsed().as_secs_f64();
                plans += 1;
                let waypoints = p.waypoints();
                if first_plan.is_none() {
                    first_plan = Some(p);
                }
                let mut left_path = false;
                let mut plan_cost = plan_s;
                // `waypoints()` already leaves out the root (the current state): every one is
                // steered to, the first one included.
                for w in &waypoints {
                    if done >= iterations {
                        break;
                    }
                    let origin = self
                        .cfg
                        .plan_steps_not_past
                        .then_some(plan_origin.as_slice());
                    self.iterate(w, target_q, (Phase::Plan, true), plan_cost, origin)?;
                    plan_cost = 0.0;
                    done += 1;
                    let q = &self.arm.state()[..n];
                    if q.iter()
                        .zip(&w[..n])
                        .any(|(a, b)| (a - b).abs() > self.cfg.replan_tolerance)
                    {
                        left_path = true;
                        break;
                    }
                }
                if !left_path {
                    // Algorithm 1's `while S_t != S*`: plan again unless the arm is at the goal.
                    let s = self.arm.state();
                    let at_goal = in_goal(
                        &s,
                        &goal,
                        self.planner.goal_tolerance_pos,
                        self.planner.goal_tolerance_vel,
                    );
                    if at_goal || self.cfg.after_plan == AfterPlan::Greedy {
                        following = false;
                    }
                }
            } else {
                self.iterate(&goal, target_q, (Phase::Control, true), 0.0, None)?;
                done += 1;
            }
        }
        Ok(self.outcome(
            first,
            &start_q,
            target_q,
            tolerance.into(),
            plans,
            first_plan,
        ))
    }
}
