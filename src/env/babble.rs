//! Motor babbling ([Paper] Algorithm 1, `MotorBabbling()`) and its samples.

use std::path::Path;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::arm::{Arm, PeriodOutcome};
use super::EnvError;
use super::{BabbleCenter, BabbleDraw, BabbleLookahead, BabbleRedraw};

/// `(S, A, dS)` records: `s[i]` the state `[q, qd]` before sample `i`, `a[i]` the action held
/// for one control period, `ds[i] = S_{t+1} - S_t`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Samples {
    /// Controlled joints, in state/action order.
    pub joint_names: Vec<String>,
    /// States before each action (`2n` values each).
    pub s: Vec<Vec<f64>>,
    /// Actions (`n` values each).
    pub a: Vec<Vec<f64>>,
    /// State changes over the control period (`2n` values each).
    pub ds: Vec<Vec<f64>>,
    /// Per sample and joint: the safety controller (velocity limit, soft limits) cut the effort
    /// during the period (not written to the CSV).
    pub limited: Vec<Vec<bool>>,
    /// Per joint, what the babble did ([`JointBabble`]; not written to the CSV).
    pub per_joint: Vec<JointBabble>,
}

impl Samples {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.s.len()
    }
    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.s.is_empty()
    }

    /// CSV column names: `q.<j>`, `qd.<j>`, `tau.<j>`, `dq.<j>`, `dqd.<j>`, each over the joints.
    pub fn header(&self) -> Vec<String> {
        ["q", "qd", "tau", "dq", "dqd"]
            .iter()
            .flat_map(|p| self.joint_names.iter().map(move |j| format!("{p}.{j}")))
            .collect()
    }

    /// One CSV row per sample: `S, A, dS` in the order of [`Samples::header`].
    pub fn rows(&self) -> impl Iterator<Item = Vec<f64>> + '_ {
        (0..self.len()).map(|i| {
            let mut r = Vec::with_capacity(self.s[i].len() + self.a[i].len() + self.ds[i].len());
            r.extend_from_slice(&self.s[i]);
            r.extend_from_slice(&self.a[i]);
            r.extend_from_slice(&self.ds[i]);
            r
        })
    }

    /// The samples as CSV text (numbers in Rust's shortest round-trip form, so reading them back
    /// gives the same bits).
    pub fn to_csv_string(&self) -> String {
        let mut out = self.header().join(",");
        out.push('\n');
        for r in self.rows() {
            let cells: Vec<String> = r.iter().map(|x| format!("{x:?}")).collect();
            out.push_str(&cells.join(","));
            out.push('\n');
        }
        out
    }

    /// Writes the CSV atomically (temporary file + rename).
    pub fn write_csv(&self, path: &Path) -> Result<(), EnvError> {
        crate::util::write_atomic_output(path, self.to_csv_string().as_bytes()).map_err(|e| {
            EnvError::Io {
                path: path.display().to_string(),
                reason: e.to_string(),
            }
        })
    }
}

/// The sensed-amplitude draw ([`BabbleDraw::Sensed`]): the factor on a joint's amplitude after a
/// sample in which it was cut. Halving reaches a hundredth of the bound (the usable range of a
/// motor geared far beyond its link) after 7 cut samples (0.5^7 = 1/128): about a third of the
/// paper's 20 samples spent finding the range, two thirds left to sample within it.
pub const SENSED_SHRINK: f64 = 0.5;

/// The sensed-amplitude draw's factor after a sample that was not cut: 2^(1/4), so four clean
/// samples undo one halving. The amplitude then hovers where about one sample in five is cut (the
/// multiplicative walk balances where `p ln 2 = (1 - p) ln 2 / 4`, `p = 1/5`): most samples show
/// the joint's response unsaturated, as the controller uses it near a target, while the model
/// still sees where the limits begin.
pub const SENSED_GROW: f64 = 1.189_207_115_002_721;

/// The sensed-amplitude draw's smallest amplitude, a fraction of the bound: 2^-9 = 1/512, nine
/// halvings, five times below the hundredth of the bound it must be able to find.
pub const SENSED_FLOOR: f64 = 1.0 / 512.0;

