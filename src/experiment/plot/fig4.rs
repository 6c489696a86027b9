//! Fig. 4: the action cost over the grid with the Rprop paths (`cost_grid.csv`, `rprop_paths.csv`).

use std::collections::BTreeMap;
use std::path::Path;

use crate::experiment::table::Csv;
use crate::experiment::{ExperimentError, Result};
use plotters::coord::Shift;
use plotters::prelude::*;

use super::style::*;
use super::units::RunInfo;

pub(super) struct Fig4 {
    pub(super) j: [String; 2],
    pub(super) grid: Vec<(f64, f64, f64)>,
    pub(super) paths: BTreeMap<String, Vec<(f64, f64, f64)>>,
    pub(super) info: RunInfo,
}
impl Figure for Fig4 {
    fn size(&self) -> (u32, u32) {
        (1000, 820)
    }
    fn draw<DB: DrawingBackend<ErrorType: 'static>>(&self, root: &DrawingArea<DB, Shift>) -> R {
        let (main, bar) = root.split_horizontally(880);
        let (main, strip) = main.split_vertically(760);
        let mut xs: Vec<f64> = self
            .grid
            .iter()
            .map(|g| g.0)
            .filter(|x| x.is_finite())
            .collect();
        let mut ys: Vec<f64> = self
            .grid
            .iter()
            .map(|g| g.1)
            .filter(|x| x.is_finite())
            .collect();
        xs.sort_by(f64::total_cmp);
        xs.dedup();
        ys.sort_by(f64::total_cmp);
        ys.dedup();
        let edges = |v: &[f64]| -> Vec<f64> {
            // Cell boundaries halfway between grid values (extrapolated at both ends).
            if v.len() < 2 {
                let c = v.first().copied().unwrap_or(0.0);
                return vec![c - 0.5, c + 0.5];
            }
            let mut e = vec![v[0] - (v[1] - v[0]) / 2.0];
            for w in v.windows(2) {
                e.push((w[0] + w[1]) / 2.0);
            }
            e.push(v[v.len() - 1] + (v[v.len() - 1] - v[v.len() - 2]) / 2.0);
            e
        };
        let (ex, ey) = (edges(&xs), edges(&ys));
        let ((x0, x1), (y0, y1)) = (
            bounded((ex[0], ex[ex.len() - 1])),
            bounded((ey[0], ey[ey.len() - 1])),
        );
        let (c0, c1) = range(self.grid.iter().map(|g| &g.2));
        let (c0, c1) = (c0 + 0.05 / 1.1 * (c1 - c0), c1 - 0.05 / 1.1 * (c1 - c0));
        let norm = |c: f64| if c1 > c0 { (c - c0) / (c1 - c0) } else { 0.5 };
        let mut chart = ChartBuilder::on(&main)
            .caption(
                "Fig. 4: action cost with Rprop paths from each start",
                (FONT, 20),
            )
            .margin(10)
            .x_label_area_size(45)
            .y_label_area_size(65)
            .build_cartesian_2d(x0..x1, y0..y1)
            .s()?;
        // The action is each joint's motor effort.
        let desc = |j: &String| {
            format!(
                "a.{j}: action [{}]",
                self.info.effort_unit(std::slice::from_ref(j))
            )
        };
        let (fx, fy) = (tick_label(x0, x1), tick_label(y0, y1));
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(desc(&self.j[0]))
            .y_desc(desc(&self.j[1]))
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 15))
            .draw()
            .s()?;
        let idx = |v: &[f64], x: f64| v.binary_search_by(|p| p.total_cmp(&x)).ok();
        chart
            .draw_series(self.grid.iter().filter_map(|&(x, y, c)| {
                let (i, j) = (idx(&xs, x)?, idx(&ys, y)?);
                Some(Rectangle::new(
                    [(ex[i], ey[j]), (ex[i + 1], ey[j + 1])],
                    viridis(norm(c)).filled(),
                ))
            }))
            .s()?;
        let mut legend = vec![];
        for (k, (start, path)) in self.paths.iter().enumerate() {
            let c = pick(k + 3);
            let pts: Vec<(f64, f64)> = path
                .iter()
                .map(|p| (p.0, p.1))
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .collect();
            if pts.is_empty() {
                continue;
            }
            chart
                .draw_series(LineSeries::new(pts.clone(), WHITE.stroke_width(4)))
                .s()?;
            chart
                .draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))
                .s()?;
            legend.push((Glyph::Line(c, 2), format!("Rprop from start {start}")));
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 3, c.filled())))
                .s()?;
            if let (Some(&first), Some(&last)) = (pts.first(), pts.last()) {
                chart
                    .draw_series([
                        TriangleMarker::new(first, 11, WHITE.filled()),
                        TriangleMarker::new(first, 7, BLACK.filled()),
                    ])
                    .s()?;
                chart
                    .draw_series([
                        Cross::new(last, 8, WHITE.stroke_width(5)),
                        Cross::new(last, 8, BLACK.stroke_width(2)),
                    ])
                    .s()?;
            }
        }
        if !self.paths.is_empty() {
            legend.push((Glyph::Triangle(BLACK), "start".into()));
            legend.push((Glyph::Cross(BLACK), "end".into()));
        }
        // The grid's best action: what C4a measures Rprop's result against.
        let best = self
            .grid
            .iter()
            .filter(|g| g.0.is_finite() && g.1.is_finite() && g.2.is_finite())
            .min_by(|a, b| a.2.total_cmp(&b.2));
        if let Some(&(x, y, _)) = best {
            let white = RGBColor(255, 255, 255);
            chart
                .draw_series([
                    Circle::new((x, y), 8, BLACK.filled()),
                    Circle::new((x, y), 6, white.filled()),
                ])
                .s()?;
            legend.push((Glyph::Ring(white), "grid minimum (C4a's reference)".into()));
        }
        draw_legend_strip(&strip, &legend)?;
        draw_colorbar(&bar, c0, c1, "cost", viridis)
    }
}

