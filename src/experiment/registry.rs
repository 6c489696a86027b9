//! Where the harness finds studies by name. The harness never names a study: the program that
//! assembles the binary fills the registry (`Registry::new().with(Learning)...`), and tests fill
//! it with their own.

use std::sync::Arc;

use super::study::{AnyStudy, Erased, Study};

/// A `[params]` key that has moved: its old dotted spelling (relative to `[params]`) and the key
/// that holds the setting now. A spec file or `--set` that uses the old spelling (or a key below
/// it) is an error naming the new one ([`super::ExperimentError::MovedKey`]), never silently
/// dropped.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MovedKey {
    /// The old spelling, e.g. `agent.model.fit_iters`.
    pub old: String,
    /// Where the setting is now, e.g. `agent.model.fit.rprop.max_iters`.
    pub new: String,
}

/// A name → study lookup, in registration order (for error messages and `list`).
#[derive(Default, Clone)]
pub struct Registry {
    studies: Vec<Arc<dyn AnyStudy>>,
    names: Vec<String>,
    moved: Vec<MovedKey>,
    engine: Option<String>,
}

impl Registry {
    /// An empty registry.
    pub fn new() -> Self {
        Self::default()
    }

    /// The registry whose studies run on the simulator `engine` (its version string, recorded as
    /// `mujoco_version` in each run's `provenance.toml`): the harness knows no simulator.
    pub fn with_engine(mut self, engine: impl Into<String>) -> Self {
        self.engine = Some(engine.into());
        self
    }

    /// The simulator's version string ("none" for studies that declared none).
    pub fn engine(&self) -> &str {
        self.engine.as_deref().unwrap_or("none")
    }

    /// The registry with `study` added under [`Study::NAME`] (a name given twice: the last one
    /// wins).
    pub fn with<S: Study>(mut self, study: S) -> Self {
        let erased: Arc<dyn AnyStudy> = Arc::new(Erased(Arc::new(study)));
        match self.names.iter().position(|n| n == S::NAME) {
            Some(i) => self.studies[i] = erased,
            None => {
                self.names.push(S::NAME.to_string());
                self.studies.push(erased);
            }
        }
        self
    }

    /// The study of that name.
    pub fn get(&self, name: &str) -> Option<Arc<dyn AnyStudy>> {
        let i = self.names.iter().position(|n| n == name)?;
        Some(Arc::clone(&self.studies[i]))
    }

    /// The registered names.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The registry with `keys` added to the moved `[params]` keys of its studies.
    pub fn with_moved_keys(mut self, keys: impl IntoIterator<Item = MovedKey>) -> Self {
        self.moved.extend(keys);
        self
    }

    /// The moved `[params]` keys ([`MovedKey`]).
    pub fn moved_keys(&self) -> &[MovedKey] {
        &self.moved
    }
}

impl std::fmt::Debug for Registry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Registry")
            .field("names", &self.names)
            .finish()
    }
}
