//! [`ArmConfig`]: the arm environment's settings (embedded in experiment specs), and how motor
//! babbling draws and redraws its actions.

use serde::{Deserialize, Serialize};

use super::{EnvError, JointSafety};

/// Settings of the arm environment. Embedded in experiment specs: omitted keys take the
/// defaults below, unknown keys are errors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ArmConfig {
    /// How long each action is held (s); rounded to a whole number of physics timesteps.
    ///
    /// Default 0.5 s. The paper babbles 20 random samples in a phase of about 12 s of robot time
    /// ([Paper] Sec. IV-A, Fig. 3), i.e. about 0.6 s per sample on the robot; at 0.5 s the 20
    /// samples take 10 s and the first fit has the remaining 2 s of the 12 s (claim C1). A
    /// one-step greedy controller also needs the period to be long against the joints' damping
    /// time constants (a few tenths of a second on the shoulder): with the paper's velocity weight
    /// of 0.1 a shorter period makes each step close only a small fraction of the remaining error
    /// (at 0.2 s the shoulder pan needs about 15 periods for a 0.5 rad step, at 0.5 s about 4).
    /// Every decision of the loop (claim C2) must fit in it. Light joints (the PR2's wrist)
    /// reach the 3 rad/s limit within tens of milliseconds under a few N·m, so they may move up
    /// to `period × 3 rad/s` per period; babbling keeps them inside their ranges.
    pub control_period_s: f64,
    /// Joint speed limit (rad/s for hinges, m/s for slides), enforced as the PR2's safety
    /// controller does (see `velocity_gain`); `None` switches it off. Default `Some(3.0)`
    /// ([Paper] Sec. IV-A: velocities within ±3 rad/s).
    pub velocity_limit_rad_s: Option<f64>,
    /// `k_velocity` of the shrinking effort bounds (N·m·s/rad) for a joint that has no
    /// [`JointSafety`] of its own (neither in `safety` nor in the model's
    /// `<numeric name="safety:<joint>">`). Default 10, the PR2's `k_velocity` for the shoulder
    /// pan and lift. See [`JointSafety`] for the controller; the clamp is explicit in time, so
    /// keep `k_velocity · timestep / I` below 1 (I = the joint's smallest effective inertia).
    pub velocity_gain: f64,
    /// The safety controller of named joints, replacing the model's
    /// `<numeric name="safety:<joint>" data="k_velocity [k_position soft_lower soft_upper]">`
    /// (default: empty, the model's values). E.g.
    /// `safety = { r_wrist_flex_joint = { k_velocity = 4, k_position = 20, soft_limits = [-2.0, -0.1] } }`.
    pub safety: std::collections::BTreeMap<String, JointSafety>,
    /// Cancel the weight of the arm's own bodies (every body moved by a controlled joint, except
    /// the payload body and its subtree) each physics substep, as the PR2's spring counterbalance does (and Gazebo's
    /// `turnGravityOff`): `qfrc_applied = -sum_b J_com(b)^T m_b g`. A payload still feels gravity.
    /// Default `true`.
    pub gravity_compensation: bool,
    /// Name of the body whose mass [`Arm::set_payload`] sets. Default `"payload"`. A model
    /// without this body works; `set_payload` then fails clearly.
    pub payload_body: String,
    /// Name of the keyframe giving the initial pose and the held pose of joints without an
    /// actuator. Default `"home"`; if the model has no such keyframe, `qpos0` is used.
    pub home_keyframe: String,
    /// Babbling keeps each ranged joint at least this far inside its range (rad or m). Default
    /// 0.05 rad (about 3°), so a babbling sample never leans on a joint limit.
    pub babble_range_margin_rad: f64,
    /// Babbling: redraws of a random action that would take a joint out of its range before the
    /// sample falls back to a braking action. Default 8.
    pub babble_max_redraws: usize,
    /// The order of those redraws (default: `alternate`). See [`BabbleRedraw`].
    pub babble_redraw: BabbleRedraw,
    /// How babbling draws each joint's action (default: `uniform` in the bounds, the paper's
    /// "random actions"). See [`BabbleDraw`].
    pub babble_draw: BabbleDraw,
    /// Smallest magnitude of a `log_uniform` draw, as a fraction of the bound on its side
    /// (default: 0.01, two decades).
    pub babble_min_fraction: f64,
    /// Controlled joints: a subset of the motor-driven joints, by name. Default empty: all of
    /// them. The motor-driven joints left out are locked at their home pose by joint equality
    /// constraints added to the model (see `env::lock`), and their actuators stay at zero.
    pub joints: Vec<String>,
    /// Armature (reflected rotor inertia, kg·m² for hinges, kg for slides) to set on named
    /// joints, replacing the model's value: a sensitivity knob, e.g. `armature =
    /// { r_wrist_roll_joint = 0.2 }`. Default empty: the model's own values (the committed PR2
    /// model carries its motors' reflected rotor inertia, see `docs/pr2-model.md`).
    pub armature: std::collections::BTreeMap<String, f64>,
    /// Dry joint friction (`frictionloss`, N·m for hinges, N for slides) to set on named joints,
    /// replacing the model's value: a sensitivity knob, e.g. `frictionloss = {
    /// r_forearm_roll_joint = 0.38 }`. Default empty: the model's own values. (No source gives the
    /// PR2's joint friction, so the committed model has none; `docs/pr2-model.md` gives a rough
    /// lower bound from the motors' no-load currents.)
    pub frictionloss: std::collections::BTreeMap<String, f64>,
}

