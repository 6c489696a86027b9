//! Progress on stderr of the commands that run seeds (`run`, `sweep`, `check`): indicatif's bar
//! when stderr is a terminal; elsewhere (a Slurm or CI log, a pipe), where a bar draws nothing,
//! one plain line per finished seed or sweep item with the time elapsed and an estimate of the
//! time left; nothing at all when the command is quiet. Errors and results are not progress:
//! they are printed whatever is chosen here.
//!
//! Inside a seed, the work that can run long (babbling, the first fit, each control iteration,
//! the planner's iterations) reports through a [`WorkReporter`] the harness hands the seed: off
//! a terminal a line at most every [`WORK_LINE_INTERVAL_S`] seconds per seed (so a seed that
//! runs for minutes shows where it is, and a short one prints nothing more), on a terminal the
//! bar's message.

use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use crate::util::work::{Work, WorkReporter};

/// Seconds between two lines of one seed's work off a terminal; the environment variable
/// `SENSORIMOTOR_PROGRESS_S` sets another (`0`: every step).
pub const WORK_LINE_INTERVAL_S: f64 = 10.0;

/// Seconds between two updates of the bar's message by a seed's work.
const WORK_BAR_INTERVAL_S: f64 = 0.1;

/// The interval of the lines of a seed's work: `SENSORIMOTOR_PROGRESS_S` if set to a number
/// of seconds >= 0, else [`WORK_LINE_INTERVAL_S`] (with a note, once, when it is set to
/// something else).
fn work_line_interval() -> Duration {
    static NOTE: std::sync::Once = std::sync::Once::new();
    match std::env::var("SENSORIMOTOR_PROGRESS_S") {
        Err(_) => Duration::from_secs_f64(WORK_LINE_INTERVAL_S),
        Ok(v) => match v.trim().parse::<f64>() {
            Ok(s) if s.is_finite() && s >= 0.0 => Duration::from_secs_f64(s),
            _ => {
                NOTE.call_once(|| {
                    eprintln!(
                        "note: SENSORIMOTOR_PROGRESS_S=`{v}` is not a number of seconds >= 0; progress lines come every {WORK_LINE_INTERVAL_S} s"
                    )
                });
                Duration::from_secs_f64(WORK_LINE_INTERVAL_S)
            }
        },
    }
}

/// A reporter calling `show` with each step of the work and the time since the first, at most
/// once per `every`.
fn throttled(
    every: Duration,
    show: impl Fn(&Work, Duration) + Send + Sync + 'static,
) -> WorkReporter {
    let start = Instant::now();
    let last = Mutex::new(start);
    WorkReporter::new(move |w| {
        let now = Instant::now();
        let mut last = last.lock().unwrap_or_else(|e| e.into_inner());
        if now.duration_since(*last) >= every {
            *last = now;
            show(w, now.duration_since(start));
        }
    })
}

/// One line of a seed's work:
/// `learning: seed 3: target 2, iteration 7/15 (1 min 05 s into it)` (`babble: babbling, ...`
/// when `what` is empty).
fn work_line(prefix: &str, what: &str, w: &Work, elapsed: Duration) -> String {
    let what = if what.is_empty() {
        String::new()
    } else {
        format!("{what}: ")
    };
    format!(
        "{prefix}: {what}{w} ({} into it)",
        fmt_duration(elapsed.as_secs_f64())
    )
}

/// The reporter of a command's own long work outside a run (`babble`, which draws no bar):
/// a line on stderr at most every [`work_line_interval`], named by `prefix`.
pub fn command_work_reporter(prefix: &str) -> WorkReporter {
    let prefix = prefix.to_string();
    throttled(work_line_interval(), move |w, elapsed| {
        eprintln!("{}", work_line(&prefix, "", w, elapsed))
    })
}

/// How a command reports progress (`--quiet` is [`ProgressMode::Quiet`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ProgressMode {
    /// The bar on a terminal, plain lines elsewhere.
    #[default]
    Auto,
    /// Nothing.
    Quiet,
}

/// The progress of `total` items (seeds of a run, (cell, seed) items of a sweep).
pub(crate) struct Progress {
    kind: Kind,
    /// What the prefix of each line names (the experiment).
    prefix: String,
    /// The items' name in the count (`seeds`, `items`).
    unit: &'static str,
    total: usize,
    start: Instant,
    /// Items finished so far: counted and printed under one lock, so the lines count up.
    done: Mutex<usize>,
}

enum Kind {
    Bar(indicatif::ProgressBar),
    Lines,
    Off,
}

impl Progress {
    /// Progress over `total` items; `template` is the bar's (indicatif's template syntax).
    pub(crate) fn new(
        mode: ProgressMode,
        total: usize,
        unit: &'static str,
        prefix: &str,
        template: &str,
    ) -> Self {
        let kind = match mode {
            ProgressMode::Quiet => Kind::Off,
            ProgressMode::Auto if std::io::stderr().is_terminal() => {
                let pb = indicatif::ProgressBar::with_draw_target(
                    Some(total as u64),
                    indicatif::ProgressDrawTarget::stderr(),
                );
                if let Ok(style) = indicatif::ProgressStyle::with_template(template) {
                    pb.set_style(style);
                }
                pb.set_prefix(prefix.to_string());
                pb.tick();
                Kind::Bar(pb)
            }
            ProgressMode::Auto => Kind::Lines,
        };
        Progress {
            kind,
            prefix: prefix.to_string(),
            unit,
            total,
            start: Instant::now(),
            done: Mutex::new(0),
        }
    }

