//! The paper's studies, by name. (Skeleton: filled by the integration work.)

use crate::experiment::study::Study;

/// Names of the studies, in `sensorimotor list` order.
pub fn names() -> &'static [&'static str] {
    &[]
}

/// The study of that name.
pub fn lookup(_name: &str) -> Option<Box<dyn Study>> {
    None
}
