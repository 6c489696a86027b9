//! Strict CSV tables of named numeric columns. (Skeleton: owned by the forward-model work.)

/// Errors reading or writing data tables.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DataError {
    /// Placeholder until the module lands.
    #[error("{0}")]
    Other(String),
}