/// A joint whose babbling actions span less than this fraction of its action range counts as
/// not babbled (reported by [`Samples::unmoved`]): about half the span of 20 draws at the
/// sensed draw's floor amplitude ([`SENSED_FLOOR`]), which is the smallest any draw here means
/// to use.
pub const MIN_ACTION_SPREAD: f64 = 1e-3;

/// A joint that starts a sample inside its babbling margin must stay or move inward, within this
/// fraction of the margin: a tenth. At the end of its range (where some arms start a joint) the
/// other joints' motion and the soft joint limit move it a hair outward within the first physics
/// steps whatever its own draw, so without a slack every draw, the inward ones included, would
/// count as leaving its range.
pub const RANGE_START_SLACK: f64 = 0.1;

/// Per joint, what one babble did (for reports; not written to the CSV).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct JointBabble {
    /// The draw's amplitude after the last sample, as a fraction of the bound (the sensed draw's
    /// learned amplitude; the fixed fraction of the other draws, 1 for `uniform`).
    pub amplitude_end: f64,
    /// The action box babbling ended with: per side, the largest amplitude the draw used over
    /// the second half of the samples, applied to the bounds about the effort-free action.
    pub envelope: (f64, f64),
    /// `(max - min)` of the joint's actions over the samples / the width of its action bounds.
    pub spread: f64,
    /// Samples in which every redraw of this joint would have taken it out of its range, so it
    /// braked or let go.
    pub fallbacks: usize,
    /// Samples in which the safety controller cut the joint's effort.
    pub cut: usize,
    /// The babbling margin this joint kept inside its usable range (rad or m).
    pub margin: f64,
    /// The joint's usable range ([`super::JointInfo::usable_range`]).
    pub range: Option<(f64, f64)>,
}

/// The babbling margin of a joint with usable range `range`: `margin`, or a quarter of the range
/// where four margins do not fit in it (the joint then babbles in its middle half).
fn joint_margin(range: Option<(f64, f64)>, margin: f64) -> f64 {
    match range {
        Some((lo, hi)) => margin.min(0.25 * (hi - lo)),
        None => margin,
    }
}

/// Bisections of the stopping brake ([`Arm::stop_fractions`]): 10 halvings resolve the brake to
/// 1/1024 of the bound, below the sensed draw's floor amplitude ([`SENSED_FLOOR`]).
const STOP_BISECTIONS: usize = 10;

/// The braking ladder from the stopping brake `stop` (a fraction of the full brake): brake
/// magnitudes from `stop` growing by [`SENSED_GROW`] (2^(1/4)) up to the full brake, tried in that
/// order, so the brake used is within a fifth of the weakest that keeps the joint inside. A
/// constant brake held for a whole period that is stronger than needed stops a light joint early
/// and then drives it the other way to the velocity limit, so it swings from one end of its
/// range to the other and every later draw fails too; the weakest admissible brake ends the
/// period slower than it began whenever the joint has room to stop.
fn brake_ladder(stop: f64) -> Vec<f64> {
    let mut v = vec![stop.clamp(1.0 / 1024.0, 1.0)];
    while *v.last().expect("not empty") < 1.0 {
        let next = (SENSED_GROW * v.last().expect("not empty")).min(1.0);
        v.push(next);
    }
    v
}

/// The action of redraw stage `stage` of a joint whose draw is `center + u`: stages `0..=redraws`
/// are the redraws (`u` alternately opposite and halved, or `shrink_first`), then the brakes of `ladder`
/// (fractions of the full brake `brake`), then no effort (`zero`).
fn stage_action(
    stage: usize,
    (center, u): (f64, f64),
    (brake, ladder): (f64, &[f64]),
    zero: f64,
    redraws: usize,
    order: BabbleRedraw,
) -> f64 {
    if stage <= redraws {
        let (sign, halvings) = redraw_step(stage, redraws, order);
        return center + sign * 0.5f64.powi(halvings as i32) * u;
    }
    match ladder.get(stage - redraws - 1) {
        Some(f) => f * brake,
        None => zero,
    }
}

/// The sign and halvings of redraw `attempt` (0 = the draw itself).
fn redraw_step(attempt: usize, redraws: usize, order: BabbleRedraw) -> (f64, usize) {
    match order {
        BabbleRedraw::ShrinkFirst => {
            // u, u/2, u/4, ... then -u, -u/2, ...
            let half = redraws.div_ceil(2) + 1;
            if attempt < half {
                (1.0, attempt)
            } else {
                (-1.0, attempt - half)
            }
        }
        BabbleRedraw::Alternate => (if attempt % 2 == 1 { -1.0 } else { 1.0 }, attempt / 2),
    }
}