/// The order in which babbling redraws an action `u` that would take a joint out of its range.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BabbleRedraw {
    /// `u, -u, u/2, -u/2, u/4, ...` (default). On a joint whose range is shorter
    /// than one period of travel at the velocity limit (the PR2's wrist flex: 1.9 rad against
    /// 1.5 rad per period), `-u` often pushes the joint into the limit it rests on, where the
    /// safety controller holds it: a sample saying a large torque does nothing.
    #[default]
    Alternate,
    /// `u, u/2, u/4, ...` then `-u, -u/2, ...` (ours): the drawn direction at a smaller
    /// magnitude first, so a joint resting on a limit moves inward by a part of its range.
    ShrinkFirst,
}

/// How motor babbling draws an action per joint, from one uniform number `u` in [0, 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BabbleDraw {
    /// Uniform in the action bounds (default; [Paper] Algorithm 1's random actions).
    #[default]
    Uniform,
    /// A random sign, then a magnitude log-uniform between `babble_min_fraction` and 1 of the
    /// bound on that side (ours): every decade of torque gets the same share of the samples. On a
    /// light joint that a few percent of its bound already drives to the velocity limit within a
    /// period, uniform draws nearly all saturate, while the controller works with small torques.
    LogUniform,
}

impl BabbleDraw {
    /// The action in `[lo, hi]` for the uniform number `u` (`min_fraction` in (0, 1]).
    pub fn action(self, u: f64, lo: f64, hi: f64, min_fraction: f64) -> f64 {
        match self {
            BabbleDraw::Uniform => lo + u * (hi - lo),
            BabbleDraw::LogUniform => {
                // The sides of 0 (clamped into the bounds); one side only if 0 is a bound.
                let c = 0.0f64.clamp(lo, hi);
                let (neg, pos) = (c - lo, hi - c);
                let (side, v) = match (neg > 0.0, pos > 0.0) {
                    (true, true) if u < 0.5 => (-neg, 2.0 * u),
                    (true, true) => (pos, 2.0 * u - 1.0),
                    (true, false) => (-neg, u),
                    (false, true) => (pos, u),
                    (false, false) => return c,
                };
                c + side * min_fraction.powf(v)
            }
        }
    }
}

