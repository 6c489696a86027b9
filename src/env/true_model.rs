//! [`TrueModel`]: the simulator itself as a [`Dynamics`], the baseline that separates what
//! learning loses from what the controller's structure loses.
//!
//! `F(S, A)` is computed by doing what the arm does: from the arm's full simulation state with
//! the controlled joints set to `S`, hold `A` for one control period on scratch data (a
//! [`Arm::fork`]: the same model, payload, counterbalance and safety controller), and return
//! `S_{t+1} - S`. The action Jacobian is by one-sided finite differences (MuJoCo 2.2.2's
//! `mjd_transitionFD` linearises one physics step with the controls fixed, which misses the
//! safety controller acting on the velocity inside the period). The predictive variance is 0.
//! Every call is deterministic: the same state and action give the same bits, on any thread.
//!
//! So results are remembered: until the next [`TrueModel::sync`], a mean (and Jacobian) asked
//! for again at the same state and action, bit for bit, is returned without simulating (the
//! search's chosen action, which it evaluated already; a planner steering again from the same
//! node with the same start). Only the rollouts at the asked action are kept, not the
//! finite-difference columns.

use std::collections::HashMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use rayon::prelude::*;

use super::arm::{Arm, Snapshot};
use super::EnvError;
use crate::dynamics::Dynamics;

/// Finite-difference step of the action Jacobian, as a fraction of each action's range. The
/// simulation is deterministic, so the only noise is rounding (about 1e-13 of a state change);
/// 1e-5 of a ±3 N·m range (6e-5 N·m) keeps that below 1e-8 relative while the truncation error of
/// a smooth response stays of the same order.
pub const FD_STEP_REL: f64 = 1e-5;

/// The simulator as a one-step model (see the module docs).
pub struct TrueModel {
    /// Scratch arms on the current model; one is taken per rollout, so rollouts may run on
    /// several threads at once.
    pool: Mutex<Vec<Arm>>,
    /// A fork kept as the template of new scratch arms.
    template: Mutex<Arm>,
    /// The full simulation state the rollouts start from (all joints, not only the controlled
    /// ones).
    base: Snapshot,
    bounds: Vec<(f64, f64)>,
    n: usize,
    /// [`Arm::model_key`] of the arm followed.
    source: usize,
    /// Physics timestep of the rollouts as a multiple of the arm's (1: the simulator itself).
    factor: usize,
    /// Run the Jacobian's columns on rayon's pool (default true).
    pub parallel: bool,
    counts: Counters,
    /// Results at the asked `(state, action)` since the last sync (module docs).
    memo: Mutex<Memo>,
}

/// Remembered results: the bits of `state ++ action` to the state change and, when it was
/// computed, the action Jacobian. Emptied when it reaches [`MEMO_CAP`] entries (a planner's
/// searches between two syncs ask for a few thousand; a loop's decision for about a hundred).
type Memo = HashMap<Vec<u64>, (Vec<f64>, Option<Vec<f64>>)>;

#[derive(Default)]
struct Counters {
    rollouts: AtomicUsize,
    hits: AtomicUsize,
}

/// Most entries of the memo (about 1 MB at 5 joints).
const MEMO_CAP: usize = 1 << 13;

/// Rollouts done and memo hits of a [`TrueModel`] since it was made ([`TrueModel::counts`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RolloutCounts {
    /// Control periods simulated.
    pub rollouts: usize,
    /// Means or Jacobians answered from the memo.
    pub hits: usize,
}

impl std::fmt::Debug for TrueModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TrueModel")
            .field("joints", &self.n)
            .finish()
    }
}

impl TrueModel {
    /// The simulator of `arm` as it is now: its model (with the current payload) and its full
    /// state, for the joints that are not controlled.
    pub fn of(arm: &Arm) -> Result<TrueModel, EnvError> {
        Self::with_step_factor(arm, 1)
    }

    /// As [`TrueModel::of`], the rollouts simulating with a physics timestep `factor` times the
    /// arm's (`factor` must divide the arm's physics steps per control period): a cheaper,
    /// approximate simulator, for when the exact one is too slow for a budget. 1 is exact.
    pub fn with_step_factor(arm: &Arm, factor: usize) -> Result<TrueModel, EnvError> {
        let template = arm.fork_coarse(factor)?;
        Ok(TrueModel {
            pool: Mutex::new(Vec::new()),
            base: arm.save(),
            bounds: arm.action_bounds(),
            n: arm.n_joints(),
            source: arm.model_key(),
            factor,
            template: Mutex::new(template),
            parallel: true,
            memo: Mutex::new(Memo::new()),
            counts: Default::default(),
        })
    }

    /// Rollouts done and memo hits so far.
    pub fn counts(&self) -> RolloutCounts {
        RolloutCounts {
            rollouts: self.counts.rollouts.load(Ordering::Relaxed),
            hits: self.counts.hits.load(Ordering::Relaxed),
        }
    }

    /// The physics timestep of the rollouts as a multiple of the arm's (1: exact).
    pub fn step_factor(&self) -> usize {
        self.factor
    }

    /// Follows `arm`: its current state, and its model if it changed (a new payload).
    pub fn sync(&mut self, arm: &Arm) -> Result<(), EnvError> {
        if arm.model_key() != self.source {
            let counts = std::mem::take(&mut self.counts);
            *self = TrueModel {
                parallel: self.parallel,
                counts,
                ..TrueModel::with_step_factor(arm, self.factor)?
            };
        } else {
            self.base = arm.save();
            self.memo_mut().clear();
        }
        Ok(())
    }

