//! The simulated arm: controlled joints, control period, counterbalance, velocity limit, payload,
//! motor babbling. General over MJCF: nothing here assumes the PR2.
//!
//! - [`Arm`] (`arm.rs`): the environment. Its controlled joints are the hinge/slide joints driven by
//!   the model's motor actuators; the state is `[q, qd]` of those joints, the action their
//!   actuators' controls, bounded by the control ranges.
//! - [`ArmConfig`]: control period, velocity limit, gravity compensation, payload body.
//! - [`EnvReport`] (`report.rs`): what the environment applies to an arm, as `model info` and `run`
//!   print it.
//! - [`Samples`] (`babble.rs`): `(S, A, dS)` records of motor babbling, written as CSV.

mod arm;
mod babble;
mod config;
mod lock;
mod pid;
mod report;
mod safety;
mod true_model;

pub use arm::{Arm, JointInfo, JointKind, Tolerance, PAYLOAD_MAX_KG};
pub use babble::{
    JointBabble, Samples, MIN_ACTION_SPREAD, RANGE_START_SLACK, SENSED_FLOOR, SENSED_GROW,
    SENSED_SHRINK,
};
pub use config::{
    ArmConfig, BabbleCenter, BabbleDraw, BabbleLookahead, BabbleRedraw, MAX_BABBLE_REDRAWS,
};
pub use pid::{PidGains, PidOutcome, PID_NUMERIC_PREFIX};
pub use report::{EnvReport, PayloadReport, Source};
pub use safety::{JointSafety, DEFAULT_GAIN_STABILITY_FRACTION, SAFETY_NUMERIC_PREFIX};
pub use true_model::{RolloutCounts, TrueModel, FD_STEP_REL};

use crate::mujoco::MjError;

/// Errors of the arm environment.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EnvError {
    /// MuJoCo failed (loading, an engine error, a simulation fault).
    #[error(transparent)]
    Mujoco(#[from] MjError),
    /// The model has no motor actuator on a hinge or slide joint, so there is nothing to control.
    #[error(
        "the model has no motor actuators on hinge or slide joints, so it has no controlled joints; \
         add e.g. <actuator><motor joint=\"...\" ctrlrange=\"-1 1\"/></actuator>"
    )]
    NoMotorActuators,
    /// A motor actuator is not usable as a controlled joint's actuator.
    #[error("actuator '{actuator}': {reason}")]
    BadActuator {
        /// Actuator name.
        actuator: String,
        /// What is wrong and how to fix it.
        reason: String,
    },
    /// A configuration value is invalid.
    #[error("invalid arm config `{key}`: {reason}")]
    Config {
        /// The `ArmConfig` field.
        key: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// A vector had the wrong length.
    #[error("{what} has {got} values, expected {expected} (one per controlled joint: {joints})")]
    Length {
        /// What was passed (action, pose).
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Given length.
        got: usize,
        /// The controlled joints, in order.
        joints: String,
    },
    /// A value was NaN or infinite.
    #[error("{what}[{index}] is not finite ({value})")]
    NonFinite {
        /// What was passed.
        what: &'static str,
        /// Index of the value.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A reset pose puts a joint outside its range.
    #[error("reset pose: joint '{joint}' at {q} is outside its range [{lo}, {hi}]")]
    OutOfRange {
        /// Joint name.
        joint: String,
        /// Requested position.
        q: f64,
        /// Lower limit.
        lo: f64,
        /// Upper limit.
        hi: f64,
    },
    /// The payload mass is outside 0 ..= 2 kg.
    #[error("payload {kg} kg is outside 0 ..= {max} kg")]
    PayloadRange {
        /// Requested mass (kg).
        kg: f64,
        /// Maximum (kg).
        max: f64,
    },
    /// The model has no payload body.
    #[error(
        "the model has no body named '{name}' to carry a payload; add one (welded to the gripper) \
         or name the body that carries it with `arm.env.payload_body` (`model info` lists what the \
         environment applies)"
    )]
    NoPayloadBody {
        /// The configured body name.
        name: String,
    },
    /// The payload body is moved by none of the controlled joints: a payload there changes nothing.
    #[error(
        "the payload body '{name}' (`arm.env.payload_body`) is moved by none of the controlled \
         joints ({joints}), so a payload there changes nothing; name a body on the arm's last \
         link (or control the joints that carry it, `arm.env.joints`)"
    )]
    PayloadNotCarried {
        /// The configured body name.
        name: String,
        /// The controlled joints.
        joints: String,
    },
    /// The payload mass equals the payload body's current mass: setting it changes nothing.
    #[error(
        "a payload of {kg} kg on body '{name}' (`arm.env.payload_body`) changes nothing: the body \
         already has that mass; name a body meant to carry the payload (e.g. a massless \
         <body name=\"payload\"> welded to the gripper) or choose another mass"
    )]
    PayloadUnchanged {
        /// The configured body name.
        name: String,
        /// The requested mass (kg), equal to the body's.
        kg: f64,
    },
    /// Writing a file failed.
    #[error("cannot write {path}: {reason}")]
    Io {
        /// The path.
        path: String,
        /// What went wrong.
        reason: String,
    },
}
