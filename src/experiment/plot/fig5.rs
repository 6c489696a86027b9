//! Fig. 5: the relevance weights over iterations (`ard.csv`).

use std::collections::BTreeMap;
use std::path::Path;

use crate::experiment::table::Csv;
use crate::experiment::{ExperimentError, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::style::*;

pub(super) struct Fig5 {
    pub(super) iterations: Vec<i64>,
    pub(super) outputs: Vec<String>,
    pub(super) inputs: Vec<String>,
    // (iteration, output index, input index) -> weight
    pub(super) w: BTreeMap<(i64, usize, usize), f64>,
}
impl Figure for Fig5 {
    fn size(&self) -> (u32, u32) {
        (1500, 1300)
    }
    fn draw<DB: DrawingBackend<ErrorType: 'static>>(&self, root: &DrawingArea<DB, Shift>) -> R {
        let root = root
            .titled(
                "Fig. 5: normalised ARD weights (output x input)",
                (FONT, 24),
            )
            .s()?;
        let (main, bar) = root.split_horizontally(1400);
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
            let mut chart = ChartBuilder::on(area)
                .caption(format!("iteration {it}"), (FONT, 18))
                .margin(6)
                .x_label_area_size((longest(inputs) * 7 + 10).min(220))
                .y_label_area_size((longest(outputs) * 7 + 10).min(220))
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
                .y_label_style((FONT, 11))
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
            // Input names below the x axis, rotated and anchored at the axis (plotters centres
            // rotated mesh labels on the tick, which would run them into the heat map).
            let (bx, by) = area.get_base_pixel();
            let style = TextStyle::from((FONT, 11).into_font())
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
    let wanted: Vec<i64> = [0, 1, 10, 20]
        .into_iter()
        .filter(|i| all.contains(i))
        .collect();
    let iterations = if wanted.is_empty() {
        all.into_iter().take(4).collect()
    } else {
        wanted
    };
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
    Ok(Some(Fig5 {
        iterations,
        outputs,
        inputs,
        w: map,
    }))
}
