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
    /// pan and lift. See [`JointSafety`] for the controller. The clamp is explicit in time, so a
    /// joint given this default gets at most half the gain at which the clamp would overshoot at
    /// its inertia at the home pose ([`super::safety::stable_default_gain`]): a light joint gets
    /// less, and the gains of the model's `safety:<joint>` numerics and of `safety` are kept.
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
    /// 0.05 rad (about 3°), so a babbling sample never leans on a joint limit. A joint whose usable
    /// range is narrower than four margins babbles with a quarter of its range as its margin
    /// (its middle half), so that every joint can move.
    pub babble_range_margin_rad: f64,
    /// Babbling: redraws of a joint's random action that would take that joint out of its range
    /// before the joint falls back to a braking action (each joint on its own: the other joints
    /// keep their draws). Default 8. At most [`MAX_BABBLE_REDRAWS`].
    pub babble_max_redraws: usize,
    /// The order of those redraws (default: `alternate`). See [`BabbleRedraw`].
    pub babble_redraw: BabbleRedraw,
    /// How babbling draws each joint's action (default: `sensed`, an amplitude per joint learned
    /// from the safety controller's cuts; `uniform` is the paper's "random actions" over the
    /// bounds). See [`BabbleDraw`].
    pub babble_draw: BabbleDraw,
    /// What each babbling draw is centred on (default: `stop`, ours; `zero` is the paper's). See
    /// [`BabbleCenter`].
    pub babble_center: BabbleCenter,
    /// What a draw must leave possible for the next period (default: `rest`). See
    /// [`BabbleLookahead`].
    pub babble_lookahead: BabbleLookahead,
    /// Smallest magnitude of a `log_uniform` draw, as a fraction of the bound on its side
    /// (default: 0.01, two decades).
    pub babble_min_fraction: f64,
    /// Controlled joints: a subset of the motor-driven joints, by name (a study's
    /// `arm.env.joints`). Default empty: all of them. The motor-driven joints left out are locked at their home pose by joint equality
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

/// What a babbling draw is centred on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BabbleCenter {
    /// No effort: each action is the draw itself ([Paper] Algorithm 1's random actions).
    Zero,
    /// The stopping brake (ours): the effort against each moving joint's velocity that brings it
    /// nearest to rest by the end of the period, found from the sensed final velocity by
    /// bisection on the simulator (ten trial periods per sample), plus the draw. A constant action
    /// held for a long period adds to the velocity a joint already has, so a light, lightly damped
    /// joint babbled around zero soon races from one end of its range to the other, while the
    /// controller acts near rest; centred on the stop, the samples stay near rest (README,
    /// "Where we differ from the paper", gives both sides).
    #[default]
    Stop,
}

/// The look-ahead of babbling: what a draw's end state must leave possible in the next period.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BabbleLookahead {
    /// One period of full effort against each joint's motion keeps every joint inside its
    /// watched range (ours; the paper's babbling has no look-ahead, and with the full brake this
    /// is the closest to it).
    Stop,
    /// Ours, the default: the weakest brake of the braking ladder that keeps a moving joint inside
    /// (the ladder the next sample's fallback would climb, from the stopping brake up), held for
    /// a period, is also not cut by the safety controller. On a light joint whose velocity limit
    /// any effort above a small one reaches within a period, `stop` accepts a draw after which
    /// only the full brake stays inside, and that brake, held for the period, stops the joint
    /// and drives it back across its range to the velocity limit; from there every later sample
    /// is cut (the PR2's wrist flex is such a joint). `rest` refuses such draws (redrawn,
    /// halved, like a draw that leaves the range). Costs up to the ladder's length plus ten trial
    /// periods per accepted draw. Chosen from that mechanism (it has no constant of its own);
    /// README, "Where we differ from the paper", gives both sides.
    #[default]
    Rest,
}

/// Most redraws of a babbling draw (`babble_max_redraws`): a sample may simulate up to
/// `joints x (redraws + 3)` periods before it is accepted; 64 halvings take any bound below the
/// smallest normal float's resolution, so more never change a draw.
pub const MAX_BABBLE_REDRAWS: usize = 64;