impl Samples {
    /// The joints babbling did not move, each with the reason: a joint whose actions span less
    /// than [`MIN_ACTION_SPREAD`] of its action range. Empty when every joint was babbled.
    pub fn unmoved(&self) -> Vec<(String, String)> {
        let n = self.len();
        self.joint_names
            .iter()
            .zip(&self.per_joint)
            .filter(|(_, b)| b.spread < MIN_ACTION_SPREAD)
            .map(|(name, b)| {
                let why = if 2 * b.fallbacks >= n {
                    let range = b
                        .range
                        .map(|(lo, hi)| format!(" [{lo}, {hi}]"))
                        .unwrap_or_default();
                    format!(
                        "in {} of {n} samples every draw would have taken it out of its usable range{range} less the {} babbling margin within one control period, so it braked or let go; give it a wider range, a shorter control period or a smaller `arm.env.babble_range_margin_rad`",
                        b.fallbacks, b.margin
                    )
                } else if b.amplitude_end <= 2.0 * SENSED_FLOOR {
                    format!(
                        "the safety controller cut {} of its {n} samples, so the sensed amplitude shrank to {:.2e} of its bound; check its velocity limit and safety controller (`arm.env.velocity_limit_rad_s`, `arm.env.safety`)",
                        b.cut, b.amplitude_end
                    )
                } else {
                    format!(
                        "its actions span {:.2e} of its action range (the draw's amplitude {:.2e} of the bound)",
                        b.spread, b.amplitude_end
                    )
                };
                (name.clone(), why)
            })
            .collect()
    }
}

impl Arm {
    /// Look-ahead of babbling: from the current state, can one period of full effort against each
    /// joint's motion stop the arm without leaving `watch`? Returns the joints that would leave
    /// (the state is restored afterwards). Without it, a long control period can end with a joint
    /// racing toward a limit that no action of the next period can avoid.
    fn cannot_stop_inside(
        &mut self,
        watch: &[Option<(f64, f64)>],
        bounds: &[(f64, f64)],
    ) -> Result<Vec<usize>, EnvError> {
        let nj = self.n_joints();
        let s = self.state();
        let brake = brake_action(bounds, &s[nj..]);
        let mid = self.save();
        let brake = self.clip_action(&brake);
        let left = match self.run_period(&brake, Some(watch))? {
            PeriodOutcome::Done => Vec::new(),
            PeriodOutcome::LeftRange(j) => j,
        };
        self.restore(&mid)?;
        Ok(left)
    }

    /// The `rest` look-ahead ([`BabbleLookahead::Rest`]): from the current state, per moving
    /// watched joint, the weakest rung of its braking ladder (from the stopping brake up) that
    /// keeps it inside `watch` for one period, all such joints braking together. Returns the
    /// joints that no rung keeps inside, or whose rung the safety controller cuts (the state is
    /// restored afterwards).
    fn cannot_come_to_rest(
        &mut self,
        watch: &[Option<(f64, f64)>],
        bounds: &[(f64, f64)],
    ) -> Result<Vec<usize>, EnvError> {
        let nj = self.n_joints();
        let s = self.state();
        let brake = brake_action(bounds, &s[nj..]);
        let moving: Vec<usize> = (0..nj)
            .filter(|&j| brake[j] != 0.0 && watch[j].is_some())
            .collect();
        if moving.is_empty() {
            return Ok(Vec::new());
        }
        let mid = self.save();
        let zero = self.clip_action(&vec![0.0; nj]);
        let stops = self.stop_fractions(&mid, &zero, &moving, &brake)?;
        let ladders: Vec<Vec<f64>> = stops.iter().map(|&f| brake_ladder(f)).collect();
        let mut rung = vec![0usize; moving.len()];
        let mut watch = watch.to_vec();
        let mut failing = Vec::new();
        loop {
            let mut a = zero.clone();
            for (k, &j) in moving.iter().enumerate() {
                if !failing.contains(&j) {
                    a[j] = ladders[k][rung[k]] * brake[j];
                }
            }
            let a = self.clip_action(&a);
            self.restore(&mid)?;
            match self.run_period(&a, Some(&watch))? {
                PeriodOutcome::Done => {
                    let cut = self.last_limited().to_vec();
                    failing.extend(moving.iter().filter(|&&j| cut[j]));
                    break;
                }
                PeriodOutcome::LeftRange(left) => {
                    for j in left {
                        match moving.iter().position(|&m| m == j) {
                            Some(k) if rung[k] + 1 < ladders[k].len() => rung[k] += 1,
                            _ => {
                                failing.push(j);
                                watch[j] = None;
                            }
                        }
                    }
                }
            }
        }
        self.restore(&mid)?;
        failing.sort_unstable();
        failing.dedup();
        Ok(failing)
    }

