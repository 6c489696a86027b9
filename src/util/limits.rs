//! Upper bounds on the numbers that work or memory scales with, in one place. Each is checked
//! where the number is read (a flag, a spec key, a file), and the error names the bound and the
//! value; `docs/FORMATS.md` ("Bounds") lists them with these reasons.
//!
//! The bounds are generous for the paper's settings (20 babbling samples, 101² grid points,
//! 5 seeds, 0.5 s periods) and exist so that a typo (`1e9` for `1e3`, `0..100000000` for
//! `0..100`) fails in milliseconds instead of hanging a machine for days or aborting on an
//! allocation.

/// Largest seed (2^63 - 1): seeds are written to TOML (`spec.resolved.toml`, `provenance.toml`),
/// whose integers are signed 64-bit, so a larger seed could not be recorded.
pub const MAX_SEED: u64 = i64::MAX as u64;

/// Most seeds one run, spec or sweep lists (each seed is a whole run of the study: about 1 to
/// 60 s on this machine kind, so 10 000 seeds are hours to days of work).
pub const MAX_SEEDS: usize = 10_000;

/// Most cells (products of the axes' values) in one sweep grid: each is resolved and checked
/// up front, and each runs every seed.
pub const MAX_SWEEP_CELLS: usize = 10_000;

/// Most (cell, seed) items in one sweep grid (across all shards): one cell file each.
pub const MAX_SWEEP_ITEMS: usize = 1_000_000;

/// Most worker threads (`--jobs`): more threads than cores only slow a run down, and the
/// largest common machines have 256 hardware threads.
pub const MAX_JOBS: usize = 256;

/// Most bootstrap resamples per interval (`compare --resamples`, `plot --resamples`): each draws
/// one value per seed, for every arm (or cell) and every claim and metric compared, so 10^6
/// resamples of 10 seeds are 10^7 draws per interval, seconds each.
pub const MAX_BOOTSTRAP_RESAMPLES: usize = 1_000_000;

/// Longest control period, seconds (`control_period_s`, `--control-period-s`): one period is
/// `period / timestep` MuJoCo steps (10 000 at the PR2's 1 ms), per babbling sample and per
/// control iteration. The paper's is 0.5 s.
pub const MAX_CONTROL_PERIOD_S: f64 = 10.0;

/// Most motor-babbling samples (`babble --samples`, `agent.babble_samples`): one control period
/// of simulation each, and its redraws (docs/FORMATS.md's bounds table gives the cost at the
/// bound).
pub const MAX_BABBLE_SAMPLES: usize = 100_000;

/// Largest training set of one GP (`agent.model.max_samples`, `fit --max-samples`): the exact
/// GP's fit costs O(N^3) per likelihood evaluation and O(N^2) memory per output: at 2000 a fit
/// of one output takes minutes (docs/FORMATS.md's bounds table gives the costs).
pub const MAX_MODEL_SAMPLES: usize = 2_000;

/// `fit`'s default sample budget (`--max-samples`): more rows than this are refused unless
/// `--subsample` (a seeded random subset) or a larger `--max-samples` is given.
pub const FIT_DEFAULT_MAX_SAMPLES: usize = 1_000;

/// Most points per axis of the `optimisation` study's dense grid over the 2-joint action box
/// (`grid_points`; the paper's figure needs ~100): the grid costs `grid_points^2` model
/// evaluations per query.
pub const MAX_GRID_POINTS: usize = 2_001;

/// Most targets of one run (`targets.count`, `targets.explicit`).
pub const MAX_TARGETS: usize = 10_000;

/// Most control iterations spent on one target (`targets.iterations`): each is one control
/// period of simulation plus a decision.
pub const MAX_TARGET_ITERATIONS: usize = 10_000;

/// Most random starts per output of `fit --restarts`.
pub const MAX_FIT_RESTARTS: usize = 1_000;

/// Most Rprop iterations per start of `fit --max-iters`.
pub const MAX_FIT_ITERS: usize = 100_000;

/// Most MuJoCo steps in one control period (`control_period_s` / the MJCF's `timestep`): every
/// babbling sample, control iteration and true-model rollout simulates a period. At the PR2's
/// cost (about 12 µs per step) 100 000 steps are about a second per period; the PR2's 0.5 s at
/// 1 ms is 500 steps. Checked when the model is loaded, so it bounds the MJCF's own timestep.
pub const MAX_STEPS_PER_PERIOD: usize = 100_000;

