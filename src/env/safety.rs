//! The PR2's joint safety controller ([`JointSafety`]) and how each controlled joint gets one
//! (the config, else the model's `safety:<joint>` numeric, else a velocity gain alone).

use serde::{Deserialize, Serialize};

use super::arm::{controlled_joints, JointInfo};
use super::{ArmConfig, EnvError};
use crate::mujoco::Model;

/// The PR2's joint safety controller (`pr2_mechanism_model`, `JointState::enforceLimits`),
/// applied to the effort at every physics substep when a velocity limit is set: with `v_max` the
/// velocity limit,
///
/// ```text
/// v_hi = clamp(-k_position (q - soft_upper), -v_max, v_max)    (v_max without soft limits)
/// v_lo = clamp(-k_position (q - soft_lower), -v_max, v_max)    (-v_max without soft limits)
/// tau  = clamp(tau, clamp(-k_velocity (qd - v_lo), lo, hi), clamp(-k_velocity (qd - v_hi), lo, hi))
/// ```
///
/// where `[lo, hi]` is the actuator's effort range. Below the velocity limit and inside the soft
/// limits the action is untouched.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointSafety {
    /// Effort per unit of velocity excess (N·m·s/rad or N·s/m), > 0.
    pub k_velocity: f64,
    /// Velocity bound per unit of position past a soft limit (1/s), >= 0; 0 = no position bounds
    /// (continuous joints). Needs `soft_limits` when > 0.
    #[serde(default)]
    pub k_position: f64,
    /// `[soft_lower, soft_upper]` (rad or m), used with `k_position`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub soft_limits: Option<[f64; 2]>,
}

impl JointSafety {
    /// Only a velocity gain.
    pub fn velocity_only(k_velocity: f64) -> Self {
        JointSafety {
            k_velocity,
            k_position: 0.0,
            soft_limits: None,
        }
    }

    /// From a model's `<numeric name="safety:<joint>">` data: `k_velocity`, or `k_velocity
    /// k_position soft_lower soft_upper`.
    pub(super) fn from_numeric(joint: &str, data: &[f64]) -> Result<Self, EnvError> {
        let s = match *data {
            [kv] => JointSafety::velocity_only(kv),
            [kv, kp, lo, hi] => JointSafety {
                k_velocity: kv,
                k_position: kp,
                soft_limits: (kp > 0.0).then_some([lo, hi]),
            },
            _ => {
                return Err(EnvError::Config {
                    key: "safety",
                    reason: format!(
                        "the model's <numeric name=\"safety:{joint}\"> has {} numbers; give \
                         `k_velocity` or `k_velocity k_position soft_lower soft_upper`",
                        data.len()
                    ),
                })
            }
        };
        s.validate(joint)?;
        Ok(s)
    }

    pub(super) fn validate(&self, joint: &str) -> Result<(), EnvError> {
        let bad = |reason: String| {
            Err(EnvError::Config {
                key: "safety",
                reason: format!("`{joint}`: {reason}"),
            })
        };
        if !(self.k_velocity.is_finite() && self.k_velocity > 0.0) {
            return bad(format!(
                "k_velocity = {} must be finite and > 0 (N·m·s/rad)",
                self.k_velocity
            ));
        }
        if !(self.k_position.is_finite() && self.k_position >= 0.0) {
            return bad(format!(
                "k_position = {} must be finite and >= 0 (1/s)",
                self.k_position
            ));
        }
        match self.soft_limits {
            None if self.k_position > 0.0 => {
                bad("k_position > 0 needs soft_limits = [lower, upper]".into())
            }
            Some([lo, hi]) if !(lo.is_finite() && hi.is_finite() && lo < hi) => bad(format!(
                "soft_limits = [{lo}, {hi}] must be finite with lower < upper"
            )),
            _ => Ok(()),
        }
    }

    /// The effort (joint units) the controller lets through for effort `tau` at position `q` and
    /// velocity `qd`, with velocity limit `vmax` and effort range `[lo, hi]`.
    pub fn clamp(&self, tau: f64, q: f64, qd: f64, vmax: f64, lo: f64, hi: f64) -> f64 {
        let (mut v_lo, mut v_hi) = (-vmax, vmax);
        if let (Some([s_lo, s_hi]), true) = (self.soft_limits, self.k_position > 0.0) {
            v_hi = (-self.k_position * (q - s_hi)).clamp(-vmax, vmax);
            v_lo = (-self.k_position * (q - s_lo)).clamp(-vmax, vmax);
        }
        let upper = (-self.k_velocity * (qd - v_hi)).clamp(lo, hi);
        let lower = (-self.k_velocity * (qd - v_lo)).clamp(lo, hi);
        tau.clamp(lower, upper)
    }
}

