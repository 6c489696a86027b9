//! Figures of sweeps and comparisons: a claim's or metric's mean over seeds with its 95%
//! bootstrap interval (the statistics of `compare`), against a sweep axis or across the arms
//! of a comparison; a claim's threshold drawn dashed, its pass rate on a second panel. A sweep
//! of two or more axes is a grid of small multiples: the axis with the most values on x (the
//! first in key order among equals), one panel per combination of the others' values.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint};
use plotters::coord::Shift;
use plotters::prelude::*;

use super::style::*;
use super::PlotReport;
use crate::experiment::claims::{fmt_value, ClaimSpec};
use crate::experiment::compare::{self, arms, Arm, Kind, Pairing, Row};
use crate::experiment::{ExperimentError, Result};
use crate::util::stats::{self, Bootstrap};

/// At most this many small multiples per figure (a larger grid is unreadable at any size):
/// sweeps with more combinations of their other axes are drawn for the first ones, and the
/// report says so.
pub const MAX_PANELS: usize = 16;

/// Options of `sensorimotor plot SWEEP_DIR`.
#[derive(Debug, Clone, Default)]
pub struct SweepPlotOptions {
    /// `--metric` patterns (besides every claim).
    pub metrics: Vec<String>,
    /// Output directory (default: `SWEEP_DIR/figures`).
    pub out: Option<PathBuf>,
    /// The bootstrap of the intervals.
    pub bootstrap: Bootstrap,
}

/// One point: its x position, mean and interval (NaN: not drawn).
#[derive(Debug, Clone, Copy)]
struct Point {
    x: f64,
    mean: f64,
    lo: f64,
    hi: f64,
    /// Drawn in the highlight colour (a comparison's reference arm).
    highlight: bool,
}

/// An x axis whose ticks are exactly the points' positions (sweep values, or arm indices),
/// labelled by the panel's formatter.
struct TickAxis {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
}

impl Ranged for TickAxis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;
    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let t = (v - self.lo) / (self.hi - self.lo);
        limit.0 + (t * (limit.1 - limit.0) as f64).round() as i32
    }
    fn key_points<H: KeyPointHint>(&self, _hint: H) -> Vec<f64> {
        self.ticks.clone()
    }
    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

/// A panel of points with interval bars.
struct IntervalPanel {
    title: String,
    xlabel: String,
    ylabel: String,
    /// Tick positions and their labels (every point's x, labelled by its value or arm).
    ticks: Vec<(f64, String)>,
    points: Vec<Point>,
    /// A dashed horizontal line (a claim's threshold), with its legend text.
    threshold: Option<(f64, String)>,
    /// Fixed y range (the pass rate's [0, 1]).
    yrange: Option<(f64, f64)>,
}