/// Most controlled (motor-driven) joints of an arm: the forward model is one GP per state
/// component (2 per joint) over 3 inputs per joint, and each decision searches an action of
/// one value per joint. The paper's arm has 5; a humanoid has about 30.
pub const MAX_JOINTS: usize = 64;

/// Most columns of a CSV header (`fit`, `predict`): each row is parsed into every column.
pub const MAX_CSV_COLUMNS: usize = 10_000;

/// Most data rows of a CSV read by `fit` or `predict` (`fit` refuses more than its sample
/// budget, but only after reading them; `predict` solves against the training set per row).
pub const MAX_CSV_ROWS: usize = 1_000_000;

/// Largest CSV file read by `fit` or `predict`, bytes (1 GiB): it is read into memory whole.
pub const MAX_CSV_BYTES: u64 = 1 << 30;

/// Most Rprop iterations per start of the model's fits (`agent.model.fit.rprop.max_iters`,
/// `agent.model.refit_iters`, `agent.model.fit.screen_iters`): as [`MAX_FIT_ITERS`], one likelihood
/// evaluation each.
pub const MAX_MODEL_FIT_ITERS: usize = MAX_FIT_ITERS;

/// Most random starts of the model's initial fit (`agent.model.fit.restarts`,
/// `agent.model.fit.small_restarts`): as [`MAX_FIT_RESTARTS`].
pub const MAX_MODEL_RESTARTS: usize = MAX_FIT_RESTARTS;

/// Most entries of the polish lists (`agent.model.polish_thresholds`,
/// `agent.model.polish_noise_factors`): one extra start of the initial fit each.
pub const MAX_POLISH_STARTS: usize = 100;

/// Most random starts of one action selection (`select.starts`, `planner.extend_starts`,
/// `planner.rewire_starts`): a whole optimisation each, per control step or per tree extension.
pub const MAX_SELECT_STARTS: usize = 1_000;

/// Most optimiser iterations per start of one action selection (`select.max_iters`,
/// `planner.rewire_max_iters`): one model evaluation and gradient each (the paper's is 20).
pub const MAX_SELECT_ITERS: usize = 100_000;

/// Most samples (iterations) of one RRT* plan (`planner.max_iterations`): an action selection
/// each (about 1 ms on the PR2's two joints).
pub const MAX_PLAN_ITERATIONS: usize = 100_000;

/// Most nodes of one RRT* tree (`planner.max_nodes`): each iteration scans the tree for its
/// nearest nodes.
pub const MAX_PLAN_NODES: usize = 100_000;

/// Most neighbours of a new node (`planner.max_neighbours`), redraws of a sample
/// (`planner.sample_attempts`), control periods of a goal connection
/// (`planner.goal_connect_steps`) and replans per target (`agent.max_replans`): each is an action
/// selection (or a whole plan), per iteration.
pub const MAX_PLAN_REPEATS: usize = 10_000;

/// Most control iterations of one run, over its targets (`targets.count` × `targets.iterations`,
/// a relevance snapshot's iteration, an adaptation hold): each is a period of simulation and a
/// decision with a model update (about 10 ms to 1 s), so 1 000 000 is hours to days.
pub const MAX_RUN_ITERATIONS: usize = 1_000_000;

/// Most redraws of one babbling action whose joint would leave its range
/// (`arm.env.babble_max_redraws`): a period of simulation each.
pub const MAX_BABBLE_REDRAWS: usize = 1_000;

/// Most timed pairs of C5d's equal-work comparison (`equal_work_repeats` of `relevance`): each
/// is a refit of every output and an action selection, twice (about 10 ms to 1 s).
pub const MAX_EQUAL_WORK_REPEATS: usize = 10_000;

/// Why `value` is refused when it is above `bound` (the constant `name`), for an error message:
/// `= 200001 is above MAX_MODEL_FIT_ITERS = 100000: <why>`; `None` within the bound.
pub fn over(value: usize, name: &str, bound: usize, why: &str) -> Option<String> {
    (value > bound).then(|| format!("= {value} is above {name} = {bound}: {why}"))
}
