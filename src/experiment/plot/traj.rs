//! `trajectory.csv` as the figures read it (columns named by
//! [`crate::experiment::study::columns`]).

use std::path::Path;

use super::style::*;
use crate::experiment::study::columns as col;
use crate::experiment::table::Csv;
use crate::experiment::{ExperimentError, Result};

pub(super) struct Traj {
    pub(super) time: Vec<f64>,
    pub(super) phase: Vec<String>,
    pub(super) joints: Vec<String>,
    pub(super) q: Vec<Vec<f64>>,
    pub(super) target: Vec<Vec<f64>>,
    pub(super) tau: Vec<Vec<f64>>,
    pub(super) csv: Csv,
}

impl Traj {
    pub(super) fn read(path: &Path) -> Result<Traj> {
        let csv = Csv::read(path)?;
        let bad = |m: &str| ExperimentError::Malformed {
            path: path.to_path_buf(),
            message: m.to_string(),
        };
        let time = csv.f64s(col::TIME).ok_or_else(|| bad("no `time` column"))?;
        let joints = csv.suffixes(&format!("{}.", col::Q));
        if joints.is_empty() {
            return Err(bad("no `q.<joint>` columns"));
        }
        let n = time.len();
        let per_joint = |p: &str, j: &str| {
            csv.f64s(&col::joint(p, j))
                .unwrap_or_else(|| vec![f64::NAN; n])
        };
        Ok(Traj {
            phase: csv
                .strings(col::PHASE)
                .unwrap_or_else(|| vec![String::new(); n]),
            q: joints.iter().map(|j| per_joint(col::Q, j)).collect(),
            target: joints.iter().map(|j| per_joint(col::TARGET, j)).collect(),
            tau: joints.iter().map(|j| per_joint(col::TAU, j)).collect(),
            time,
            joints,
            csv,
        })
    }

    /// Vertical offset between joints in the stacked position plot.
    pub(super) fn offset(&self) -> f64 {
        let mut w: f64 = 0.0;
        for (q, t) in self.q.iter().zip(&self.target) {
            let (lo, hi) = range(q.iter().chain(t.iter()));
            w = w.max(hi - lo);
        }
        if w > 0.0 {
            w * 1.1
        } else {
            1.0
        }
    }

    pub(super) fn position_lines(&self, offset: f64) -> Vec<Line> {
        let mut out = vec![];
        for (i, j) in self.joints.iter().enumerate() {
            let off = offset * i as f64;
            let label = if i == 0 {
                col::joint(col::Q, j)
            } else {
                format!(
                    "{} (+{})",
                    col::joint(col::Q, j),
                    crate::experiment::claims::fmt_value(off)
                )
            };
            out.push(Line {
                label,
                x: self.time.clone(),
                y: self.q[i].iter().map(|v| v + off).collect(),
                color: pick(i),
                dashed: false,
            });
            out.push(Line {
                label: if i == 0 {
                    "targets".into()
                } else {
                    String::new()
                },
                x: self.time.clone(),
                y: self.target[i].iter().map(|v| v + off).collect(),
                color: pick(i),
                dashed: true,
            });
        }
        out
    }

    pub(super) fn effort_lines(&self) -> Vec<Line> {
        self.joints
            .iter()
            .enumerate()
            .map(|(i, j)| Line {
                label: col::joint(col::TAU, j),
                x: self.time.clone(),
                y: self.tau[i].clone(),
                color: pick(i),
                dashed: false,
            })
            .collect()
    }

    pub(super) fn babble_spans(&self) -> Vec<(f64, f64)> {
        let m: Vec<bool> = self.phase.iter().map(|p| p == col::BABBLE).collect();
        spans(&self.time, &m)
    }
}