/// The effort (joint units) applied for action `a` at position `q` and velocity `qd`: the action
/// in effort units, clipped to the actuator's effort range and, with a velocity limit, by the
/// joint's safety controller ([`JointSafety::clamp`]).
pub(super) fn clamp_effort(j: &JointInfo, a: f64, q: f64, qd: f64, vmax: Option<f64>) -> f64 {
    let s = j.effort_per_ctrl;
    let (e0, e1) = (s * j.action_bounds.0, s * j.action_bounds.1);
    let (lo, hi) = (e0.min(e1), e0.max(e1));
    let tau = (s * a).clamp(lo, hi);
    match vmax {
        None => tau,
        Some(v) => j.safety.clamp(tau, q, qd, v, lo, hi),
    }
}

/// Prefix of the model's `<numeric>` elements that carry a joint's safety controller.
pub const SAFETY_NUMERIC_PREFIX: &str = "safety:";

/// The default velocity gain of a joint without a safety controller of its own, at most this
/// fraction of the largest gain whose clamp does not overshoot: the clamp acts explicitly over each
/// physics step `dt` (the joint's damping `b` implicitly), so a velocity excess `e` becomes
/// `e (1 - k dt / I) / (1 + b dt / I)` after one step, which changes sign once
/// `k > (I + b dt) / dt` (`I` the joint-space inertia). A gain far above that makes the clamp
/// oscillate and then diverge, throwing a light joint out of its range within a period (a wrist
/// of 1e-4 kg m^2 at 1 ms under the default 10 N m s/rad). Half: the inertia is taken at the home
/// pose, and a joint's inertia varies with the pose of the joints after it.
pub const DEFAULT_GAIN_STABILITY_FRACTION: f64 = 0.5;

/// The largest default velocity gain ([`DEFAULT_GAIN_STABILITY_FRACTION`] of the clamp's
/// no-overshoot bound) of a joint of joint-space inertia `inertia` and damping `damping` under
/// physics step `dt`.
pub(super) fn stable_default_gain(inertia: f64, damping: f64, dt: f64) -> f64 {
    DEFAULT_GAIN_STABILITY_FRACTION * (inertia + damping * dt) / dt
}

