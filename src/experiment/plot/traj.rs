//! `trajectory.csv` as the figures read it (columns named by
//! [`crate::experiment::study::columns`]).

use std::path::Path;

use super::style::*;
use super::units::RunInfo;
use crate::experiment::study::columns as col;
use crate::experiment::table::Csv;
use crate::experiment::{ExperimentError, Result};
use plotters::prelude::*;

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

    /// Whether joint `i`'s position panel carries the legend: the first joint, and the first of
    /// another kind (its tolerance band has another unit).
    pub(super) fn legend_at(&self, i: usize, info: &RunInfo) -> bool {
        i == 0 || info.tolerance(&self.joints[i]).1 != info.tolerance(&self.joints[i - 1]).1
    }

    /// Joint `i`'s position panel: `q` solid, its target dashed, the reaching tolerance of its
    /// kind as a band around the target, and a mark where the joint settled on each target.
    pub(super) fn position_panel(&self, i: usize, info: &RunInfo, legend: bool) -> Panel {
        let j = &self.joints[i];
        let (tol, unit) = info.tolerance(j);
        let mut p = Panel {
            title: j.clone(),
            ylabel: format!("q [{}]", info.position_unit([j])),
            lines: vec![
                Line {
                    label: "q".into(),
                    x: self.time.clone(),
                    y: self.q[i].clone(),
                    color: pick(0),
                    dashed: false,
                },
                Line {
                    label: "target".into(),
                    x: self.time.clone(),
                    y: self.target[i].clone(),
                    color: BLACK,
                    dashed: true,
                },
            ],
            legend,
            ..Panel::default()
        };
        p.bands.push(Band {
            label: format!(
                "target ± {} {unit}",
                crate::experiment::claims::fmt_value(tol)
            ),
            x: self.time.clone(),
            lo: self.target[i].iter().map(|t| t - tol).collect(),
            hi: self.target[i].iter().map(|t| t + tol).collect(),
            color: RGBColor(60, 170, 60).mix(0.25),
        });
        p.marks.push(Marks {
            label: "settled".into(),
            at: self.settled(i, tol),
            color: RGBColor(200, 30, 30),
        });
        p
    }

    /// Joint `i`'s effort panel, on its own scale (a wrist's torques are a fraction of a
    /// shoulder's).
    pub(super) fn effort_panel(&self, i: usize, info: &RunInfo) -> Panel {
        let j = &self.joints[i];
        Panel {
            title: format!("{j}: effort"),
            ylabel: format!("tau [{}]", info.effort_unit([j])),
            lines: vec![Line {
                label: String::new(),
                x: self.time.clone(),
                y: self.tau[i].clone(),
                color: pick(1),
                dashed: false,
            }],
            ..Panel::default()
        }
    }

    /// Where joint `i` settled: per stretch of rows with one target (outside babbling), the
    /// first row from which it stays within `tol` of the target to the stretch's end.
    pub(super) fn settled(&self, i: usize, tol: f64) -> Vec<(f64, f64)> {
        let (q, target) = (&self.q[i], &self.target[i]);
        let n = q.len().min(target.len()).min(self.time.len());
        let mut out = vec![];
        let mut start = 0;
        while start < n {
            let mut end = start + 1;
            while end < n
                && target[end].to_bits() == target[start].to_bits()
                && self.phase[end] == self.phase[start]
            {
                end += 1;
            }
            if self.phase[start] != col::BABBLE && target[start].is_finite() {
                let within = |k: usize| (q[k] - target[k]).abs() <= tol;
                if let Some(k) = (start..end).rev().take_while(|&k| within(k)).last() {
                    out.push((self.time[k], q[k]));
                }
            }
            start = end;
        }
        out
    }

    pub(super) fn babble_spans(&self) -> Vec<(f64, f64)> {
        let m: Vec<bool> = self.phase.iter().map(|p| p == col::BABBLE).collect();
        spans(&self.time, &m)
    }
}

/// Draws one row per joint of `t`: its position panel, then (with `efforts`) its effort panel
/// beside it; babbling or `shade` spans shaded in every panel. The legend is on the first row.
pub(super) fn draw_joint_rows<DB: DrawingBackend<ErrorType: 'static>>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    t: &Traj,
    info: &RunInfo,
    shade: &[(f64, f64)],
    shade_color: RGBAColor,
) -> R {
    let n = t.joints.len().max(1);
    let cells = area.split_evenly((n, 2));
    for i in 0..t.joints.len() {
        let last = i + 1 == t.joints.len();
        let xlabel = if last { "time [s]" } else { "" };
        for (c, mut p) in [
            t.position_panel(i, info, t.legend_at(i, info)),
            t.effort_panel(i, info),
        ]
        .into_iter()
        .enumerate()
        {
            p.xlabel = xlabel.into();
            p.shade = shade.to_vec();
            p.shade_color = shade_color;
            draw_panel(&cells[2 * i + c], &p)?;
        }
    }
    Ok(())
}
