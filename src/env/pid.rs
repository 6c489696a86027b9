//! The PR2's own joint controller as a reference: what a PR2 user has without learning anything.
//!
//! `r_arm_controller` (pr2_controller_configuration, `pr2_arm_controllers.yaml`) runs a PID per
//! joint at 1 kHz (`control_toolbox::Pid`): with `e = q* - q`,
//!
//! ```text
//! tau = p e + clamp(i * integral(e dt), -i_clamp, i_clamp) - d qd
//! ```
//!
//! (the derivative acts on the velocity, the target being at rest; the integral stops growing
//! while its term is clamped). Here it runs at every physics substep (the PR2 model's 1 ms
//! timestep), and its effort passes through the same actuator bounds and safety controller as the
//! learned loop's actions ([`super::Arm::run_substeps`]). The gains come from the model's
//! `<numeric name="pid:<joint>" data="p i d i_clamp">` or from the caller (a spec).

use serde::{Deserialize, Serialize};

use super::arm::{Arm, Tolerance};
use super::EnvError;

/// Prefix of the model's `<numeric>` elements that carry a joint's PID gains.
pub const PID_NUMERIC_PREFIX: &str = "pid:";

/// One joint's PID gains (`control_toolbox::Pid`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PidGains {
    /// Proportional gain (N·m/rad or N/m), >= 0.
    pub p: f64,
    /// Integral gain (N·m/(rad·s)), >= 0.
    pub i: f64,
    /// Derivative gain (N·m·s/rad), >= 0.
    pub d: f64,
    /// Bound of the integral term (N·m), >= 0.
    pub i_clamp: f64,
}

impl PidGains {
    /// Checks that every gain is finite and >= 0; names the joint.
    pub fn validate(&self, joint: &str) -> Result<(), EnvError> {
        for (k, v) in [
            ("p", self.p),
            ("i", self.i),
            ("d", self.d),
            ("i_clamp", self.i_clamp),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(EnvError::Config {
                    key: "pid",
                    reason: format!("`{joint}`: {k} = {v} must be finite and >= 0"),
                });
            }
        }
        Ok(())
    }
}

/// What a PID move did.
#[derive(Debug, Clone, PartialEq)]
pub struct PidOutcome {
    /// Robot seconds from the start of the move until every joint is within the tolerance of its
    /// target and stays there to the end of the move (`None`: it never settled).
    pub settle_s: Option<f64>,
    /// Largest overshoot past the target over joints, in the direction of travel (rad or m).
    pub overshoot: f64,
    /// Largest distance from the target at the end of the move (rad or m).
    pub final_err: f64,
    /// The state `[q, qd]` at the end of each control period of the move.
    pub states: Vec<Vec<f64>>,
    /// The mean applied effort over each control period (after bounds and safety controller).
    pub efforts: Vec<Vec<f64>>,
}

impl Arm {
    /// The PID gains of each controlled joint from the model's `pid:<joint>` numerics, or `None`
    /// for a joint without them.
    pub fn model_pid_gains(&self) -> Result<Vec<Option<PidGains>>, EnvError> {
        self.joints()
            .iter()
            .map(|j| {
                let name = format!("{PID_NUMERIC_PREFIX}{}", j.name);
                match self.model().numeric(&name) {
                    None => Ok(None),
                    Some(&[p, i, d, i_clamp]) => {
                        let g = PidGains { p, i, d, i_clamp };
                        g.validate(&j.name)?;
                        Ok(Some(g))
                    }
                    Some(v) => Err(EnvError::Config {
                        key: "pid",
                        reason: format!(
                            "the model's <numeric name=\"{name}\"> has {} numbers; give `p i d i_clamp`",
                            v.len()
                        ),
                    }),
                }
            })
            .collect()
    }

    /// Drives the arm to `target` (positions, at rest) with one PID per joint for `periods`
    /// control periods from its current state, and reports the settling time within `tolerance`
    /// (checked at every physics substep), the overshoot and the end error. The integral starts
    /// at 0.
    pub fn run_pid(
        &mut self,
        target: &[f64],
        gains: &[PidGains],
        periods: usize,
        tolerance: impl Into<Tolerance>,
    ) -> Result<PidOutcome, EnvError> {
        let tolerance = tolerance.into().per_joint(self.joints());
        let n = self.n_joints();
        if target.len() != n || gains.len() != n {
            return Err(EnvError::Length {
                what: "PID target or gains",
                expected: n,
                got: if target.len() != n {
                    target.len()
                } else {
                    gains.len()
                },
                joints: self.joint_names().join(", "),
            });
        }
        if let Some(i) = target.iter().position(|t| !t.is_finite()) {
            return Err(EnvError::NonFinite {
                what: "PID target",
                index: i,
                value: target[i],
            });
        }
        for (g, j) in gains.iter().zip(self.joints()) {
            g.validate(&j.name)?;
        }
        let dt = self.timestep();
        let start = self.state()[..n].to_vec();
        let mut integral = vec![0.0; n];
        // Observations happen at every substep, before it steps, at robot time `obs * dt` from the
        // move's start; `last_out` is the time of the last observation with a joint outside.
        let mut obs = 0usize;
        let mut last_out: Option<f64> = None;
        let mut overshoot = 0.0f64;
        let mut states = Vec::with_capacity(periods);
        let mut efforts = Vec::with_capacity(periods);
        let substeps = self.substeps();
        let watch = |q: &[f64], obs: usize, last_out: &mut Option<f64>, overshoot: &mut f64| {
            for i in 0..n {
                let e = target[i] - q[i];
                if e.abs() > tolerance[i] {
                    *last_out = Some(obs as f64 * dt);
                }
                let dir = (target[i] - start[i]).signum();
                if dir != 0.0 {
                    *overshoot = overshoot.max(-dir * e);
                }
            }
        };
        for _ in 0..periods {
            let mut q_obs = vec![0.0; n];
            let r = self.run_substeps(substeps, None, |i, q, qd| {
                q_obs[i] = q;
                if i + 1 == n {
                    watch(&q_obs, obs, &mut last_out, &mut overshoot);
                    obs += 1;
                }
                let g = gains[i];
                let e = target[i] - q;
                // Anti-windup: the integral stops growing while its term is at the clamp.
                if g.i == 0.0 || (g.i * (integral[i] + e * dt)).abs() <= g.i_clamp {
                    integral[i] += e * dt;
                }
                let i_term = (g.i * integral[i]).clamp(-g.i_clamp, g.i_clamp);
                g.p * e + i_term - g.d * qd
            });
            if let Err(e) = r {
                self.reset_after_error();
                return Err(e);
            }
            states.push(self.state());
            efforts.push(self.last_applied_torque());
        }
        let end = self.state();
        watch(&end[..n], obs, &mut last_out, &mut overshoot);
        let final_err = (0..n)
            .map(|i| (end[i] - target[i]).abs())
            .fold(0.0, f64::max);
        let settle_s = match last_out {
            None => Some(0.0),
            Some(t) if t < obs as f64 * dt => Some(t + dt),
            Some(_) => None,
        };
        Ok(PidOutcome {
            settle_s,
            overshoot,
            final_err,
            states,
            efforts,
        })
    }
}