    /// For each joint of `joints`, the fraction of its full brake (`brake`) that brings it nearest
    /// to rest at the end of one period from the saved state, the other joints acting as in
    /// `base`: found together by bisection on the sign of each joint's final velocity
    /// ([`STOP_BISECTIONS`] trial periods, unwatched; the state is restored afterwards). Sensed
    /// only: it needs no model of the joint.
    fn stop_fractions(
        &mut self,
        saved: &super::arm::Snapshot,
        base: &[f64],
        joints: &[usize],
        brake: &[f64],
    ) -> Result<Vec<f64>, EnvError> {
        let nj = self.n_joints();
        let qd0: Vec<f64> = self.state()[nj..].to_vec();
        let mut lo = vec![0.0f64; joints.len()];
        let mut hi = vec![1.0f64; joints.len()];
        for _ in 0..STOP_BISECTIONS {
            let mut a = base.to_vec();
            for (k, &j) in joints.iter().enumerate() {
                a[j] = 0.5 * (lo[k] + hi[k]) * brake[j];
            }
            let a = self.clip_action(&a);
            self.restore(saved)?;
            self.run_period(&a, None)?;
            let s1 = self.state();
            for (k, &j) in joints.iter().enumerate() {
                let f = 0.5 * (lo[k] + hi[k]);
                // Still moving the way it started: more brake.
                if s1[nj + j] * qd0[j] > 0.0 {
                    lo[k] = f;
                } else {
                    hi[k] = f;
                }
            }
        }
        self.restore(saved)?;
        Ok(hi)
    }

    /// Per joint, the fractions `(below, above)` of the action bounds about the effort-free action
    /// that the usable effort ([`Arm::usable_effort`]) covers.
    fn usable_fractions(&self) -> Result<Vec<(f64, f64)>, EnvError> {
        let usable = self.usable_effort()?;
        Ok(self
            .joints()
            .iter()
            .zip(usable)
            .map(|(j, e)| {
                let (lo, hi) = j.action_bounds;
                let c = 0.0f64.clamp(lo, hi);
                let a = e / j.effort_per_ctrl.abs();
                let side = |w: f64| if w > 0.0 { (a / w).min(1.0) } else { 1.0 };
                (side(c - lo), side(hi - c))
            })
            .collect())
    }