/// The order in which babbling redraws a joint's action `u` that would take that joint out of its
/// range.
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
    /// Uniform in the action bounds ([Paper] Algorithm 1's random actions, read literally: the
    /// paper's bounds are limits that protect the robot, it does not say how babbling draws within
    /// them). On a light joint that a tenth of its bound already drives to the velocity limit
    /// within a period, nearly every sample is cut by the safety controller.
    Uniform,
    /// A random sign, then a magnitude log-uniform between `babble_min_fraction` and 1 of the
    /// bound on that side (ours): every decade of torque gets the same share of the samples.
    LogUniform,
    /// Uniform within each joint's usable effort (ours, a priori from the model): the effort that
    /// takes the joint from rest to its velocity limit within one control period, from its
    /// inertia at the home pose (armature included), its damping, the velocity limit and the
    /// period, capped by the bound ([`crate::env::Arm::usable_effort`]; `model info` prints it).
    UsableEffort,
    /// Uniform within an amplitude each joint learns from what it senses (default; ours): the
    /// amplitude, a fraction of the bound, starts at the full bound, halves after a sample in
    /// which the joint was cut by the safety controller (velocity limit, soft limits) or had to be
    /// shrunk to stay inside its range, and grows by 2^(1/4) after one that was not. It uses only
    /// the sensed state and the limits the arm publishes (no inertia, damping or model); the
    /// constants and their reasons are in `env/babble.rs` (`SENSED_SHRINK`, `SENSED_GROW`).
    #[default]
    Sensed,
}

impl BabbleDraw {
    /// The name used in specs and on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            BabbleDraw::Uniform => "uniform",
            BabbleDraw::LogUniform => "log_uniform",
            BabbleDraw::UsableEffort => "usable_effort",
            BabbleDraw::Sensed => "sensed",
        }
    }

    /// Every draw, in the order of the docs.
    pub const ALL: [BabbleDraw; 4] = [
        BabbleDraw::Sensed,
        BabbleDraw::UsableEffort,
        BabbleDraw::Uniform,
        BabbleDraw::LogUniform,
    ];

    /// The action in `[lo, hi]` for the uniform number `u`: `min_fraction` (in (0, 1]) is the
    /// log-uniform draw's smallest magnitude; `scale = (below, above)` shrinks a uniform draw
    /// toward the effort-free action `c` (0 clamped into the bounds) on each side of it, as
    /// fractions in (0, 1] (`(1, 1)`: the whole box).
    pub fn action(self, u: f64, lo: f64, hi: f64, min_fraction: f64, scale: (f64, f64)) -> f64 {
        let c = 0.0f64.clamp(lo, hi);
        match self {
            BabbleDraw::Uniform | BabbleDraw::UsableEffort | BabbleDraw::Sensed => {
                let x = lo + u * (hi - lo);
                if x >= c {
                    c + scale.1 * (x - c)
                } else {
                    c + scale.0 * (x - c)
                }
            }
            BabbleDraw::LogUniform => {
                // The sides of 0 (clamped into the bounds); one side only if 0 is a bound.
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

impl std::str::FromStr for BabbleDraw {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        BabbleDraw::ALL
            .into_iter()
            .find(|d| d.as_str() == s)
            .ok_or_else(|| {
                format!(
                    "unknown babbling draw `{s}`; valid: {}",
                    BabbleDraw::ALL.map(BabbleDraw::as_str).join(", ")
                )
            })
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
            babble_draw: BabbleDraw::Sensed,
            babble_center: BabbleCenter::Stop,
            babble_lookahead: BabbleLookahead::Rest,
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
        if let Some(reason) = crate::util::limits::over(
            self.babble_max_redraws,
            "MAX_BABBLE_REDRAWS",
            crate::util::limits::MAX_BABBLE_REDRAWS,
            "a period of simulation each, per babbling sample",
        ) {
            return bad("babble_max_redraws", reason);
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
        if self.babble_max_redraws > MAX_BABBLE_REDRAWS {
            return bad(
                "babble_max_redraws",
                format!(
                    "= {} is above MAX_BABBLE_REDRAWS = {MAX_BABBLE_REDRAWS}: each redraw simulates one more period per joint",
                    self.babble_max_redraws
                ),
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