    /// The state after holding `a` for one period from `s` (`2n` values into `out`); NaN if the
    /// simulation fails there (a MuJoCo error or fault), which action selection treats as an
    /// infinite cost.
    pub fn rollout(&self, s: &[f64], a: &[f64], out: &mut [f64]) {
        self.counts.rollouts.fetch_add(1, Ordering::Relaxed);
        let mut arm = match self.pool.lock().unwrap_or_else(|e| e.into_inner()).pop() {
            Some(arm) => arm,
            None => {
                let t = self.template.lock().unwrap_or_else(|e| e.into_inner());
                match t.fork() {
                    Ok(a) => a,
                    Err(_) => {
                        out.fill(f64::NAN);
                        return;
                    }
                }
            }
        };
        let ok = arm.restore(&self.base).is_ok() && {
            arm.set_state(s);
            let a = arm.clip_action(a);
            arm.run_period(&a, None).is_ok()
        };
        if ok {
            out.copy_from_slice(&arm.state());
        } else {
            out.fill(f64::NAN);
        }
        self.pool
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(arm);
    }

    fn delta(&self, s: &[f64], a: &[f64], out: &mut [f64]) {
        self.rollout(s, a, out);
        for (o, x) in out.iter_mut().zip(s) {
            *o -= x;
        }
    }

    fn memo_mut(&self) -> std::sync::MutexGuard<'_, Memo> {
        self.memo.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn key(s: &[f64], a: &[f64]) -> Vec<u64> {
        s.iter().chain(a).map(|x| x.to_bits()).collect()
    }

    /// The remembered state change at `key` into `mean` (and the Jacobian into `jac`, if asked
    /// for and known): whether there was one.
    fn recall(&self, key: &[u64], mean: &mut [f64], jac: Option<&mut [f64]>) -> bool {
        let memo = self.memo_mut();
        let hit = match (memo.get(key), jac) {
            (Some((m, _)), None) => {
                mean.copy_from_slice(m);
                true
            }
            (Some((m, Some(j))), Some(jac)) => {
                mean.copy_from_slice(m);
                jac.copy_from_slice(j);
                true
            }
            _ => false,
        };
        if hit {
            self.counts.hits.fetch_add(1, Ordering::Relaxed);
        }
        hit
    }

    fn remember(&self, key: Vec<u64>, mean: &[f64], jac: Option<&[f64]>) {
        let mut memo = self.memo_mut();
        if memo.len() >= MEMO_CAP {
            memo.clear();
        }
        memo.insert(key, (mean.to_vec(), jac.map(<[f64]>::to_vec)));
    }

    /// [`TrueModel::delta`] through the memo.
    fn delta_memo(&self, s: &[f64], a: &[f64], out: &mut [f64]) {
        let key = Self::key(s, a);
        if !self.recall(&key, out, None) {
            self.delta(s, a, out);
            self.remember(key, out, None);
        }
    }
}

impl Dynamics for TrueModel {
    fn state_dim(&self) -> usize {
        2 * self.n
    }
    fn action_dim(&self) -> usize {
        self.n
    }
    fn predict_mean(&self, s: &[f64], a: &[f64], mean: &mut [f64]) {
        self.delta_memo(s, a, mean);
    }
    fn predict_mean_action_jacobian(
        &self,
        s: &[f64],
        a: &[f64],
        mean: &mut [f64],
        jac: &mut [f64],
    ) {
        let key = Self::key(s, a);
        if self.recall(&key, mean, Some(jac)) {
            return;
        }
        let (ns, na) = (2 * self.n, self.n);
        // Column j: a one-sided difference, away from the bound a_j is closest to, so the
        // perturbed action is never clipped.
        let step = |j: usize| {
            let (lo, hi) = self.bounds[j];
            let h = FD_STEP_REL * (hi - lo).max(f64::MIN_POSITIVE);
            if a[j] + h <= hi {
                h
            } else {
                -h
            }
        };
        let perturbed = |j: usize| -> Vec<f64> {
            let mut ap = a.to_vec();
            ap[j] += step(j);
            let mut d = vec![0.0; ns];
            self.delta(s, &ap, &mut d);
            d
        };
        let at_a = || {
            let mut m = vec![0.0; ns];
            self.delta(s, a, &mut m);
            m
        };
        // The state change at `a` itself may be remembered (a mean asked for before).
        let mut known = vec![0.0; ns];
        let (base, cols): (Vec<f64>, Vec<Vec<f64>>) = if self.recall(&key, &mut known, None) {
            let cols = if self.parallel {
                (0..na).into_par_iter().map(perturbed).collect()
            } else {
                (0..na).map(perturbed).collect()
            };
            (known, cols)
        } else if self.parallel {
            rayon::join(at_a, || (0..na).into_par_iter().map(perturbed).collect())
        } else {
            (at_a(), (0..na).map(perturbed).collect())
        };
        mean.copy_from_slice(&base);
        for (j, c) in cols.iter().enumerate() {
            let h = step(j);
            for i in 0..ns {
                jac[i * na + j] = (c[i] - base[i]) / h;
            }
        }
        self.remember(key, mean, Some(jac));
    }
    fn predict_mean_var(&self, s: &[f64], a: &[f64], mean: &mut [f64], var: &mut [f64]) {
        self.delta_memo(s, a, mean);
        var.fill(0.0);
    }
    /// The simulator is deterministic: no variance, so the expected cost is the mean's.
    fn predict_mean_var_action_jacobian(
        &self,
        s: &[f64],
        a: &[f64],
        mean: &mut [f64],
        var: &mut [f64],
        jac: &mut [f64],
        var_jac: &mut [f64],
    ) {
        self.predict_mean_action_jacobian(s, a, mean, jac);
        var.fill(0.0);
        var_jac[..self.state_dim() * a.len()].fill(0.0);
    }
}