    /// Motor babbling from the current state: `n` control periods of seeded random actions,
    /// recorded as `(S, A, dS)`. Each joint's action is drawn by `babble_draw` ([`BabbleDraw`]:
    /// by default within an amplitude the joint learns from the safety controller's cuts). If a
    /// draw would take a ranged joint closer than its babbling margin to a limit of its usable
    /// range ([`super::JointInfo::usable_range`]: the soft limits where the joint has them; checked
    /// at every physics substep), or leave it unable to stop inside within the next period, the
    /// state is restored and the joints that would leave are redrawn, each on its own (the others
    /// keep their draws): alternately opposite and halved in size, up to `babble_max_redraws`
    /// times; then a braking action (full effort against the joint's velocity), then no effort,
    /// each watched, and as a last resort no effort with the model's joint limits holding the
    /// joint. A joint that starts a period inside the margin only has to stay where it is or move
    /// inward. Same seed and state, same samples, bit for bit.
    pub fn babble(&mut self, n: usize, seed: u64) -> Result<Samples, EnvError> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let nj = self.n_joints();
        let bounds = self.action_bounds();
        let cfg = self.config().clone();
        let redraws = cfg.babble_max_redraws;
        let margins: Vec<f64> = self
            .joints()
            .iter()
            .map(|j| joint_margin(j.usable_range, cfg.babble_range_margin_rad))
            .collect();
        let fixed: Vec<(f64, f64)> = match cfg.babble_draw {
            BabbleDraw::UsableEffort => self.usable_fractions()?,
            _ => vec![(1.0, 1.0); nj],
        };
        let sensed = cfg.babble_draw == BabbleDraw::Sensed;
        let vmax = cfg.velocity_limit_rad_s;
        let mut amp = vec![1.0f64; nj];
        let mut used: Vec<Vec<(f64, f64)>> = Vec::with_capacity(n);
        let mut out = Samples {
            joint_names: self.joint_names(),
            ..Samples::default()
        };
        let mut fallbacks = vec![0usize; nj];
        for k in 0..n {
            self.report_work(crate::util::work::Work::Babble {
                sample: k + 1,
                total: n,
            });
            let s0 = self.state();
            let full_watch: Vec<Option<(f64, f64)>> = self
                .joints()
                .iter()
                .zip(&margins)
                .enumerate()
                .map(|(i, (j, &m))| {
                    j.usable_range.map(|(lo, hi)| {
                        let (q, slack) = (s0[i], RANGE_START_SLACK * m);
                        ((lo + m).min(q - slack), (hi - m).max(q + slack))
                    })
                })
                .collect();
            let saved = self.save();
            let scale: Vec<(f64, f64)> = if sensed {
                amp.iter().map(|&a| (a, a)).collect()
            } else {
                fixed.clone()
            };
            // One uniform number per joint per sample (fixed RNG use), mapped by `babble_draw`.
            let u: Vec<f64> = bounds
                .iter()
                .zip(&scale)
                .map(|(&(lo, hi), &sc)| {
                    cfg.babble_draw
                        .action(rng.gen::<f64>(), lo, hi, cfg.babble_min_fraction, sc)
                })
                .collect();
            let brake = brake_action(&bounds, &s0[nj..]);
            // Per joint, the braking ladder (found when the joint first falls back) and the last
            // stage: no effort, unwatched.
            let mut ladders: Vec<Vec<f64>> = vec![Vec::new(); nj];
            let mut last = vec![usize::MAX; nj];
            let zero = self.clip_action(&vec![0.0; nj]);
            let mut center = vec![0.0; nj];
            if cfg.babble_center == BabbleCenter::Stop {
                let moving: Vec<usize> = (0..nj).filter(|&j| brake[j] != 0.0).collect();
                if !moving.is_empty() {
                    let stops = self.stop_fractions(&saved, &zero, &moving, &brake)?;
                    for (&j, f) in moving.iter().zip(stops) {
                        center[j] = f * brake[j];
                        ladders[j] = brake_ladder(f);
                        last[j] = redraws + ladders[j].len() + 2;
                    }
                }
            }
            let mut stage = vec![0usize; nj];
            let a = loop {
                let entering: Vec<usize> = (0..nj)
                    .filter(|&j| stage[j] == redraws + 1 && ladders[j].is_empty())
                    .collect();
                if !entering.is_empty() {
                    let base: Vec<f64> = (0..nj)
                        .map(|j| {
                            let b = (brake[j], ladders[j].as_slice());
                            let d = (center[j], u[j]);
                            stage_action(stage[j], d, b, zero[j], redraws, cfg.babble_redraw)
                        })
                        .collect();
                    let stops = self.stop_fractions(&saved, &base, &entering, &brake)?;
                    for (&j, f) in entering.iter().zip(stops) {
                        ladders[j] = brake_ladder(f);
                        last[j] = redraws + ladders[j].len() + 2;
                    }
                }
                let a: Vec<f64> = (0..nj)
                    .map(|j| {
                        let brake = (brake[j], ladders[j].as_slice());
                        let d = (center[j], u[j]);
                        stage_action(stage[j], d, brake, zero[j], redraws, cfg.babble_redraw)
                    })
                    .collect();
                let a = self.clip_action(&a);
                let watch: Vec<Option<(f64, f64)>> = (0..nj)
                    .map(|j| {
                        if stage[j] >= last[j] {
                            None
                        } else {
                            full_watch[j]
                        }
                    })
                    .collect();
                let left = match self.run_period(&a, Some(&watch))? {
                    PeriodOutcome::Done => match cfg.babble_lookahead {
                        BabbleLookahead::Stop => self.cannot_stop_inside(&watch, &bounds)?,
                        BabbleLookahead::Rest => self.cannot_come_to_rest(&watch, &bounds)?,
                    },
                    PeriodOutcome::LeftRange(j) => j,
                };
                if left.is_empty() {
                    break a;
                }
                self.restore(&saved)?;
                let mut progressed = false;
                for j in left {
                    if stage[j] < last[j] {
                        stage[j] += 1;
                        progressed = true;
                    }
                }
                if !progressed {
                    // Unreachable: only watched joints (stage < last) are reported.
                    self.run_period(&a, None)?;
                    break a;
                }
            };
            let s1 = self.state();
            let limited = self.last_limited().to_vec();
            for j in 0..nj {
                let fell_back = stage[j] > redraws;
                let shrunk = fell_back || redraw_step(stage[j], redraws, cfg.babble_redraw).1 > 0;
                fallbacks[j] += usize::from(fell_back);
                if sensed {
                    let at_limit = vmax.is_some_and(|v| s1[nj + j].abs() >= v);
                    amp[j] = if limited[j] || shrunk || at_limit {
                        (amp[j] * SENSED_SHRINK).max(SENSED_FLOOR)
                    } else {
                        (amp[j] * SENSED_GROW).min(1.0)
                    };
                }
            }
            used.push(scale);
            out.limited.push(limited);
            out.ds
                .push(s1.iter().zip(&s0).map(|(x, y)| x - y).collect());
            out.s.push(s0);
            out.a.push(a);
        }
        out.per_joint = (0..nj)
            .map(|j| {
                let (lo, hi) = bounds[j];
                let c = 0.0f64.clamp(lo, hi);
                let (amin, amax) = out
                    .a
                    .iter()
                    .map(|a| a[j])
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(m, x), v| {
                        (m.min(v), x.max(v))
                    });
                let tail = &used[n / 2..];
                let below = tail.iter().map(|s| s[j].0).fold(0.0, f64::max);
                let above = tail.iter().map(|s| s[j].1).fold(0.0, f64::max);
                JointBabble {
                    amplitude_end: if sensed {
                        amp[j]
                    } else {
                        fixed[j].0.max(fixed[j].1)
                    },
                    envelope: (c + below * (lo - c), c + above * (hi - c)),
                    spread: if n == 0 {
                        0.0
                    } else {
                        (amax - amin) / (hi - lo)
                    },
                    fallbacks: fallbacks[j],
                    cut: out.limited.iter().filter(|l| l[j]).count(),
                    margin: margins[j],
                    range: self.joints()[j].usable_range,
                }
            })
            .collect();
        Ok(out)
    }
}

