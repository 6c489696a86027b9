//! Where the harness finds studies by name. The harness never names a study: the program that
//! assembles the binary fills the registry (`Registry::new().with(Learning)...`), and tests fill
//! it with their own.

use std::sync::Arc;

use super::study::{AnyStudy, Erased, Study};

/// A name → study lookup, in registration order (for error messages and `list`).
#[derive(Default, Clone)]
pub struct Registry {
    studies: Vec<Arc<dyn AnyStudy>>,
    names: Vec<String>,
}

impl Registry {
    /// An empty registry.
    pub fn new() -> Self {
        Self::default()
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
}

impl std::fmt::Debug for Registry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Registry")
            .field("names", &self.names)
            .finish()
    }
}
