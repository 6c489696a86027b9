//! Fig. 5: the relevance weights over iterations (`ard.csv`): the paper's iterations 0, 1, 10
//! and 20, and the run's last, whose weights claim C5a judges. Each panel's caption counts the
//! outputs governed by their own joint under C5a's rule
//! ([`crate::model::relevance::own_joint_dominates`], applied to the same weights), and the own
//! velocity and torque cells of every output are outlined.

use std::collections::BTreeMap;
use std::path::Path;

use crate::experiment::table::Csv;
use crate::experiment::{ExperimentError, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::style::*;
use crate::model::relevance::{own_joint_dominates, split_name};

pub(super) struct Fig5 {
    pub(super) iterations: Vec<i64>,
    pub(super) outputs: Vec<String>,
    pub(super) inputs: Vec<String>,
    // (iteration, output index, input index) -> weight
    pub(super) w: BTreeMap<(i64, usize, usize), f64>,
    /// The last iteration in the file (the loop's end, C5a's).
    pub(super) last: Option<i64>,
    /// Per shown iteration: outputs governed by their own joint (C5a's rule), outputs judged.
    pub(super) governed: BTreeMap<i64, (usize, usize)>,
}

impl Fig5 {
    /// The weights of output `o` at iteration `it`, in input order (0 where the file has none).
    fn weights(&self, it: i64, o: usize) -> Vec<f64> {
        (0..self.inputs.len())
            .map(|i| self.w.get(&(it, o, i)).copied().unwrap_or(0.0))
            .collect()
    }

    fn count_governed(&mut self) {
        for &it in &self.iterations {
            let judged: Vec<bool> = (0..self.outputs.len())
                .filter_map(|o| {
                    own_joint_dominates(&self.weights(it, o), &self.inputs, &self.outputs[o])
                })
                .collect();
            let k = judged.iter().filter(|g| **g).count();
            self.governed.insert(it, (k, judged.len()));
        }
    }

    /// The input indices of output `o`'s own joint velocity and torque.
    fn own_cells(&self, o: usize) -> Vec<usize> {
        let Some((_, joint)) = split_name(&self.outputs[o]) else {
            return vec![];
        };
        (0..self.inputs.len())
            .filter(|&i| {
                split_name(&self.inputs[i])
                    .is_some_and(|(k, j)| j == joint && matches!(k, "qd" | "tau"))
            })
            .collect()
    }
}
impl Figure for Fig5 {
    fn size(&self) -> (u32, u32) {
        let rows = self.iterations.len().div_ceil(2).max(1) as u32;
        (1600, 100 + 600 * rows)
    }
    fn draw<DB: DrawingBackend<ErrorType: 'static>>(&self, root: &DrawingArea<DB, Shift>) -> R {
        let root = root
            .titled(
                "Fig. 5: normalised ARD weights, output (rows) x input (columns); orange outline: the output's own qd and tau",
                (FONT, 22),
            )
            .s()?;
        let (main, bar) = root.split_horizontally(1440);
        let cols = if self.iterations.len() > 1 { 2 } else { 1 };
        let rows = self.iterations.len().div_ceil(cols).max(1);
        let areas = main.split_evenly((rows, cols));
        let (ni, no) = (self.inputs.len(), self.outputs.len());
        for (area, &it) in areas.iter().zip(&self.iterations) {
            let inputs = &self.inputs;
            let outputs = &self.outputs;
            let yfmt = |v: &SegmentValue<usize>| match v {
                SegmentValue::CenterOf(i) => outputs.get(*i).cloned().unwrap_or_default(),
                _ => String::new(),
            };
            let longest =
                |v: &[String]| v.iter().map(|s| s.chars().count()).max().unwrap_or(1) as u32;
            let mut caption = format!("iteration {it}");
            if self.last == Some(it) {
                caption.push_str(" (end, C5a)");
            }
            if let Some(&(k, total)) = self.governed.get(&it) {
                if total > 0 {
                    caption.push_str(&format!(": {k} of {total} outputs governed by own qd, tau"));
                }
            }
            let mut chart = ChartBuilder::on(area)
                .caption(caption, (FONT, 19))
                .margin(6)
                .x_label_area_size((longest(inputs) * 9 + 12).min(260))
                .y_label_area_size((longest(outputs) * 9 + 12).min(260))
                .build_cartesian_2d(
                    // A usize range a..b has b - a + 1 segments.
                    (0..ni.max(1) - 1).into_segmented(),
                    (0..no.max(1) - 1).into_segmented(),
                )
                .s()?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_labels(ni)
                .y_labels(no)
                .x_label_formatter(&|_| String::new())
                .y_label_formatter(&yfmt)
                .y_label_style((FONT, 14))
                .draw()
                .s()?;
            chart
                .draw_series(self.w.iter().filter(|((i, _, _), _)| *i == it).map(
                    |(&(_, o, i), &w)| {
                        Rectangle::new(
                            [
                                (SegmentValue::Exact(i), SegmentValue::Exact(o)),
                                (SegmentValue::Exact(i + 1), SegmentValue::Exact(o + 1)),
                            ],
                            blues(w).filled(),
                        )
                    },
                ))
                .s()?;
            // Own velocity and torque of each output, outlined.
            chart
                .draw_series((0..no).flat_map(|o| {
                    self.own_cells(o).into_iter().map(move |i| {
                        Rectangle::new(
                            [
                                (SegmentValue::Exact(i), SegmentValue::Exact(o)),
                                (SegmentValue::Exact(i + 1), SegmentValue::Exact(o + 1)),
                            ],
                            RGBColor(230, 120, 0).stroke_width(2),
                        )
                    })
                }))
                .s()?;
            // Input names below the x axis, rotated and anchored at the axis (plotters centres
            // rotated mesh labels on the tick, which would run them into the heat map).
            let (bx, by) = area.get_base_pixel();
            let style = TextStyle::from((FONT, 14).into_font())
                .transform(FontTransform::Rotate90)
                .pos(Pos::new(HPos::Left, VPos::Center));
            for (i, name) in inputs.iter().enumerate() {
                let (px, py) =
                    chart.backend_coord(&(SegmentValue::CenterOf(i), SegmentValue::Exact(0)));
                area.draw(&Text::new(
                    name.clone(),
                    (px - bx, py - by + 6),
                    style.clone(),
                ))
                .s()?;
            }
        }
        draw_colorbar(&bar, 0.0, 1.0, "normalised weight", blues)
    }
}

