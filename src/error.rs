//! The crate's error: one `#[from]` variant per module error, so callers can `match` (a sweep
//! cell that fails in physics is recorded and the sweep goes on; a bad spec stops everything).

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
    /// An experiment spec or run failed.
    #[error(transparent)]
    Experiment(#[from] crate::experiment::ExperimentError),
    /// A data table was malformed.
    #[error(transparent)]
    Data(#[from] crate::data::DataError),
    /// A study's parameters do not fit the run.
    #[error("{0}")]
    Study(String),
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

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
