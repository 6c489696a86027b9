//! The paper's studies, by name: what `sensorimotor run <name>` runs. Each is an
//! [`crate::experiment::study::Study`]: a `[params]` type whose defaults are the paper's settings,
//! a `check` (the loop's components through [`common::check_run_settings`], then the study's own
//! rules) and a `run` that drives the loop of [`crate::agent`] on the simulated arm and returns
//! its trajectory, tables, metrics and claim values; the harness in [`crate::experiment`] applies
//! the spec's thresholds. [`register`] adds them to the binary's registry, with the `[params]`
//! keys that have moved ([`common::moved_keys`]).
//!
//! | study | paper | claims |
//! |---|---|---|
//! | `learning` | Sec. IV-B, Fig. 3 | C1, C2, C3 |
//! | `optimisation` | Sec. IV-C, Fig. 4 | C4a, C4b |
//! | `relevance` | Sec. IV-D, Figs. 5, 7 | C5a, C5b, C5c, C5d |
//! | `adaptation` | Sec. IV-E, Fig. 6 | C6a, C6b, C6c |
//! | `planning` | Sec. IV-F, Figs. 7, 8 | C7a, C7b, C7c |

use crate::experiment::Registry;

pub mod adaptation;
pub mod baselines;
pub mod common;
pub mod learning;
pub mod optimisation;
pub mod planning;
pub mod relevance;

pub use adaptation::Adaptation;
pub use learning::Learning;
pub use optimisation::Optimisation;
pub use planning::Planning;
pub use relevance::Relevance;

// `?` on the library's module errors inside a study's `run`.
macro_rules! library_errors {
    ($($t:ty),*) => {$(
        impl From<$t> for crate::experiment::study::StudyError {
            fn from(e: $t) -> Self {
                crate::experiment::study::StudyError::Library(e.into())
            }
        }
    )*};
}
library_errors!(
    crate::env::EnvError,
    crate::model::ModelError,
    crate::control::ControlError,
    crate::plan::PlanError,
    crate::mujoco::MjError
);

/// Names of the studies, in `sensorimotor list` order.
pub fn names() -> &'static [&'static str] {
    &[
        "learning",
        "optimisation",
        "relevance",
        "adaptation",
        "planning",
    ]
}

/// `registry` with the paper's studies added, in [`names`] order.
pub fn register(registry: Registry) -> Registry {
    registry
        .with_engine(crate::mujoco::version_string().unwrap_or_else(|e| format!("unknown ({e})")))
        .with(Learning)
        .with(Optimisation)
        .with(Relevance)
        .with(Adaptation)
        .with(Planning)
        .with_moved_keys(common::moved_keys())
}

#[cfg(test)]
mod tests {
    #[test]
    fn registered_in_list_order() {
        let r = super::register(crate::experiment::Registry::new());
        assert_eq!(r.names(), super::names());
    }
}