impl Default for ArmConfig {
    fn default() -> Self {
        ArmConfig {
            control_period_s: 0.5,
            velocity_limit_rad_s: Some(3.0),
            velocity_gain: 10.0,
            safety: Default::default(),
            gravity_compensation: true,
            payload_body: "payload".to_string(),
            home_keyframe: "home".to_string(),
            babble_range_margin_rad: 0.05,
            babble_max_redraws: 8,
            babble_redraw: BabbleRedraw::Alternate,
            babble_draw: BabbleDraw::Uniform,
            babble_min_fraction: 0.01,
            joints: Vec::new(),
            armature: Default::default(),
            frictionloss: Default::default(),
        }
    }
}

impl ArmConfig {
    /// Checks every field; names the key to fix.
    pub fn validate(&self) -> Result<(), EnvError> {
        let bad = |key, reason: String| Err(EnvError::Config { key, reason });
        if !(self.control_period_s.is_finite() && self.control_period_s > 0.0) {
            return bad(
                "control_period_s",
                format!(
                    "must be a positive number of seconds, got {}",
                    self.control_period_s
                ),
            );
        }
        let max_period = crate::util::limits::MAX_CONTROL_PERIOD_S;
        if self.control_period_s > max_period {
            return bad(
                "control_period_s",
                format!(
                    "{} s is above MAX_CONTROL_PERIOD_S = {max_period} s: each period is period / timestep MuJoCo steps, per babbling sample and per iteration",
                    self.control_period_s
                ),
            );
        }
        if let Some(v) = self.velocity_limit_rad_s {
            if !(v.is_finite() && v > 0.0) {
                return bad(
                    "velocity_limit_rad_s",
                    format!("must be positive (or absent to switch it off), got {v}"),
                );
            }
        }
        if !(self.velocity_gain.is_finite() && self.velocity_gain > 0.0) {
            return bad(
                "velocity_gain",
                format!("must be positive (N·m·s/rad), got {}", self.velocity_gain),
            );
        }
        if !(self.babble_min_fraction.is_finite()
            && self.babble_min_fraction > 0.0
            && self.babble_min_fraction <= 1.0)
        {
            return bad(
                "babble_min_fraction",
                format!("must lie in (0, 1], got {}", self.babble_min_fraction),
            );
        }
        if !(self.babble_range_margin_rad.is_finite() && self.babble_range_margin_rad >= 0.0) {
            return bad(
                "babble_range_margin_rad",
                format!("must be >= 0, got {}", self.babble_range_margin_rad),
            );
        }
        for (j, &a) in &self.armature {
            if !(a.is_finite() && a >= 0.0) {
                return bad("armature", format!("`{j}` = {a}: must be finite and >= 0"));
            }
        }
        for (j, &f) in &self.frictionloss {
            if !(f.is_finite() && f >= 0.0) {
                return bad(
                    "frictionloss",
                    format!("`{j}` = {f}: must be finite and >= 0 (N·m)"),
                );
            }
        }
        for (j, s) in &self.safety {
            s.validate(j)?;
        }
        Ok(())
    }
}

impl crate::util::Validate for ArmConfig {
    type Error = EnvError;
    fn validate(&self) -> Result<(), EnvError> {
        ArmConfig::validate(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn config_defaults_and_validation() {
        let c = ArmConfig::default();
        assert_eq!(c.control_period_s, 0.5);
        assert_eq!(c.velocity_limit_rad_s, Some(3.0));
        c.validate().unwrap();
        let bad = ArmConfig {
            control_period_s: 0.0,
            ..ArmConfig::default()
        };
        assert!(matches!(
            bad.validate(),
            Err(EnvError::Config {
                key: "control_period_s",
                ..
            })
        ));
        let t: Result<ArmConfig, _> = toml::from_str("control_period_s = 0.1\nbogus = 1\n");
        assert!(t.is_err());
        let t: ArmConfig = toml::from_str("control_period_s = 0.1\n").unwrap();
        assert_eq!(t.control_period_s, 0.1);
        assert!(t.gravity_compensation);
    }
}