fn draw_interval_panel<DB: DrawingBackend<ErrorType: 'static>>(
    area: &DrawingArea<DB, Shift>,
    p: &IntervalPanel,
) -> R {
    let xs: Vec<f64> = p.ticks.iter().map(|t| t.0).collect();
    let (mut x0, mut x1) = range(xs.iter());
    if xs.len() > 1 {
        // Half a step of room on either side of the outer points.
        let step = (x1 - x0) / (xs.len() as f64 + 0.1);
        x0 -= 0.3 * step;
        x1 += 0.3 * step;
    }
    let (x0, x1) = bounded((x0, x1));
    let (y0, y1) = bounded(p.yrange.unwrap_or_else(|| {
        pad(range(
            p.points
                .iter()
                .flat_map(|q| [q.mean, q.lo, q.hi])
                .chain(p.threshold.iter().map(|t| t.0))
                .collect::<Vec<_>>()
                .iter(),
        ))
    }));
    let labels: BTreeMap<u64, String> = p
        .ticks
        .iter()
        .map(|(x, l)| (x.to_bits(), l.clone()))
        .collect();
    let fmt = |x: &f64| labels.get(&x.to_bits()).cloned().unwrap_or_default();
    let title = match &p.threshold {
        Some((_, t)) => format!("{} ({t})", p.title),
        None => p.title.clone(),
    };
    let mut chart = ChartBuilder::on(area)
        .caption(&title, (FONT, 15))
        .margin(8)
        .x_label_area_size(44)
        .y_label_area_size(64)
        .build_cartesian_2d(
            TickAxis {
                lo: x0,
                hi: x1,
                ticks: xs.clone(),
            },
            y0..y1,
        )
        .s()?;
    chart
        .configure_mesh()
        .x_desc(p.xlabel.as_str())
        .y_desc(p.ylabel.as_str())
        .x_label_formatter(&fmt)
        .label_style((FONT, 12))
        .draw()
        .s()?;
    if let Some((t, _)) = &p.threshold {
        let red = RGBColor(200, 30, 30);
        chart
            .draw_series(DashedLineSeries::new(
                vec![(x0, *t), (x1, *t)],
                8,
                5,
                red.stroke_width(2),
            ))
            .s()?;
    }
    let cap = (x1 - x0) * 0.012;
    for q in &p.points {
        let c = if q.highlight { pick(1) } else { pick(0) };
        if q.lo.is_finite() && q.hi.is_finite() {
            let style = c.stroke_width(2);
            for seg in [
                vec![(q.x, q.lo), (q.x, q.hi)],
                vec![(q.x - cap, q.lo), (q.x + cap, q.lo)],
                vec![(q.x - cap, q.hi), (q.x + cap, q.hi)],
            ] {
                chart
                    .draw_series(std::iter::once(PathElement::new(seg, style)))
                    .s()?;
            }
        }
        if q.mean.is_finite() {
            chart
                .draw_series(std::iter::once(Circle::new((q.x, q.mean), 5, c.filled())))
                .s()?;
        }
    }
    Ok(())
}

/// `range`'s span widened by a further 5% on each side, so a point at an end stays whole.
fn pad((lo, hi): (f64, f64)) -> (f64, f64) {
    let d = 0.05 * (hi - lo);
    bounded((lo - d, hi + d))
}

/// One figure: a grid of columns, each a value panel and (claims) a pass-rate panel below it.
struct GridFigure {
    caption: String,
    columns: Vec<(IntervalPanel, Option<IntervalPanel>)>,
    /// Lines of text under the panels (what the numbered ticks stand for).
    key: Vec<String>,
}

/// Height of one line of [`GridFigure::key`], pixels.
const KEY_LINE: u32 = 18;

impl GridFigure {
    fn grid(&self) -> (usize, usize) {
        let n = self.columns.len().max(1);
        let cols = n.min(4);
        (cols, n.div_ceil(cols))
    }
    fn rows_per_cell(&self) -> usize {
        if self.columns.iter().any(|c| c.1.is_some()) {
            2
        } else {
            1
        }
    }
}

impl Figure for GridFigure {
    fn size(&self) -> (u32, u32) {
        let (cols, rows) = self.grid();
        let w = (cols as u32 * 440).max(760);
        let h = 50 + rows as u32 * self.rows_per_cell() as u32 * 300;
        let key = if self.key.is_empty() {
            0
        } else {
            12 + KEY_LINE * self.key.len() as u32
        };
        (w, h + key)
    }
    fn draw<DB: DrawingBackend<ErrorType: 'static>>(&self, root: &DrawingArea<DB, Shift>) -> R {
        let root = root.titled(&self.caption, (FONT, 16)).s()?;
        let root = if self.key.is_empty() {
            root
        } else {
            let h = root.dim_in_pixel().1;
            let (top, bottom) = root.split_vertically(h - 12 - KEY_LINE * self.key.len() as u32);
            for (i, line) in self.key.iter().enumerate() {
                bottom
                    .draw(&Text::new(
                        line.clone(),
                        (72, (i as u32 * KEY_LINE) as i32),
                        (FONT, 13),
                    ))
                    .s()?;
            }
            top
        };
        let (cols, rows) = self.grid();
        let per = self.rows_per_cell();
        let cells = root.split_evenly((rows * per, cols));
        for (i, (value, pass)) in self.columns.iter().enumerate() {
            let (r, c) = (i / cols, i % cols);
            draw_interval_panel(&cells[(r * per) * cols + c], value)?;
            if let Some(p) = pass {
                draw_interval_panel(&cells[(r * per + 1) * cols + c], p)?;
            }
        }
        Ok(())
    }
}

