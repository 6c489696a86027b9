//! The crate's error: one `#[from]` variant per module error, so callers can `match` (a sweep
//! cell that fails in physics is recorded and the sweep goes on; a bad spec stops everything).
//! The experiment harness has its own error ([`crate::experiment::ExperimentError`]), which wraps
//! this one: the library never names the harness.
//!
//! [`SettingError`] is a setting that its component rejected, by its dotted key: the component's
//! typed error stays its source, and the key grows as the error goes up
//! ([`SettingError::under`]), so a study can report `params.arm.env.control_period_s`.

/// Any error of the library.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// MuJoCo failed (load, simulation fault, version mismatch).
    #[error(transparent)]
    Mujoco(#[from] crate::mujoco::MjError),
    /// The arm environment rejected a request.
    #[error(transparent)]
    Env(#[from] crate::env::EnvError),
    /// A Gaussian-process computation failed.
    #[error(transparent)]
    Gp(#[from] crate::gp::GpError),
    /// An optimiser was misconfigured.
    #[error(transparent)]
    Optim(#[from] crate::optim::OptimError),
    /// The forward model failed.
    #[error(transparent)]
    Model(#[from] crate::model::ModelError),
    /// Action selection or the loop failed.
    #[error(transparent)]
    Control(#[from] crate::control::ControlError),
    /// Planning failed.
    #[error(transparent)]
    Plan(#[from] crate::plan::PlanError),
    /// A data table was malformed.
    #[error(transparent)]
    Data(#[from] crate::data::DataError),
    /// A setting was rejected by its component's check.
    #[error(transparent)]
    Setting(#[from] SettingError),
    /// File I/O failed.
    #[error("{context}: {source}")]
    Io {
        /// What was being done.
        context: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
}

impl Error {
    /// The dotted key of the setting this error is about, relative to the component that
    /// checked it (`control_period_s`, `rprop.tol_value`, `select.position_weight`), if it is
    /// a configuration error.
    pub fn setting_key(&self) -> Option<String> {
        use crate::control::ControlError;
        use crate::plan::PlanError;
        fn control(e: &ControlError) -> Option<String> {
            match e {
                ControlError::InvalidConfig { key, .. } => Some(key.clone()),
                ControlError::Optimiser { section, source } => Some(match source {
                    crate::optim::OptimError::InvalidParameter { key, .. } => {
                        format!("{section}.{key}")
                    }
                }),
                _ => None,
            }
        }
        match self {
            Error::Env(crate::env::EnvError::Config { key, .. }) => Some(key.to_string()),
            Error::Optim(crate::optim::OptimError::InvalidParameter { key, .. }) => {
                Some(key.to_string())
            }
            Error::Model(crate::model::ModelError::InvalidConfig { key, .. }) => {
                Some(key.to_string())
            }
            Error::Model(crate::model::ModelError::FitConfig { key, .. }) => {
                Some(if key.is_empty() {
                    "fit".to_string()
                } else {
                    format!("fit.{key}")
                })
            }
            Error::Control(e) => control(e),
            Error::Plan(PlanError::InvalidConfig { key, .. }) => Some(key.clone()),
            Error::Plan(PlanError::Control(e)) => control(e).map(|k| format!("select.{k}")),
            Error::Setting(s) => Some(s.key.clone()),
            _ => None,
        }
    }
}

/// A setting that its component rejected: the dotted key and why.
#[derive(Debug, thiserror::Error)]
#[error("`{key}`")]
pub struct SettingError {
    /// Dotted key, relative to the value that was checked (grown by [`SettingError::under`]).
    pub key: String,
    /// Why: the component's own error, or a rule that involves several settings.
    #[source]
    pub source: SettingCause,
}

/// Why a setting was rejected.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SettingCause {
    /// The component's check failed (its typed error).
    #[error(transparent)]
    Component(Box<Error>),
    /// A rule of the caller (e.g. a study that needs exactly two targets).
    #[error("{0}")]
    Rule(String),
}

impl SettingError {
    /// A component's configuration error, keyed by the setting it names
    /// ([`Error::setting_key`]; empty when it names none).
    pub fn of(e: impl Into<Error>) -> Self {
        let e = e.into();
        if let Error::Setting(s) = e {
            return s;
        }
        SettingError {
            key: e.setting_key().unwrap_or_default(),
            source: SettingCause::Component(Box::new(e)),
        }
    }

    /// A rule on `key` that the caller enforces.
    pub fn rule(key: impl Into<String>, reason: impl Into<String>) -> Self {
        SettingError {
            key: key.into(),
            source: SettingCause::Rule(reason.into()),
        }
    }

    /// The same error seen from the value that holds the checked one under `prefix`
    /// (`"env"` + `control_period_s` -> `env.control_period_s`).
    pub fn under(mut self, prefix: &str) -> Self {
        self.key = if self.key.is_empty() {
            prefix.to_string()
        } else {
            format!("{prefix}.{}", self.key)
        };
        self
    }
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

pub use crate::util::Inert;