pub(super) fn read(dir: &Path) -> Result<Option<Fig4>> {
    let gp = dir.join("cost_grid.csv");
    if !gp.is_file() {
        return Ok(None);
    }
    let g = Csv::read(&gp)?;
    let j = g.suffixes("a.");
    if j.len() != 2 {
        return Err(ExperimentError::Malformed {
            path: gp,
            message: format!(
                "expected exactly two `a.<joint>` columns, found {}",
                j.len()
            ),
        });
    }
    let (x, y, c) = (
        g.f64s(&format!("a.{}", j[0])).unwrap_or_default(),
        g.f64s(&format!("a.{}", j[1])).unwrap_or_default(),
        g.f64s("cost").ok_or_else(|| ExperimentError::Malformed {
            path: gp.clone(),
            message: "no `cost` column".into(),
        })?,
    );
    let grid = x
        .iter()
        .zip(&y)
        .zip(&c)
        .map(|((a, b), c)| (*a, *b, *c))
        .collect();
    let mut paths: BTreeMap<String, Vec<(f64, f64, f64)>> = BTreeMap::new();
    let pp = dir.join("rprop_paths.csv");
    if pp.is_file() {
        let p = Csv::read(&pp)?;
        let start = p.strings("start").unwrap_or_default();
        let iter = p.f64s("iter").unwrap_or_default();
        let px = p.f64s(&format!("a.{}", j[0])).unwrap_or_default();
        let py = p.f64s(&format!("a.{}", j[1])).unwrap_or_default();
        let mut rows: Vec<(String, f64, f64, f64)> = start
            .into_iter()
            .zip(iter)
            .zip(px.into_iter().zip(py))
            .map(|((s, i), (x, y))| (s, i, x, y))
            .collect();
        rows.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
        for (s, i, x, y) in rows {
            paths.entry(s).or_default().push((x, y, i));
        }
    }
    Ok(Some(Fig4 {
        j: [j[0].clone(), j[1].clone()],
        grid,
        paths,
        info: RunInfo::default(),
    }))
}