/// Full effort against each joint's motion (zero for a joint at rest), within the bounds.
fn brake_action(bounds: &[(f64, f64)], qd: &[f64]) -> Vec<f64> {
    bounds
        .iter()
        .zip(qd)
        .map(|(&(lo, hi), &v)| {
            if v > 0.0 {
                lo.min(0.0)
            } else if v < 0.0 {
                hi.max(0.0)
            } else {
                0.0
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_names_columns_by_joint() {
        let s = Samples {
            joint_names: vec!["a".into(), "b".into()],
            ..Samples::default()
        };
        assert_eq!(
            s.header(),
            ["q.a", "q.b", "qd.a", "qd.b", "tau.a", "tau.b", "dq.a", "dq.b", "dqd.a", "dqd.b"]
        );
    }

    #[test]
    fn csv_round_trips_floats() {
        let s = Samples {
            joint_names: vec!["j".into()],
            s: vec![vec![0.1, -1e-300]],
            a: vec![vec![1.0 / 3.0]],
            ds: vec![vec![2.5, f64::MIN_POSITIVE]],
            limited: vec![vec![false]],
            per_joint: Vec::new(),
        };
        let text = s.to_csv_string();
        let line = text.lines().nth(1).unwrap();
        let back: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        assert_eq!(back, vec![0.1, -1e-300, 1.0 / 3.0, 2.5, f64::MIN_POSITIVE]);
    }
}