    /// One item finished: `what` names it (`seed 3`), `failed` says it ended in an error.
    pub(crate) fn item_done(&self, what: &str, failed: bool) {
        let mut done = self.done.lock().unwrap_or_else(|e| e.into_inner());
        *done += 1;
        match &self.kind {
            Kind::Bar(pb) => pb.inc(1),
            Kind::Lines => eprintln!(
                "{}",
                line(
                    &self.prefix,
                    what,
                    failed,
                    *done,
                    self.total,
                    self.unit,
                    self.start.elapsed()
                )
            ),
            Kind::Off => {}
        }
    }

    /// Where the seed or item `what` (`seed 3`) reports its work: a line at most every
    /// [`work_line_interval`] off a terminal, the bar's message on one; none when quiet.
    pub(crate) fn work_reporter(&self, what: String) -> Option<WorkReporter> {
        match &self.kind {
            Kind::Off => None,
            Kind::Bar(pb) => {
                let pb = pb.clone();
                Some(throttled(
                    Duration::from_secs_f64(WORK_BAR_INTERVAL_S),
                    move |w, _| pb.set_message(format!("{what}: {w}")),
                ))
            }
            Kind::Lines => {
                let prefix = self.prefix.clone();
                Some(throttled(work_line_interval(), move |w, elapsed| {
                    eprintln!("{}", work_line(&prefix, &what, w, elapsed))
                }))
            }
        }
    }

    /// The bar's message (a count of failures, say); plain lines carry theirs per item.
    pub(crate) fn set_message(&self, msg: String) {
        if let Kind::Bar(pb) = &self.kind {
            pb.set_message(msg);
        }
    }

    /// Clears the bar (the results table follows it).
    pub(crate) fn finish(&self) {
        if let Kind::Bar(pb) = &self.kind {
            pb.finish_and_clear();
        }
    }
}

/// One plain progress line:
/// `learning: seed 3 done (2/5 seeds, 12.3 s elapsed, about 18 s left)`. The estimate assumes
/// the items left take as long on average as the finished ones (they run on the same threads).
fn line(
    prefix: &str,
    what: &str,
    failed: bool,
    done: usize,
    total: usize,
    unit: &str,
    elapsed: Duration,
) -> String {
    let status = if failed { "FAILED" } else { "done" };
    let left = if done < total && done > 0 {
        let per_item = elapsed.as_secs_f64() / done as f64;
        format!(
            ", about {} left",
            fmt_duration(per_item * (total - done) as f64)
        )
    } else {
        String::new()
    };
    format!(
        "{prefix}: {what} {status} ({done}/{total} {unit}, {} elapsed{left})",
        fmt_duration(elapsed.as_secs_f64())
    )
}

/// Seconds as a person reads them: `12.3 s`, `4 min 05 s`, `2 h 07 min`.
fn fmt_duration(s: f64) -> String {
    // Below 59.95 s the tenths do not round up to 60.0.
    if s < 59.95 {
        return format!("{s:.1} s");
    }
    let whole = s.round() as u64;
    if whole < 3600 {
        format!("{} min {:02} s", whole / 60, whole % 60)
    } else {
        format!("{} h {:02} min", whole / 3600, (whole % 3600) / 60)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_names_the_item_the_count_the_elapsed_time_and_the_time_left() {
        let l = line(
            "learning",
            "seed 3",
            false,
            2,
            5,
            "seeds",
            Duration::from_secs_f64(12.0),
        );
        assert_eq!(
            l,
            "learning: seed 3 done (2/5 seeds, 12.0 s elapsed, about 18.0 s left)"
        );
        let last = line(
            "learning",
            "seed 4",
            true,
            5,
            5,
            "seeds",
            Duration::from_secs(300),
        );
        assert_eq!(
            last,
            "learning: seed 4 FAILED (5/5 seeds, 5 min 00 s elapsed)"
        );
    }

    #[test]
    fn a_work_line_names_the_seed_the_step_and_the_time_into_it() {
        let w = Work::Iteration {
            target: 2,
            iteration: 7,
            iterations: 15,
        };
        assert_eq!(
            work_line("learning", "seed 3", &w, Duration::from_secs(65)),
            "learning: seed 3: target 2, iteration 7/15 (1 min 05 s into it)"
        );
        let b = Work::Babble {
            sample: 120,
            total: 2000,
        };
        assert_eq!(
            work_line("x", "seed 0", &b, Duration::from_secs_f64(1.25)),
            "x: seed 0: babbling, sample 120/2000 (1.2 s into it)"
        );
    }

    #[test]
    fn work_is_shown_at_most_once_per_interval() {
        use std::sync::atomic::{AtomicUsize, Ordering};
        use std::sync::Arc;
        let shown = Arc::new(AtomicUsize::new(0));
        let s = Arc::clone(&shown);
        let r = throttled(Duration::from_secs(3600), move |_, _| {
            s.fetch_add(1, Ordering::SeqCst);
        });
        for k in 0..1000 {
            r.report(&Work::Babble {
                sample: k + 1,
                total: 1000,
            });
        }
        assert_eq!(
            shown.load(Ordering::SeqCst),
            0,
            "nothing within the interval"
        );
        let s = Arc::clone(&shown);
        let every = throttled(Duration::ZERO, move |_, _| {
            s.fetch_add(1, Ordering::SeqCst);
        });
        for k in 0..5 {
            every.report(&Work::Plan {
                iteration: k,
                of: 5,
            });
        }
        assert_eq!(shown.load(Ordering::SeqCst), 5);
    }

    #[test]
    fn durations_read_in_seconds_minutes_or_hours() {
        assert_eq!(fmt_duration(0.04), "0.0 s");
        assert_eq!(fmt_duration(59.9), "59.9 s");
        assert_eq!(fmt_duration(65.0), "1 min 05 s");
        assert_eq!(fmt_duration(7620.0), "2 h 07 min");
    }
}