pub(super) fn read(dir: &Path) -> Result<Option<Fig5>> {
    let p = dir.join("ard.csv");
    if !p.is_file() {
        return Ok(None);
    }
    let c = Csv::read(&p)?;
    let bad = |m: &str| ExperimentError::Malformed {
        path: p.clone(),
        message: m.into(),
    };
    let it = c
        .f64s("iteration")
        .ok_or_else(|| bad("no `iteration` column"))?;
    let out = c
        .strings("output")
        .ok_or_else(|| bad("no `output` column"))?;
    let inp = c.strings("input").ok_or_else(|| bad("no `input` column"))?;
    let w = c.f64s("weight").ok_or_else(|| bad("no `weight` column"))?;
    let mut outputs: Vec<String> = vec![];
    let mut inputs: Vec<String> = vec![];
    for o in &out {
        if !outputs.contains(o) {
            outputs.push(o.clone());
        }
    }
    for i in &inp {
        if !inputs.contains(i) {
            inputs.push(i.clone());
        }
    }
    let mut all: Vec<i64> = it
        .iter()
        .filter(|x| x.is_finite())
        .map(|x| *x as i64)
        .collect();
    all.sort_unstable();
    all.dedup();
    let last = all.last().copied();
    let wanted: Vec<i64> = [0, 1, 10, 20]
        .into_iter()
        .filter(|i| all.contains(i))
        .collect();
    let mut iterations: Vec<i64> = if wanted.is_empty() {
        all.into_iter().take(4).collect()
    } else {
        wanted
    };
    if let Some(l) = last {
        if !iterations.contains(&l) {
            iterations.push(l);
        }
    }
    let mut map = BTreeMap::new();
    for k in 0..it.len() {
        if !it[k].is_finite() {
            continue;
        }
        let (Some(o), Some(i)) = (
            outputs.iter().position(|x| *x == out[k]),
            inputs.iter().position(|x| *x == inp[k]),
        ) else {
            continue;
        };
        map.insert((it[k] as i64, o, i), w[k]);
    }
    let mut f = Fig5 {
        iterations,
        outputs,
        inputs,
        w: map,
        last,
        governed: BTreeMap::new(),
    };
    f.count_governed();
    Ok(Some(f))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The panels are the paper's iterations and the last; each counts the outputs C5a's rule
    /// calls governed, from the same weights.
    #[test]
    fn panels_count_what_c5a_counts() {
        let dir = tempfile::tempdir().unwrap();
        let mut text = String::from("iteration,output,input,weight\n");
        let inputs = ["q.a", "q.b", "qd.a", "qd.b", "tau.a", "tau.b"];
        // at 0 both outputs governed; at 1 and at the end (7) only dq.a (dq.b's cross
        // velocity qd.a outweighs its own torque)
        let rows: [(i64, &str, [f64; 6]); 6] = [
            (0, "dq.a", [0.5, 0.0, 1.0, 0.0, 0.6, 0.05]),
            (0, "dq.b", [0.0, 0.2, 0.0, 1.0, 0.0, 0.3]),
            (1, "dq.a", [0.5, 0.0, 1.0, 0.0, 0.6, 0.05]),
            (1, "dq.b", [0.0, 0.2, 0.4, 1.0, 0.0, 0.3]),
            (7, "dq.a", [0.5, 0.0, 1.0, 0.0, 0.6, 0.05]),
            (7, "dq.b", [0.0, 0.2, 0.4, 1.0, 0.0, 0.3]),
        ];
        for (it, o, w) in rows {
            for (i, v) in inputs.iter().zip(w) {
                text.push_str(&format!("{it},{o},{i},{v}\n"));
            }
        }
        std::fs::write(dir.path().join("ard.csv"), text).unwrap();
        let f = read(dir.path()).unwrap().unwrap();
        assert_eq!(f.iterations, [0, 1, 7]);
        assert_eq!(f.last, Some(7));
        assert_eq!(f.governed[&0], (2, 2));
        assert_eq!(f.governed[&1], (1, 2));
        assert_eq!(f.governed[&7], (1, 2));
        assert_eq!(f.own_cells(1), [3, 5]);
    }
}