/// Each controlled joint's safety controller: `cfg.safety`, else the model's
/// `safety:<joint>` numeric, else `cfg.velocity_gain` alone. A name in either that is not a
/// controlled joint is an error (a typo would otherwise switch a joint's limits off silently).
/// Returns the indices of the joints given the default (`cfg.velocity_gain`), whose gain the
/// arm caps once it knows their inertia ([`stable_default_gain`]).
pub(super) fn resolve_safety(
    model: &Model,
    cfg: &ArmConfig,
    joints: &mut [JointInfo],
) -> Result<Vec<usize>, EnvError> {
    let motor: Vec<String> = controlled_joints(model)?
        .into_iter()
        .map(|j| j.name)
        .collect();
    let unknown = |name: &str, wher: &str| {
        EnvError::Config {
        key: "safety",
        reason: format!(
            "{wher} names `{name}`, which is not a motor-driven joint of the model; valid joints: {}",
            motor.join(", ")
        ),
    }
    };
    for name in cfg.safety.keys() {
        if !motor.contains(name) {
            return Err(unknown(name, "the config"));
        }
    }
    for n in model.numeric_names() {
        if let Some(j) = n.strip_prefix(SAFETY_NUMERIC_PREFIX) {
            if !motor.iter().any(|m| m == j) {
                return Err(unknown(j, &format!("the model's <numeric name=\"{n}\">")));
            }
        }
    }
    let mut defaults = Vec::new();
    for (i, j) in joints.iter_mut().enumerate() {
        j.safety = match cfg.safety.get(&j.name) {
            Some(s) => s.clone(),
            None => match model.numeric(&format!("{SAFETY_NUMERIC_PREFIX}{}", j.name)) {
                Some(data) => JointSafety::from_numeric(&j.name, data)?,
                None => {
                    defaults.push(i);
                    JointSafety::velocity_only(cfg.velocity_gain)
                }
            },
        };
        j.usable_range = match (j.safety.soft_limits, j.safety.k_position > 0.0) {
            (Some([lo, hi]), true) if cfg.velocity_limit_rad_s.is_some() => match j.range {
                Some((r0, r1)) => Some((lo.max(r0), hi.min(r1))),
                None => Some((lo, hi)),
            },
            _ => j.range,
        };
    }
    Ok(defaults)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::JointKind;

    fn joint() -> JointInfo {
        JointInfo {
            name: "j".into(),
            range: None,
            action_bounds: (-3.0, 3.0),
            kind: JointKind::Hinge,
            joint_id: 0,
            actuator_id: 0,
            actuator_name: "a".into(),
            qpos_adr: 0,
            dof_adr: 0,
            effort_per_ctrl: 1.0,
            safety: JointSafety::velocity_only(10.0),
            usable_range: None,
        }
    }

    #[test]
    fn effort_bounds_shrink_near_the_velocity_limit() {
        let j = joint();
        // Far below the limit: untouched.
        assert_eq!(clamp_effort(&j, 3.0, 0.0, 0.0, Some(3.0)), 3.0);
        // 2.8 rad/s: upper bound -10 (2.8 - 3) = 2.
        assert!((clamp_effort(&j, 3.0, 0.0, 2.8, Some(3.0)) - 2.0).abs() < 1e-12);
        // Above the limit: the effort brakes even for a positive action.
        assert!(clamp_effort(&j, 3.0, 0.0, 3.1, Some(3.0)) < 0.0);
        // Negative side symmetric.
        assert!((clamp_effort(&j, -3.0, 0.0, -2.8, Some(3.0)) + 2.0).abs() < 1e-12);
        // Off: only the action bounds.
        assert_eq!(clamp_effort(&j, 5.0, 0.0, 10.0, None), 3.0);
        // A smaller gain shrinks the bounds less: k = 1 at 2.8 rad/s leaves 0.2 N·m.
        let j1 = JointInfo {
            safety: JointSafety::velocity_only(1.0),
            ..joint()
        };
        assert!((clamp_effort(&j1, 3.0, 0.0, 2.8, Some(3.0)) - 0.2).abs() < 1e-12);
    }

    #[test]
    fn soft_limits_bound_the_velocity_toward_them() {
        // The PR2 wrist flex: k_velocity 4, k_position 20, soft limits [-2.0, -0.1].
        let j = JointInfo {
            range: Some((-2.18, 0.0)),
            safety: JointSafety {
                k_velocity: 4.0,
                k_position: 20.0,
                soft_limits: Some([-2.0, -0.1]),
            },
            ..joint()
        };
        // Mid-range at rest: untouched both ways.
        assert_eq!(clamp_effort(&j, 3.0, -1.0, 0.0, Some(3.0)), 3.0);
        assert_eq!(clamp_effort(&j, -3.0, -1.0, 0.0, Some(3.0)), -3.0);
        // 0.05 rad inside the upper soft limit: v_hi = 20 * 0.05 = 1 rad/s; at 0.5 rad/s the
        // upper effort bound is 4 * (1 - 0.5) = 2.
        assert!((clamp_effort(&j, 3.0, -0.15, 0.5, Some(3.0)) - 2.0).abs() < 1e-12);
        // Past the upper soft limit at rest: v_hi = -20 * 0.05 = -1, so at least -4 pushes it back
        // (clipped to the -3 effort bound) even for a positive action.
        assert_eq!(clamp_effort(&j, 3.0, -0.05, 0.0, Some(3.0)), -3.0);
        // Past the lower soft limit by 0.03 at rest: v_lo = 0.6, the effort is at least 2.4.
        assert!((clamp_effort(&j, -3.0, -2.03, 0.0, Some(3.0)) - 2.4).abs() < 1e-9);
        // A negative push there is lifted to 2.4; a larger positive one passes.
        assert_eq!(clamp_effort(&j, 3.0, -2.03, 0.0, Some(3.0)), 3.0);
    }

    #[test]
    fn safety_settings_are_checked() {
        let bad = |s: JointSafety| s.validate("j").unwrap_err().to_string();
        assert!(bad(JointSafety::velocity_only(0.0)).contains("k_velocity"));
        let e = bad(JointSafety {
            k_velocity: 1.0,
            k_position: 10.0,
            soft_limits: None,
        });
        assert!(e.contains("soft_limits"), "{e}");
        let e = bad(JointSafety {
            k_velocity: 1.0,
            k_position: 10.0,
            soft_limits: Some([0.5, -0.5]),
        });
        assert!(e.contains("lower < upper"), "{e}");
        assert!(JointSafety::from_numeric("j", &[1.0, 2.0]).is_err());
        assert_eq!(
            JointSafety::from_numeric("j", &[4.0, 20.0, -2.0, -0.1]).unwrap(),
            JointSafety {
                k_velocity: 4.0,
                k_position: 20.0,
                soft_limits: Some([-2.0, -0.1]),
            }
        );
    }
}
