//! Where the harness finds studies: the crate's own ([`Registry::builtin`], i.e.
//! [`crate::studies`]) or an injected set (tests register fake studies).

use super::study::Study;

type LookupFn<'a> = dyn Fn(&str) -> Option<Box<dyn Study>> + Send + Sync + 'a;

/// A name → study lookup, plus the list of names (for error messages and `list`).
pub struct Registry<'a> {
    names: Vec<String>,
    lookup: Box<LookupFn<'a>>,
}

impl<'a> Registry<'a> {
    /// A registry from a list of names and a lookup function.
    pub fn new(
        names: Vec<String>,
        lookup: impl Fn(&str) -> Option<Box<dyn Study>> + Send + Sync + 'a,
    ) -> Self {
        Registry {
            names,
            lookup: Box::new(lookup),
        }
    }

    /// The studies of this crate ([`crate::studies::names`], [`crate::studies::lookup`]).
    pub fn builtin() -> Registry<'static> {
        Registry::new(
            crate::studies::names()
                .iter()
                .map(|s| s.to_string())
                .collect(),
            crate::studies::lookup,
        )
    }

    /// The study of that name.
    pub fn get(&self, name: &str) -> Option<Box<dyn Study>> {
        (self.lookup)(name)
    }

    /// The registered names.
    pub fn names(&self) -> &[String] {
        &self.names
    }
}

impl std::fmt::Debug for Registry<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Registry")
            .field("names", &self.names)
            .finish()
    }
}
