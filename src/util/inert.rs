//! A setting that has no effect where it is set: the settings vocabulary below every component,
//! so a component can list its inert keys without naming the crate's error.

/// A setting that has no effect with the settings around it: a key some other key governs (it
/// is overridden or never read), so a value given there would change a run's identity and
/// nothing else. The harness rejects such a key when its value differs from the study's default.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Inert {
    /// Dotted key (a leaf or a whole section), relative to the value that lists it (grown by
    /// [`Inert::under`]).
    pub key: String,
    /// The key that governs it, relative to the same value; empty when a fact about the study
    /// governs it (e.g. a study that never plans).
    pub governed_by: String,
    /// How it is governed (what is used instead).
    pub why: String,
}

impl Inert {
    /// `key` is governed by `governed_by` (`why`: what is used instead).
    pub fn by(
        key: impl Into<String>,
        governed_by: impl Into<String>,
        why: impl Into<String>,
    ) -> Self {
        Inert {
            key: key.into(),
            governed_by: governed_by.into(),
            why: why.into(),
        }
    }

    /// `key` is never read, for the reason `why`.
    pub fn unused(key: impl Into<String>, why: impl Into<String>) -> Self {
        Inert::by(key, "", why)
    }

    /// The same, seen from the value that holds the lister under `prefix`.
    pub fn under(mut self, prefix: &str) -> Self {
        self.key = format!("{prefix}.{}", self.key);
        if !self.governed_by.is_empty() {
            self.governed_by = format!("{prefix}.{}", self.governed_by);
        }
        self
    }

    /// Every entry of `list` under `prefix`.
    pub fn all_under(list: Vec<Inert>, prefix: &str) -> Vec<Inert> {
        list.into_iter().map(|i| i.under(prefix)).collect()
    }
}
