//! The paper's studies, by name: what `sensorimotor run <name>` runs. Each study reads its typed
//! `[params]` (defaults are the paper's settings), runs the loop of [`crate::agent`] on the
//! simulated arm and returns its trajectory, tables, metrics and claim values; the harness in
//! [`crate::experiment`] applies the spec's thresholds.
//!
//! | study | paper | claims |
//! |---|---|---|
//! | `learning` | Sec. IV-B, Fig. 3 | C1, C2, C3 |
//! | `optimisation` | Sec. IV-C, Fig. 4 | C4a, C4b |
//! | `relevance` | Sec. IV-D, Figs. 5, 7 | C5a, C5b |
//! | `adaptation` | Sec. IV-E, Fig. 6 | C6a, C6b, C6c |
//! | `planning` | Sec. IV-F, Figs. 7, 8 | C7a, C7b, C7c |

use crate::experiment::study::Study;

pub mod adaptation;
pub mod common;
pub mod learning;
pub mod optimisation;
pub mod planning;
pub mod relevance;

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

/// The study of that name.
pub fn lookup(name: &str) -> Option<Box<dyn Study>> {
    Some(match name {
        "learning" => Box::new(learning::Learning),
        "optimisation" => Box::new(optimisation::Optimisation),
        "relevance" => Box::new(relevance::Relevance),
        "adaptation" => Box::new(adaptation::Adaptation),
        "planning" => Box::new(planning::Planning),
        _ => return None,
    })
}

/// A study's params that do not fit the run (e.g. a 2-joint study on a 5-joint selection).
pub(crate) fn bad_params(message: String) -> crate::Error {
    crate::Error::Study(message)
}
