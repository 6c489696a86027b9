//! A reporter of the long work inside one seed (babbling samples, the first fit, control
//! iterations, planner iterations). The harness hands one to the arm it loads; the arm and the
//! agent call it as they go and never print: what is shown, and how often, is the harness's
//! choice (`experiment::progress`).

use std::sync::Arc;

/// One step of a seed's work.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Work {
    /// Motor-babbling sample `sample` (from 1) of `total` is being simulated.
    Babble {
        /// The sample, from 1.
        sample: usize,
        /// Samples to simulate.
        total: usize,
    },
    /// The first fit of the forward model on `samples` babbling samples has started.
    Fit {
        /// The training set's size.
        samples: usize,
    },
    /// Control iteration `iteration` of at most `iterations` towards the seed's `target`-th
    /// target (counted from 1).
    Iteration {
        /// The target, from 1.
        target: usize,
        /// The iteration, from 1.
        iteration: usize,
        /// The iterations the target may take.
        iterations: usize,
    },
    /// RRT* iteration `iteration` of at most `of`.
    Plan {
        /// The iteration, from 1.
        iteration: usize,
        /// `planner.max_iterations`.
        of: usize,
    },
}

impl std::fmt::Display for Work {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Work::Babble { sample, total } => write!(f, "babbling, sample {sample}/{total}"),
            Work::Fit { samples } => write!(f, "fitting the forward model on {samples} samples"),
            Work::Iteration {
                target,
                iteration,
                iterations,
            } => write!(f, "target {target}, iteration {iteration}/{iterations}"),
            Work::Plan { iteration, of } => write!(f, "planning, RRT* iteration {iteration}/{of}"),
        }
    }
}

/// Where a seed reports its work: a callback the harness gives (it may be called from the
/// seed's thread at every step, so it should be cheap and decide itself how often to show).
#[derive(Clone)]
pub struct WorkReporter(Arc<dyn Fn(&Work) + Send + Sync>);

impl WorkReporter {
    /// A reporter calling `f` at every step.
    pub fn new(f: impl Fn(&Work) + Send + Sync + 'static) -> Self {
        WorkReporter(Arc::new(f))
    }

    /// Reports one step.
    pub fn report(&self, w: &Work) {
        (self.0)(w)
    }
}

impl std::fmt::Debug for WorkReporter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("WorkReporter")
    }
}
