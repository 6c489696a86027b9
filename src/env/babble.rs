//! Motor babbling ([Paper] Algorithm 1, `MotorBabbling()`) and its samples.

use std::path::Path;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::arm::{Arm, PeriodOutcome};
use super::BabbleRedraw;
use super::EnvError;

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
        crate::util::write_atomic(path, self.to_csv_string().as_bytes()).map_err(|e| EnvError::Io {
            path: path.display().to_string(),
            reason: e.to_string(),
        })
    }
}

impl Arm {
    /// Motor babbling from the current state: `n` control periods of seeded random actions,
    /// recorded as `(S, A, dS)`. Each action is drawn uniformly within the action bounds; if it
    /// would take a ranged joint closer than `babble_range_margin_rad` to a limit of its usable
    /// range ([`super::JointInfo::usable_range`]: the soft limits where the joint has them; checked at every
    /// physics substep), the state is restored and the action redrawn, alternately opposite and
    /// halved in size, up to `babble_max_redraws` times; then a braking action (full effort against
    /// each joint's velocity), then no effort, each watched, and as a last resort no effort with
    /// the model's joint limits holding the joint. A joint that starts a period inside the margin only has to
    /// stay where it is or move inward. Same seed and state, same samples, bit for bit.
    /// Look-ahead of babbling: from the current state, can one period of full effort against each
    /// joint's motion stop the arm without leaving `watch`? (The state is restored afterwards.)
    /// Without it, a long control period can end with a joint racing toward a limit that no
    /// action of the next period can avoid.
    fn can_stop_inside(
        &mut self,
        watch: &[Option<(f64, f64)>],
        bounds: &[(f64, f64)],
    ) -> Result<bool, EnvError> {
        let nj = self.n_joints();
        let s = self.state();
        let brake = brake_action(bounds, &s[nj..]);
        let mid = self.save();
        let brake = self.clip_action(&brake);
        let ok = matches!(self.run_period(&brake, Some(watch))?, PeriodOutcome::Done);
        self.restore(&mid)?;
        Ok(ok)
    }

    pub fn babble(&mut self, n: usize, seed: u64) -> Result<Samples, EnvError> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let nj = self.n_joints();
        let bounds = self.action_bounds();
        let margin = self.config().babble_range_margin_rad;
        let redraws = self.config().babble_max_redraws;
        let mut out = Samples {
            joint_names: self.joint_names(),
            ..Samples::default()
        };
        for _ in 0..n {
            let s0 = self.state();
            let watch: Vec<Option<(f64, f64)>> = self
                .joints()
                .iter()
                .enumerate()
                .map(|(i, j)| {
                    j.usable_range.map(|(lo, hi)| {
                        let q = s0[i];
                        ((lo + margin).min(q), (hi - margin).max(q))
                    })
                })
                .collect();
            let saved = self.save();
            // One uniform number per joint per sample (fixed RNG use), mapped by `babble_draw`.
            let (draw, frac) = (self.config().babble_draw, self.config().babble_min_fraction);
            let u: Vec<f64> = bounds
                .iter()
                .map(|&(lo, hi)| draw.action(rng.gen::<f64>(), lo, hi, frac))
                .collect();
            let mut accepted = None;
            let shrink_first = self.config().babble_redraw == BabbleRedraw::ShrinkFirst;
            for attempt in 0..=redraws {
                let (sign, halvings) = if shrink_first {
                    // u, u/2, u/4, ... then -u, -u/2, ...
                    let half = redraws.div_ceil(2) + 1;
                    if attempt < half {
                        (1.0, attempt)
                    } else {
                        (-1.0, attempt - half)
                    }
                } else {
                    (if attempt % 2 == 1 { -1.0 } else { 1.0 }, attempt / 2)
                };
                let scale = 0.5f64.powi(halvings as i32);
                let a: Vec<f64> = u.iter().map(|x| sign * scale * x).collect();
                let a = self.clip_action(&a);
                match self.run_period(&a, Some(&watch))? {
                    PeriodOutcome::Done if self.can_stop_inside(&watch, &bounds)? => {
                        accepted = Some(a);
                        break;
                    }
                    _ => self.restore(&saved)?,
                }
            }
            let a = match accepted {
                Some(a) => a,
                None => {
                    // Fallbacks, each watched: full effort against each joint's motion, then no
                    // effort (damping stops the joint); if both would leave the margin, no
                    // effort unwatched (the model's joint limits hold the joint).
                    let qd = &s0[nj..];
                    let brake = brake_action(&bounds, qd);
                    let zero = self.clip_action(&vec![0.0; nj]);
                    let mut chosen = None;
                    for a in [self.clip_action(&brake), zero.clone()] {
                        match self.run_period(&a, Some(&watch))? {
                            PeriodOutcome::Done => {
                                chosen = Some(a);
                                break;
                            }
                            PeriodOutcome::LeftRange => self.restore(&saved)?,
                        }
                    }
                    match chosen {
                        Some(a) => a,
                        None => {
                            self.run_period(&zero, None)?;
                            zero
                        }
                    }
                }
            };
            let s1 = self.state();
            out.limited.push(self.last_limited().to_vec());
            out.ds
                .push(s1.iter().zip(&s0).map(|(x, y)| x - y).collect());
            out.s.push(s0);
            out.a.push(a);
        }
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
        };
        let text = s.to_csv_string();
        let line = text.lines().nth(1).unwrap();
        let back: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        assert_eq!(back, vec![0.1, -1e-300, 1.0 / 3.0, 2.5, f64::MIN_POSITIVE]);
    }
}