/// A file-name-safe version of a claim or metric name.
fn safe(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '.' || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

fn threshold_of(spec: Option<&ClaimSpec>) -> Option<(f64, String)> {
    spec.map(|s| {
        (
            s.threshold,
            format!(
                "dashed: threshold, passes if {} {}",
                s.comparison.as_str(),
                fmt_value(s.threshold)
            ),
        )
    })
}

/// `compare --out`: one figure of a claim or metric across the arms (`stem.svg`, `stem.png`
/// in `dir`), the reference arm highlighted, the arms numbered and named in a key.
pub fn compare_figure(rows: &[&Row], stem: &str, dir: &Path) -> Result<Vec<PathBuf>> {
    super::ensure_font()?;
    let Some(first) = rows.first() else {
        return Ok(Vec::new());
    };
    // Arms are numbered on the axis (labels are long) and named in the key under the panels.
    let ticks: Vec<(f64, String)> = (0..rows.len())
        .map(|i| (i as f64, (i + 1).to_string()))
        .collect();
    let key: Vec<String> = rows
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let reference = if r.pairing == Pairing::Reference {
                " (reference)"
            } else {
                ""
            };
            format!("{}: {}{reference}", i + 1, r.arm)
        })
        .collect();
    let nan = |x: Option<f64>| x.unwrap_or(f64::NAN);
    // A claim censored on some seed has no mean (a mean of bounds is no estimate): the figure
    // draws every arm's median instead, without an interval, and says so.
    let censored = rows.iter().any(|r| r.n_censored.unwrap_or(0) > 0);
    let points = rows
        .iter()
        .enumerate()
        .map(|(i, r)| Point {
            x: i as f64,
            mean: nan(if censored { r.median } else { r.mean }),
            lo: if censored { f64::NAN } else { nan(r.ci95_lo) },
            hi: if censored { f64::NAN } else { nan(r.ci95_hi) },
            highlight: r.pairing == Pairing::Reference,
        })
        .collect();
    let threshold = match (first.threshold, &first.comparison) {
        (Some(t), Some(c)) => Some((
            t,
            format!("dashed: threshold, passes if {c} {}", fmt_value(t)),
        )),
        _ => None,
    };
    let what = match first.kind {
        Kind::Claim => format!("claim {}", first.metric),
        Kind::Metric => first.metric.clone(),
    };
    let value = IntervalPanel {
        title: what.clone(),
        xlabel: "arm (key below)".into(),
        ylabel: what.clone(),
        ticks: ticks.clone(),
        points,
        threshold,
        yrange: None,
    };
    let pass = (first.kind == Kind::Claim).then(|| IntervalPanel {
        title: format!("{what}: pass rate over seeds"),
        xlabel: "arm (key below)".into(),
        ylabel: "pass rate".into(),
        ticks,
        points: rows
            .iter()
            .enumerate()
            .map(|(i, r)| Point {
                x: i as f64,
                mean: nan(r.pass_rate),
                lo: f64::NAN,
                hi: f64::NAN,
                highlight: r.pairing == Pairing::Reference,
            })
            .collect(),
        threshold: None,
        yrange: Some((-0.05, 1.05)),
    });
    let fig = GridFigure {
        caption: if censored {
            format!("compare: {what}, median over seeds (censored values: no mean, no interval)")
        } else {
            format!("compare: {what}, mean over seeds, 95% bootstrap CI")
        },
        columns: vec![(value, pass)],
        key,
    };
    render(&fig, stem, dir)
}

/// The values of one axis in grid order, and whether they are all numbers (then they are the
/// x positions; otherwise the positions are 0, 1, ...).
fn axis_positions(cells: &[Arm], key: &str) -> Vec<(String, f64)> {
    let mut vals: Vec<String> = Vec::new();
    for a in cells {
        if let Some(v) = a.params.get(key) {
            if !vals.contains(v) {
                vals.push(v.clone());
            }
        }
    }
    let nums: Option<Vec<f64>> = vals
        .iter()
        .map(|v| v.parse::<f64>().ok().filter(|x| x.is_finite()))
        .collect();
    match nums {
        Some(n) => vals.into_iter().zip(n).collect(),
        None => vals
            .into_iter()
            .enumerate()
            .map(|(i, v)| (v, i as f64))
            .collect(),
    }
}

/// `sensorimotor plot SWEEP_DIR`: per claim and per `--metric` metric, `sweep_<name>.svg` and
/// `.png` (claims: `sweep_claim_<id>`) in `SWEEP_DIR/figures` (or `--out`). A quantity no cell
/// measured (no finite value) is skipped, never drawn empty.
pub fn plot_sweep(dir: &Path, opts: &SweepPlotOptions) -> Result<PlotReport> {
    compare::check_bootstrap(&opts.bootstrap)?;
    let arg = dir.display().to_string();
    if !arms::is_sweep_dir(dir) {
        return Err(ExperimentError::BadArm {
            arg,
            reason: "is not a sweep directory (cells/ and sweep.toml or merge.toml)".into(),
        });
    }
    let cells = arms::load(&arg)?;
    let quantities = compare::select(&cells, &opts.metrics, "plot")?;
    let out = opts.out.clone().unwrap_or_else(|| dir.join("figures"));
    let mut rep = PlotReport {
        data_dir: dir.to_path_buf(),
        ..Default::default()
    };
    super::ensure_font()?;
    let keys: Vec<String> = {
        let mut k: Vec<String> = cells
            .iter()
            .flat_map(|a| a.params.keys().cloned())
            .collect();
        k.sort();
        k.dedup();
        k
    };
    // x: the axis with the most values (the first in key order among equals); the others
    // make the small multiples.
    let xkey: Option<String> = keys
        .iter()
        .rev()
        .max_by_key(|k| axis_positions(&cells, k).len())
        .cloned();
    // Axes of one value (fixed settings) make no panels.
    let rest: Vec<String> = keys
        .iter()
        .filter(|k| Some(*k) != xkey.as_ref() && axis_positions(&cells, k).len() > 1)
        .cloned()
        .collect();
    let xpos: Vec<(String, f64)> = match &xkey {
        Some(k) => axis_positions(&cells, k),
        None => vec![("(no axis)".into(), 0.0)],
    };
    // Panels: one per combination of the other axes' values, in grid order.
    let mut combos: Vec<Vec<(String, String)>> = Vec::new();
    for a in &cells {
        let c: Vec<(String, String)> = rest
            .iter()
            .map(|k| (k.clone(), a.params.get(k).cloned().unwrap_or_default()))
            .collect();
        if !combos.contains(&c) {
            combos.push(c);
        }
    }
    if combos.len() > MAX_PANELS {
        rep.skipped.push((
            "panels".into(),
            format!(
                "{} combinations of {}; drawn: the first {MAX_PANELS}",
                combos.len(),
                rest.join(", ")
            ),
        ));
        combos.truncate(MAX_PANELS);
    }
    for (name, kind) in &quantities {
        let stem = match kind {
            Kind::Claim => format!("sweep_claim_{}", safe(name)),
            Kind::Metric => format!("sweep_{}", safe(name)),
        };
        let spec = cells.iter().find_map(|a| a.claim_specs.get(name));
        let what = match kind {
            Kind::Claim => format!("claim {name}"),
            Kind::Metric => name.clone(),
        };
        // As in `compare`: a claim censored on some seed of some cell is drawn by its medians,
        // without intervals (a mean of bounds is no estimate).
        let censored = *kind == Kind::Claim
            && cells.iter().any(|a| {
                a.seeds
                    .iter()
                    .any(|s| s.ok && s.claims.get(name).is_some_and(|c| c.censored))
            });
        let mut any = false;
        let mut columns = Vec::new();
        for combo in &combos {
            let in_combo: Vec<&Arm> = cells
                .iter()
                .filter(|a| combo.iter().all(|(k, v)| a.params.get(k) == Some(v)))
                .collect();
            let mut points = Vec::new();
            let mut passes = Vec::new();
            for (val, x) in &xpos {
                let Some(a) = in_combo
                    .iter()
                    .find(|a| xkey.as_ref().is_none_or(|k| a.params.get(k) == Some(val)))
                else {
                    continue;
                };
                let xs: Vec<f64> = compare::values(a, name, *kind)
                    .into_iter()
                    .map(|v| v.1)
                    .collect();
                let (lo, hi, mean) = if censored {
                    (f64::NAN, f64::NAN, stats::median(&xs))
                } else {
                    let (lo, hi) = opts.bootstrap.mean_ci(&xs);
                    (lo, hi, stats::mean(&xs))
                };
                any |= mean.is_finite();
                points.push(Point {
                    x: *x,
                    mean,
                    lo,
                    hi,
                    highlight: false,
                });
                if *kind == Kind::Claim {
                    let passed = a
                        .seeds
                        .iter()
                        .filter(|s| s.ok && s.claims.get(name).is_some_and(|c| c.passed))
                        .count();
                    passes.push(Point {
                        x: *x,
                        mean: passed as f64 / a.seeds.len().max(1) as f64,
                        lo: f64::NAN,
                        hi: f64::NAN,
                        highlight: false,
                    });
                }
            }
            let title = if combo.is_empty() {
                what.clone()
            } else {
                combo
                    .iter()
                    .map(|(k, v)| format!("{k}={v}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            let xlabel = xkey.clone().unwrap_or_else(|| "(no axis)".into());
            let ticks: Vec<(f64, String)> = xpos.iter().map(|(v, x)| (*x, v.clone())).collect();
            let value = IntervalPanel {
                title: title.clone(),
                xlabel: xlabel.clone(),
                ylabel: what.clone(),
                ticks: ticks.clone(),
                points,
                threshold: if *kind == Kind::Claim {
                    threshold_of(spec)
                } else {
                    None
                },
                yrange: None,
            };
            let pass = (*kind == Kind::Claim).then(|| IntervalPanel {
                title: if combo.is_empty() {
                    "pass rate over seeds".to_string()
                } else {
                    format!("{title}: pass rate")
                },
                xlabel,
                ylabel: "pass rate".into(),
                ticks,
                points: passes,
                threshold: None,
                yrange: Some((-0.05, 1.05)),
            });
            columns.push((value, pass));
        }
        if !any {
            rep.skipped
                .push((stem, format!("no cell measured {what} (no finite value)")));
            continue;
        }
        let fig = GridFigure {
            caption: if censored {
                format!(
                    "{what} vs {}: median over seeds (censored values: no mean, no interval)",
                    xkey.as_deref().unwrap_or("the sweep"),
                )
            } else {
                format!(
                    "{what} vs {}: mean over seeds, 95% bootstrap CI ({} resamples, seed {})",
                    xkey.as_deref().unwrap_or("the sweep"),
                    opts.bootstrap.resamples,
                    opts.bootstrap.seed
                )
            },
            columns,
            key: Vec::new(),
        };
        let files = render(&fig, &stem, &out)?;
        rep.drawn.push(stem);
        rep.files.extend(files);
    }
    Ok(rep)
}
