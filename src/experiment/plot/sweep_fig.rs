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

/// One seed's value at a point (drawn small, beside the point's summary).
#[derive(Debug, Clone, Copy, PartialEq)]
struct SeedMark {
    y: f64,
    /// The value is the measure's "never" bound (drawn as a cross).
    censored: bool,
}

/// One point: its x position, summary (mean or median) and interval (NaN: not drawn), and the
/// seeds' values behind it.
#[derive(Debug, Clone, PartialEq)]
struct Point {
    x: f64,
    mean: f64,
    lo: f64,
    hi: f64,
    /// Drawn in the highlight colour (a comparison's reference arm).
    highlight: bool,
    seeds: Vec<SeedMark>,
}

impl Point {
    fn finite_values(&self) -> impl Iterator<Item = f64> + '_ {
        [self.mean, self.lo, self.hi]
            .into_iter()
            .chain(self.seeds.iter().map(|s| s.y))
            .filter(|v| v.is_finite())
    }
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

/// Values spanning at least this many decades get a log axis: on a linear axis the lower
/// values of a 100-fold range share the bottom 1% of the panel (two or three pixel rows).
pub const LOG_AXIS_DECADES: f64 = 2.0;

/// A panel's y range, and whether it is logarithmic.
#[derive(Debug, Clone, Copy, PartialEq)]
struct YScale {
    lo: f64,
    hi: f64,
    log: bool,
}

impl YScale {
    /// The scale of `values` (every summary, interval end, seed value and threshold a panel
    /// draws): log10 when all are positive and span [`LOG_AXIS_DECADES`] or more, linear
    /// otherwise; padded by 5% of the span (of the exponents' span on a log axis).
    fn of(values: impl Iterator<Item = f64>) -> YScale {
        let v: Vec<f64> = values.filter(|v| v.is_finite()).collect();
        let (min, max) = v
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        if min > 0.0 && (max / min).log10() >= LOG_AXIS_DECADES {
            let (l0, l1) = pad((min.log10(), max.log10()));
            let (l0, l1) = (l0.clamp(-300.0, 300.0), l1.clamp(-300.0, 300.0));
            return YScale {
                lo: 10f64.powf(l0),
                hi: 10f64.powf(l1),
                log: true,
            };
        }
        let (lo, hi) = pad(range(v.iter()));
        YScale { lo, hi, log: false }
    }

    fn fixed(lo: f64, hi: f64) -> YScale {
        YScale { lo, hi, log: false }
    }
}

/// The y axis of a [`YScale`]: linear (plotters' own ticks) or log10 (ticks at powers of ten,
/// every k-th when there are many, with 2x and 5x between when there are few).
struct YAxis(YScale);

impl YAxis {
    fn log_ticks(&self) -> Vec<f64> {
        let (l0, l1) = (self.0.lo.log10(), self.0.hi.log10());
        let (a, b) = (l0.ceil() as i32, l1.floor() as i32);
        let decades = (b - a + 1).max(0) as usize;
        let every = decades.div_ceil(8).max(1);
        let mut t: Vec<f64> = (a..=b).step_by(every).map(|k| 10f64.powi(k)).collect();
        if decades < 3 {
            for k in (a - 1)..=b {
                for m in [2.0, 5.0] {
                    let v = m * 10f64.powi(k);
                    if v >= self.0.lo && v <= self.0.hi {
                        t.push(v);
                    }
                }
            }
            t.sort_by(f64::total_cmp);
        }
        t
    }
}

impl Ranged for YAxis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;
    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let s = &self.0;
        let t = if s.log {
            let v = v.max(s.lo * 1e-3);
            (v.log10() - s.lo.log10()) / (s.hi.log10() - s.lo.log10())
        } else {
            (v - s.lo) / (s.hi - s.lo)
        };
        // Far outside the range, a value sits just off the panel (a NaN or infinite position
        // would be cast to one end of i32).
        let t = if t.is_nan() { 0.0 } else { t.clamp(-1.0, 2.0) };
        limit.0 + (t * (limit.1 - limit.0) as f64).round() as i32
    }
    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if self.0.log {
            self.log_ticks()
        } else {
            plotters::coord::types::RangedCoordf64::from(self.0.lo..self.0.hi).key_points(hint)
        }
    }
    fn range(&self) -> std::ops::Range<f64> {
        self.0.lo..self.0.hi
    }
}

/// A panel of points with interval bars and their seeds.
struct IntervalPanel {
    title: String,
    xlabel: String,
    ylabel: String,
    /// Tick positions and their labels (every point's x, labelled by its value or arm).
    ticks: Vec<(f64, String)>,
    points: Vec<Point>,
    /// A dashed red horizontal line (a claim's threshold).
    threshold: Option<f64>,
    /// A dashed grey horizontal line (a difference's zero).
    zero_line: bool,
    /// The y axis; None: [`YScale::of`] its own points.
    yscale: Option<YScale>,
}

impl IntervalPanel {
    fn values(&self) -> impl Iterator<Item = f64> + '_ {
        self.points
            .iter()
            .flat_map(|p| p.finite_values())
            .chain(self.threshold)
            .chain(self.zero_line.then_some(0.0))
    }
    fn scale(&self) -> YScale {
        self.yscale.unwrap_or_else(|| YScale::of(self.values()))
    }
}

/// Greedy word wrap to lines of at most `width` characters (a longer word is split).
fn wrap(text: &str, width: usize) -> Vec<String> {
    let width = width.max(8);
    let mut lines: Vec<String> = Vec::new();
    let mut cur = String::new();
    for word in text.split_whitespace() {
        let mut word: Vec<char> = word.chars().collect();
        while word.len() > width {
            if !cur.is_empty() {
                lines.push(std::mem::take(&mut cur));
            }
            lines.push(word.drain(..width).collect());
        }
        let word: String = word.into_iter().collect();
        if !cur.is_empty() && cur.chars().count() + 1 + word.chars().count() > width {
            lines.push(std::mem::take(&mut cur));
        }
        if !cur.is_empty() {
            cur.push(' ');
        }
        cur.push_str(&word);
    }
    if !cur.is_empty() {
        lines.push(cur);
    }
    lines
}

/// Characters of a `size`-pixel sans-serif line that fit in `px` pixels (an average advance of
/// half an em, a little wider than DejaVu Sans' and Liberation Sans' lower case).
fn chars_in(px: u32, size: u32) -> usize {
    (px as f64 / (0.5 * size as f64)).floor() as usize
}

/// A log axis's tick label: `1e-6` for a power of ten beyond 1e-3..1e4, `2e-6` for its
/// multiples, plain decimals inside.
fn log_tick(v: f64) -> String {
    if v <= 0.0 || !v.is_finite() {
        return fmt_value(v);
    }
    let k = v.log10().floor();
    let m = (v / 10f64.powf(k)).round();
    if (-3.0..=4.0).contains(&k) {
        fmt_value(m * 10f64.powf(k))
    } else {
        format!("{m}e{k}")
    }
}

/// Text lines drawn from the top left of `area`, `size` pixels high, `gap` pixels apart.
fn draw_lines<DB: DrawingBackend<ErrorType: 'static>>(
    area: &DrawingArea<DB, Shift>,
    lines: &[String],
    (x, size, gap): (i32, u32, u32),
) -> R {
    for (i, line) in lines.iter().enumerate() {
        area.draw(&Text::new(
            line.clone(),
            (x, 4 + (i as u32 * gap) as i32),
            (FONT, size),
        ))
        .s()?;
    }
    Ok(())
}

/// Pixel size of a panel title's font.
const TITLE: u32 = 15;
/// Summary marker radius, and a seed mark's (the figures' tests tell them apart by it).
const POINT_R: i32 = 5;
const SEED_R: i32 = 3;

/// The panel's title, wrapped to its width (and saying so when its y axis is logarithmic),
/// drawn at the top of `area`; returns the area under it.
fn draw_title<DB: DrawingBackend<ErrorType: 'static>>(
    area: &DrawingArea<DB, Shift>,
    p: &IntervalPanel,
    log: bool,
) -> Result<DrawingArea<DB, Shift>, DrawError> {
    let (w, _) = area.dim_in_pixel();
    let title = if log {
        format!("{} (log y axis)", p.title)
    } else {
        p.title.clone()
    };
    let title = wrap(&title, chars_in(w.saturating_sub(16), TITLE));
    let (head, rest) = area.split_vertically(8 + title.len() as u32 * (TITLE + 3));
    draw_lines(&head, &title, (8, TITLE, TITLE + 3))?;
    Ok(rest)
}

fn draw_interval_panel<DB: DrawingBackend<ErrorType: 'static>>(
    area: &DrawingArea<DB, Shift>,
    p: &IntervalPanel,
) -> R {
    let scale = p.scale();
    let area = draw_title(area, p, scale.log)?;
    let xs: Vec<f64> = p.ticks.iter().map(|t| t.0).collect();
    let (mut x0, mut x1) = range(xs.iter());
    if xs.len() > 1 {
        // Half a step of room on either side of the outer points.
        let step = (x1 - x0) / (xs.len() as f64 + 0.1);
        x0 -= 0.4 * step;
        x1 += 0.3 * step;
    }
    let (x0, x1) = bounded((x0, x1));
    let scale = if scale.log {
        scale
    } else {
        let (lo, hi) = bounded((scale.lo, scale.hi));
        YScale::fixed(lo, hi)
    };
    let labels: BTreeMap<u64, String> = p
        .ticks
        .iter()
        .map(|(x, l)| (x.to_bits(), l.clone()))
        .collect();
    let fmt = |x: &f64| labels.get(&x.to_bits()).cloned().unwrap_or_default();
    let linear = tick_label(scale.lo, scale.hi);
    let yfmt = |y: &f64| {
        if scale.log {
            log_tick(*y)
        } else {
            linear(y)
        }
    };
    let mut chart = ChartBuilder::on(&area)
        .margin(8)
        .x_label_area_size(44)
        .y_label_area_size(70)
        .build_cartesian_2d(
            TickAxis {
                lo: x0,
                hi: x1,
                ticks: xs.clone(),
            },
            YAxis(scale),
        )
        .s()?;
    chart
        .configure_mesh()
        .x_desc(p.xlabel.as_str())
        .y_desc(p.ylabel.as_str())
        .x_label_formatter(&fmt)
        .y_label_formatter(&yfmt)
        .label_style((FONT, 12))
        .draw()
        .s()?;
    if let Some(t) = p.threshold {
        let red = RGBColor(200, 30, 30).stroke_width(2);
        draw_hline(&mut chart, t, (x0, x1), (8, 5, red))?;
    }
    if p.zero_line {
        let grey = RGBColor(90, 90, 90).stroke_width(1);
        draw_hline(&mut chart, 0.0, (x0, x1), (6, 4, grey))?;
    }
    let cap = (x1 - x0) * 0.012;
    // Seeds spread over a sixth of the spacing between points, left of the summary.
    let spacing = if xs.len() > 1 {
        (x1 - x0) / xs.len() as f64
    } else {
        x1 - x0
    };
    for q in &p.points {
        draw_point(&mut chart, q, spacing, cap)?;
    }
    Ok(())
}

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<TickAxis, YAxis>>;

/// A dashed horizontal line at `y` across `x0..x1`.
fn draw_hline<DB: DrawingBackend<ErrorType: 'static>>(
    chart: &mut Chart<'_, DB>,
    y: f64,
    (x0, x1): (f64, f64),
    (dash, gap, style): (u32, u32, ShapeStyle),
) -> R {
    chart
        .draw_series(DashedLineSeries::new(
            vec![(x0, y), (x1, y)],
            dash,
            gap,
            style,
        ))
        .s()?;
    Ok(())
}

/// One point: its seeds (circles, crosses where censored) left of it, its interval bar with
/// caps `cap` wide, and its summary marker.
fn draw_point<DB: DrawingBackend<ErrorType: 'static>>(
    chart: &mut Chart<'_, DB>,
    q: &Point,
    spacing: f64,
    cap: f64,
) -> R {
    let c = if q.highlight { pick(1) } else { pick(0) };
    let n = q.seeds.len();
    let grey = RGBColor(110, 110, 110).stroke_width(1);
    for (i, s) in q.seeds.iter().enumerate() {
        if !s.y.is_finite() {
            continue;
        }
        let off = if n > 1 {
            (i as f64 / (n - 1) as f64 - 0.5) * spacing * 0.16
        } else {
            0.0
        };
        let at = (q.x - 0.16 * spacing + off, s.y);
        if s.censored {
            chart
                .draw_series(std::iter::once(Cross::new(at, SEED_R, grey)))
                .s()?;
        } else {
            chart
                .draw_series(std::iter::once(Circle::new(at, SEED_R, grey)))
                .s()?;
        }
    }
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
            .draw_series(std::iter::once(Circle::new(
                (q.x, q.mean),
                POINT_R,
                c.filled(),
            )))
            .s()?;
    }
    Ok(())
}

/// `range`'s span widened by a further 5% on each side, so a point at an end stays whole.
fn pad((lo, hi): (f64, f64)) -> (f64, f64) {
    let d = 0.05 * (hi - lo);
    bounded((lo - d, hi + d))
}

/// One figure: a grid of columns, each a stack of panels (a value panel, a pass-rate panel
/// under it for a claim, a paired difference under that in `compare`).
struct GridFigure {
    caption: String,
    columns: Vec<Vec<IntervalPanel>>,
    /// Lines of text under the panels (what the marks and numbered ticks stand for).
    key: Vec<String>,
}

/// Pixel size of the key's font and of one key line.
const KEY_FONT: u32 = 13;
const KEY_LINE: u32 = 18;
/// Pixel size of the figure caption's font.
const CAPTION: u32 = 16;

impl GridFigure {
    fn grid(&self) -> (usize, usize) {
        let n = self.columns.len().max(1);
        let cols = n.min(4);
        (cols, n.div_ceil(cols))
    }
    fn rows_per_cell(&self) -> usize {
        self.columns.iter().map(Vec::len).max().unwrap_or(1).max(1)
    }
    fn width(&self) -> u32 {
        (self.grid().0 as u32 * 440).max(760)
    }
    fn caption_lines(&self) -> Vec<String> {
        wrap(&self.caption, chars_in(self.width() - 40, CAPTION))
    }
    fn key_lines(&self) -> Vec<String> {
        let n = chars_in(self.width() - 90, KEY_FONT);
        self.key.iter().flat_map(|l| wrap(l, n)).collect()
    }
}

impl Figure for GridFigure {
    fn size(&self) -> (u32, u32) {
        let (_, rows) = self.grid();
        let head = 12 + self.caption_lines().len() as u32 * (CAPTION + 4);
        let h = rows as u32 * self.rows_per_cell() as u32 * 300;
        let key = self.key_lines().len() as u32;
        let key = if key == 0 { 0 } else { 12 + KEY_LINE * key };
        (self.width(), head + h + key)
    }
    fn draw<DB: DrawingBackend<ErrorType: 'static>>(&self, root: &DrawingArea<DB, Shift>) -> R {
        let caption = self.caption_lines();
        let (head, root) = root.split_vertically(12 + caption.len() as u32 * (CAPTION + 4));
        draw_lines(&head, &caption, (20, CAPTION, CAPTION + 4))?;
        let key = self.key_lines();
        let root = if key.is_empty() {
            root
        } else {
            let h = root.dim_in_pixel().1;
            let (top, bottom) = root.split_vertically(h - 12 - KEY_LINE * key.len() as u32);
            draw_lines(&bottom, &key, (72, KEY_FONT, KEY_LINE))?;
            top
        };
        let (cols, rows) = self.grid();
        let per = self.rows_per_cell();
        let cells = root.split_evenly((rows * per, cols));
        for (i, stack) in self.columns.iter().enumerate() {
            let (r, c) = (i / cols, i % cols);
            for (k, panel) in stack.iter().enumerate() {
                draw_interval_panel(&cells[(r * per + k) * cols + c], panel)?;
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

/// A claim's key lines: its description (placeholders the figure cannot fill shown by their
/// setting's name) and its threshold rule.
fn claim_key(id: &str, spec: &ClaimSpec) -> Vec<String> {
    vec![
        format!("{id}: {}", spec.words()),
        format!(
            "dashed red line: the threshold, a seed passes if value {} {}",
            spec.comparison.as_str(),
            fmt_value(spec.threshold)
        ),
    ]
}

/// The key line of the marks.
fn marks_key(censored: bool, what: &str) -> String {
    if censored {
        format!(
            "large dot: median over seeds ({what} is censored on some seed: no mean, no interval); \
             small circles: seeds; crosses: censored seeds (the measure's \"never\" value)"
        )
    } else {
        format!("large dot and bar: mean over seeds and its 95% bootstrap interval; small circles: seeds ({what})")
    }
}

/// The pass-rate point of `passed` of `n` seeds at `x`, with its Wilson interval.
fn pass_point(x: f64, passed: usize, n: usize, highlight: bool) -> Point {
    let (lo, hi) = stats::wilson_interval(passed, n);
    Point {
        x,
        mean: if n == 0 {
            f64::NAN
        } else {
            passed as f64 / n as f64
        },
        lo,
        hi,
        highlight,
        seeds: Vec::new(),
    }
}

const PASS_KEY: &str = "pass rate: seeds passed / seeds run, bar: its 95% Wilson score interval";

/// One arm's seeds as marks of a claim or metric.
fn seed_marks(arm: &Arm, name: &str, kind: Kind) -> Vec<SeedMark> {
    let censored = compare::censored_seeds(arm, name, kind);
    compare::values(arm, name, kind)
        .into_iter()
        .map(|(seed, y)| SeedMark {
            y,
            censored: censored.contains(&seed),
        })
        .collect()
}

/// `compare --out`: one figure of a claim or metric across the arms (`stem.svg`, `stem.png`
/// in `dir`): the value per arm with its seeds, the reference arm highlighted; a claim's pass
/// rate; and the difference each arm minus the reference that `compare` tested (paired: per
/// seed, with the pairs' differences drawn), the arms numbered and named in a key with their
/// p-values.
pub fn compare_figure(rows: &[&Row], arms: &[Arm], stem: &str, dir: &Path) -> Result<Vec<PathBuf>> {
    super::ensure_font()?;
    let Some(fig) = compare_grid(rows, arms) else {
        return Ok(Vec::new());
    };
    render(&fig, stem, dir)
}

fn compare_grid(rows: &[&Row], arms: &[Arm]) -> Option<GridFigure> {
    let first = rows.first()?;
    let arm_of = |r: &Row| arms.iter().find(|a| a.label == r.arm);
    let reference = rows
        .iter()
        .find(|r| r.pairing == Pairing::Reference)
        .and_then(|r| arm_of(r));
    // Arms are numbered on the axis (labels are long) and named in the key under the panels.
    let ticks: Vec<(f64, String)> = (0..rows.len())
        .map(|i| (i as f64, (i + 1).to_string()))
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
            seeds: arm_of(r)
                .map(|a| seed_marks(a, &r.metric, r.kind))
                .unwrap_or_default(),
        })
        .collect();
    let spec = arms.iter().find_map(|a| a.claim_specs.get(&first.metric));
    let quantity = match (first.kind, spec) {
        (Kind::Claim, Some(s)) => s.quantity_of(&first.metric),
        (Kind::Claim, None) => format!("claim {} value", first.metric),
        (Kind::Metric, _) => first.metric.clone(),
    };
    let what = match first.kind {
        Kind::Claim => format!("claim {}", first.metric),
        Kind::Metric => first.metric.clone(),
    };
    let xlabel = "arm (key below)".to_string();
    let mut stack = vec![IntervalPanel {
        title: what.clone(),
        xlabel: xlabel.clone(),
        ylabel: quantity.clone(),
        ticks: ticks.clone(),
        points,
        threshold: first.threshold.filter(|_| first.comparison.is_some()),
        zero_line: false,
        yscale: None,
    }];
    if first.kind == Kind::Claim {
        stack.push(IntervalPanel {
            title: format!("{what}: pass rate over seeds"),
            xlabel: xlabel.clone(),
            ylabel: "pass rate".into(),
            ticks: ticks.clone(),
            points: rows
                .iter()
                .enumerate()
                .map(|(i, r)| {
                    let reference = r.pairing == Pairing::Reference;
                    pass_point(i as f64, r.passed.unwrap_or(0), r.n_seeds, reference)
                })
                .collect(),
            threshold: None,
            zero_line: false,
            yscale: Some(YScale::fixed(-0.05, 1.05)),
        });
    }
    let (diffs, key_p) = differences(rows, arm_of, reference);
    if !diffs.is_empty() {
        stack.push(IntervalPanel {
            title: format!("{what}: difference arm − reference"),
            xlabel,
            ylabel: format!("Δ {quantity}"),
            ticks,
            points: diffs,
            threshold: None,
            zero_line: true,
            yscale: None,
        });
    }
    let key = compare_key(rows, spec, censored, key_p);
    Some(GridFigure {
        caption: if censored {
            format!("compare: {what}, median over seeds (censored values: no mean, no interval)")
        } else {
            format!("compare: {what}, mean over seeds, 95% bootstrap CI")
        },
        columns: vec![stack],
        key,
    })
}

/// The key of a `compare` figure: the arms by number, the claim's words, what the marks are,
/// and each difference's p-values (`key_p`).
fn compare_key(
    rows: &[&Row],
    spec: Option<&ClaimSpec>,
    censored: bool,
    key_p: Vec<String>,
) -> Vec<String> {
    let first = rows[0];
    let what = match first.kind {
        Kind::Claim => format!("claim {}", first.metric),
        Kind::Metric => first.metric.clone(),
    };
    let mut key: Vec<String> = rows
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let reference = if r.pairing == Pairing::Reference {
                " (reference, highlighted)"
            } else {
                ""
            };
            format!("{}: {}{reference}", i + 1, r.arm)
        })
        .collect();
    if let (Kind::Claim, Some(s)) = (first.kind, spec) {
        key.extend(claim_key(&first.metric, s));
    }
    key.push(marks_key(censored, &what));
    if first.kind == Kind::Claim {
        key.push(PASS_KEY.into());
    }
    if !key_p.is_empty() {
        key.push(
            "difference: mean of the paired (or unpaired) differences and its 95% bootstrap \
             interval, dashed grey: zero; small marks: each seed's difference"
                .into(),
        );
        key.extend(key_p);
    }
    key
}

/// The difference each arm minus the reference, one point per arm (the reference's place
/// left empty), and a key line per arm with its p-values: paired, a point's seeds are the
/// pairs' differences; a censored pair has no mean difference (the rank tests remain), so its
/// pairs' median is drawn without an interval.
fn differences<'a>(
    rows: &[&Row],
    arm_of: impl Fn(&Row) -> Option<&'a Arm>,
    reference: Option<&Arm>,
) -> (Vec<Point>, Vec<String>) {
    let nan = |x: Option<f64>| x.unwrap_or(f64::NAN);
    let mut diffs = Vec::new();
    let mut key_p = Vec::new();
    for (i, r) in rows.iter().enumerate() {
        if r.pairing == Pairing::Reference {
            continue;
        }
        let pairs: Vec<SeedMark> = match (r.pairing, arm_of(r), reference) {
            (Pairing::Paired, Some(a), Some(b)) => paired_marks(a, b, &r.metric, r.kind),
            _ => Vec::new(),
        };
        let ys: Vec<f64> = pairs.iter().map(|m| m.y).collect();
        let (mean, lo, hi) = match r.diff_mean {
            Some(d) => (d, nan(r.diff_ci95_lo), nan(r.diff_ci95_hi)),
            None => (stats::median(&ys), f64::NAN, f64::NAN),
        };
        diffs.push(Point {
            x: i as f64,
            mean,
            lo,
            hi,
            highlight: false,
            seeds: pairs,
        });
        let p = |v: Option<f64>| v.map(fmt_value).unwrap_or_else(|| "n/a".into());
        key_p.push(format!(
            "{}: {} − reference, {}: Wilcoxon p = {}{}, sign-test p = {}",
            i + 1,
            r.arm,
            r.pairing.as_str(),
            p(r.p_wilcoxon),
            r.p_wilcoxon_holm
                .map(|h| format!(" (Holm {})", fmt_value(h)))
                .unwrap_or_default(),
            p(r.p_sign),
        ));
    }
    (diffs, key_p)
}

/// The paired differences `arm − reference` over the seeds both measured (censored when either
/// value is).
fn paired_marks(arm: &Arm, reference: &Arm, name: &str, kind: Kind) -> Vec<SeedMark> {
    let b: BTreeMap<u64, SeedMark> = compare::values(reference, name, kind)
        .into_iter()
        .zip(seed_marks(reference, name, kind))
        .map(|((seed, _), m)| (seed, m))
        .collect();
    compare::values(arm, name, kind)
        .into_iter()
        .zip(seed_marks(arm, name, kind))
        .filter_map(|((seed, _), m)| {
            let r = b.get(&seed)?;
            (m.y.is_finite() && r.y.is_finite()).then_some(SeedMark {
                y: m.y - r.y,
                censored: m.censored || r.censored,
            })
        })
        .collect()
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

/// How a sweep's cells are laid out: the x axis and one panel per combination of the other
/// axes' values.
struct Layout {
    /// The x axis's key (None: a sweep without axes).
    xkey: Option<String>,
    /// Its values and their x positions.
    xpos: Vec<(String, f64)>,
    /// The axes of the small multiples, one combination of their values per panel.
    combos: Vec<Vec<(String, String)>>,
    /// The other axes (those with more than one value).
    rest: Vec<String>,
}

impl Layout {
    fn of(cells: &[Arm]) -> Layout {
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
            .max_by_key(|k| axis_positions(cells, k).len())
            .cloned();
        // Axes of one value (fixed settings) make no panels.
        let rest: Vec<String> = keys
            .iter()
            .filter(|k| Some(*k) != xkey.as_ref() && axis_positions(cells, k).len() > 1)
            .cloned()
            .collect();
        let xpos = match &xkey {
            Some(k) => axis_positions(cells, k),
            None => vec![("(no axis)".into(), 0.0)],
        };
        let mut combos: Vec<Vec<(String, String)>> = Vec::new();
        for a in cells {
            let c: Vec<(String, String)> = rest
                .iter()
                .map(|k| (k.clone(), a.params.get(k).cloned().unwrap_or_default()))
                .collect();
            if !combos.contains(&c) {
                combos.push(c);
            }
        }
        Layout {
            xkey,
            xpos,
            combos,
            rest,
        }
    }
}

/// One panel's points of a sweep (one per x value the combination has a cell at) and, for a
/// claim, their pass rates; and whether any point has a finite summary.
fn combo_points(
    in_combo: &[&Arm],
    layout: &Layout,
    (name, kind): (&str, Kind),
    censored: bool,
    bootstrap: &Bootstrap,
) -> (Vec<Point>, Vec<Point>, bool) {
    let mut any = false;
    let mut points = Vec::new();
    let mut passes = Vec::new();
    for (val, x) in &layout.xpos {
        let Some(a) = in_combo.iter().find(|a| {
            layout
                .xkey
                .as_ref()
                .is_none_or(|k| a.params.get(k) == Some(val))
        }) else {
            continue;
        };
        let xs: Vec<f64> = compare::values(a, name, kind)
            .into_iter()
            .map(|v| v.1)
            .collect();
        let (lo, hi, mean) = if censored {
            (f64::NAN, f64::NAN, stats::median(&xs))
        } else {
            let (lo, hi) = bootstrap.mean_ci(&xs);
            (lo, hi, stats::mean(&xs))
        };
        any |= mean.is_finite();
        points.push(Point {
            x: *x,
            mean,
            lo,
            hi,
            highlight: false,
            seeds: seed_marks(a, name, kind),
        });
        if kind == Kind::Claim {
            let passed = a
                .seeds
                .iter()
                .filter(|s| s.ok && s.claims.get(name).is_some_and(|c| c.passed))
                .count();
            passes.push(pass_point(*x, passed, a.seeds.len(), false));
        }
    }
    (points, passes, any)
}

/// A sweep figure's caption: what is drawn against which axis, and how it is summarised.
fn sweep_caption(what: &str, against: &str, censored: bool, bootstrap: &Bootstrap) -> String {
    if censored {
        format!("{what} vs {against}: median over seeds (censored values: no mean, no interval)")
    } else {
        format!(
            "{what} vs {against}: mean over seeds, 95% bootstrap CI ({} resamples, seed {})",
            bootstrap.resamples, bootstrap.seed
        )
    }
}

/// A sweep figure's key: the claim's words and threshold, the marks, the pass rates' interval.
fn sweep_key(name: &str, kind: Kind, spec: Option<&ClaimSpec>, censored: bool) -> Vec<String> {
    let what = match kind {
        Kind::Claim => format!("claim {name}"),
        Kind::Metric => name.to_string(),
    };
    let mut key = Vec::new();
    if let (Kind::Claim, Some(s)) = (kind, spec) {
        key.extend(claim_key(name, s));
    }
    key.push(marks_key(censored, &what));
    if kind == Kind::Claim {
        key.push(PASS_KEY.into());
    }
    key
}

/// The figure of one claim or metric of a sweep (None when no cell measured it): per panel the
/// cells' summaries with their seeds, the value panels on one shared y axis; a claim's pass
/// rates with Wilson intervals under them.
fn sweep_grid(
    cells: &[Arm],
    name: &str,
    kind: Kind,
    layout: &Layout,
    bootstrap: &Bootstrap,
) -> Option<GridFigure> {
    let spec = cells.iter().find_map(|a| a.claim_specs.get(name));
    let what = match kind {
        Kind::Claim => format!("claim {name}"),
        Kind::Metric => name.to_string(),
    };
    let quantity = match (kind, spec) {
        (Kind::Claim, Some(s)) => s.quantity_of(name),
        (Kind::Claim, None) => format!("claim {name} value"),
        (Kind::Metric, _) => name.to_string(),
    };
    // As in `compare`: a claim censored on some seed of some cell is drawn by its medians,
    // without intervals (a mean of bounds is no estimate).
    let censored = kind == Kind::Claim
        && cells.iter().any(|a| {
            a.seeds
                .iter()
                .any(|s| s.ok && s.claims.get(name).is_some_and(|c| c.censored))
        });
    let xlabel = layout.xkey.clone().unwrap_or_else(|| "(no axis)".into());
    let ticks: Vec<(f64, String)> = layout.xpos.iter().map(|(v, x)| (*x, v.clone())).collect();
    let mut any = false;
    let mut columns = Vec::new();
    for combo in &layout.combos {
        let in_combo: Vec<&Arm> = cells
            .iter()
            .filter(|a| combo.iter().all(|(k, v)| a.params.get(k) == Some(v)))
            .collect();
        let (points, passes, measured) =
            combo_points(&in_combo, layout, (name, kind), censored, bootstrap);
        any |= measured;
        let title = if combo.is_empty() {
            what.clone()
        } else {
            combo
                .iter()
                .map(|(k, v)| format!("{k}={v}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let mut stack = vec![IntervalPanel {
            title: title.clone(),
            xlabel: xlabel.clone(),
            ylabel: quantity.clone(),
            ticks: ticks.clone(),
            points,
            threshold: if kind == Kind::Claim {
                spec.map(|s| s.threshold)
            } else {
                None
            },
            zero_line: false,
            yscale: None,
        }];
        if kind == Kind::Claim {
            stack.push(IntervalPanel {
                title: if combo.is_empty() {
                    "pass rate over seeds".to_string()
                } else {
                    format!("{title}: pass rate")
                },
                xlabel: xlabel.clone(),
                ylabel: "pass rate".into(),
                ticks: ticks.clone(),
                points: passes,
                threshold: None,
                zero_line: false,
                yscale: Some(YScale::fixed(-0.05, 1.05)),
            });
        }
        columns.push(stack);
    }
    if !any {
        return None;
    }
    // Small multiples share their value axis, so panels compare at a glance.
    let shared = YScale::of(columns.iter().flat_map(|c| c[0].values()));
    for c in &mut columns {
        c[0].yscale = Some(shared);
    }
    let against = layout.xkey.as_deref().unwrap_or("the sweep");
    Some(GridFigure {
        caption: sweep_caption(&what, against, censored, bootstrap),
        key: sweep_key(name, kind, spec, censored),
        columns,
    })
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
    let mut layout = Layout::of(&cells);
    if layout.combos.len() > MAX_PANELS {
        rep.skipped.push((
            "panels".into(),
            format!(
                "{} combinations of {}; drawn: the first {MAX_PANELS}",
                layout.combos.len(),
                layout.rest.join(", ")
            ),
        ));
        layout.combos.truncate(MAX_PANELS);
    }
    for (name, kind) in &quantities {
        let stem = match kind {
            Kind::Claim => format!("sweep_claim_{}", safe(name)),
            Kind::Metric => format!("sweep_{}", safe(name)),
        };
        let Some(fig) = sweep_grid(&cells, name, *kind, &layout, &opts.bootstrap) else {
            let what = match kind {
                Kind::Claim => format!("claim {name}"),
                Kind::Metric => name.clone(),
            };
            rep.skipped
                .push((stem, format!("no cell measured {what} (no finite value)")));
            continue;
        };
        let files = render(&fig, &stem, &out)?;
        rep.drawn.push(stem);
        rep.files.extend(files);
    }
    Ok(rep)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::compare::arms::{ArmKind, SeedClaim, SeedResult};
    use crate::experiment::Comparison;

    /// A cell of a sweep over `k` with claim `C` (passes at `<= 1`) and metric `m` per seed.
    fn cell(k: &str, v: &str, values: &[f64]) -> Arm {
        let spec = ClaimSpec {
            description: "value within {tolerance} of it (budget {threshold})".into(),
            threshold: 1.0,
            comparison: Comparison::Le,
            paper: None,
            metric: None,
            quantity: Some("error [rad]".into()),
        };
        Arm {
            label: format!("{k}={v}"),
            kind: ArmKind::Cell,
            source: PathBuf::from("s"),
            experiment: "e".into(),
            cell: format!("{k}={v}"),
            params: [(k.to_string(), v.to_string())].into(),
            seeds: values
                .iter()
                .enumerate()
                .map(|(i, &y)| SeedResult {
                    seed: i as u64,
                    ok: true,
                    metrics: [("m".to_string(), y)].into(),
                    claims: [(
                        "C".to_string(),
                        SeedClaim {
                            value: y,
                            passed: y <= 1.0,
                            censored: false,
                        },
                    )]
                    .into(),
                })
                .collect(),
            claim_specs: [("C".to_string(), spec)].into(),
            inputs: Vec::new(),
            crate_version: String::new(),
        }
    }

    #[test]
    fn a_range_over_two_decades_is_drawn_on_a_log_axis() {
        let s = YScale::of([1e-6, 0.02, 0.6].into_iter());
        assert!(s.log && s.lo < 1e-6 && s.hi > 0.6, "{s:?}");
        let ticks = YAxis(s).log_ticks();
        assert!(ticks.contains(&1e-6) && ticks.contains(&0.1), "{ticks:?}");
        assert_eq!(log_tick(1e-6), "1e-6");
        assert_eq!(log_tick(0.01), "0.01");
        assert_eq!(log_tick(2e5), "2e5");
        // Under two decades, or any value at or below zero: linear.
        assert!(!YScale::of([0.01, 0.99].into_iter()).log);
        assert!(!YScale::of([0.0, 1e-6, 0.6].into_iter()).log);
        assert!(!YScale::of([-1.0, 100.0].into_iter()).log);
        // Non-finite values are ignored; none at all is a unit range.
        assert!(YScale::of([f64::NAN, 1e-9, 1.0, f64::INFINITY].into_iter()).log);
        let empty = YScale::of(std::iter::empty());
        assert!(!empty.log && empty.lo < empty.hi);
        // Extreme exponents stay drawable.
        let s = YScale::of([1e-320, 1e300].into_iter());
        assert!(s.lo > 0.0 && s.hi.is_finite(), "{s:?}");
        assert!(!YAxis(s).log_ticks().is_empty() && YAxis(s).log_ticks().len() <= 9);
    }

    #[test]
    fn long_titles_wrap_to_the_width_without_losing_a_word() {
        let t = "claim C4a vs agent.select.starts: mean over seeds, 95% bootstrap CI (10000 resamples, seed 0) with_an_unbreakable_word_longer_than_any_line_at_all";
        let lines = wrap(t, 30);
        assert!(
            lines.len() > 3 && lines.iter().all(|l| l.chars().count() <= 30),
            "{lines:?}"
        );
        assert_eq!(lines.concat().replace(' ', ""), t.replace(' ', ""));
        let fig = GridFigure {
            caption: t.repeat(3),
            columns: Vec::new(),
            key: vec![t.into()],
        };
        let n = chars_in(fig.width() - 40, CAPTION);
        assert!(fig.caption_lines().iter().all(|l| l.chars().count() <= n));
        assert!(fig.key_lines().len() >= 2);
    }

    #[test]
    fn sweep_panels_share_their_value_axis_and_show_seeds_and_wilson_intervals() {
        // Two panels (b = 0, 1) of two x values each, one of them ten times the other's range.
        let cells = vec![
            cell_ab("1", "0", &[0.1, 0.2, 0.3]),
            cell_ab("2", "0", &[0.2, 0.3, 0.4]),
            cell_ab("1", "1", &[1.0, 2.0, 3.0]),
            cell_ab("2", "1", &[2.0, 3.0, 4.0]),
        ];
        let layout = Layout::of(&cells);
        assert_eq!(layout.combos.len(), 2);
        let fig = sweep_grid(&cells, "C", Kind::Claim, &layout, &Bootstrap::default()).unwrap();
        assert_eq!(fig.columns.len(), 2);
        let (a, b) = (fig.columns[0][0].scale(), fig.columns[1][0].scale());
        assert_eq!(a, b, "shared y axis");
        assert!(a.lo <= 0.1 && a.hi >= 4.0);
        // The y label is the claim's quantity; each point carries its three seeds.
        assert_eq!(fig.columns[0][0].ylabel, "error [rad]");
        assert!(fig.columns[1][0].points.iter().all(|p| p.seeds.len() == 3));
        assert_eq!(fig.columns[1][0].points[0].seeds[2].y, 3.0);
        // Pass rates: 1/3 passes at (x=1, b=1) (1.0 <= 1): Wilson's interval around it.
        let pass = &fig.columns[1][1].points[0];
        assert!((pass.mean - 1.0 / 3.0).abs() < 1e-12);
        assert_eq!((pass.lo, pass.hi), stats::wilson_interval(1, 3));
        // The key says what the placeholders stand for and what the marks are.
        let key = fig.key.join("\n");
        assert!(
            key.contains("C: value within `tolerance` of it (budget 1)"),
            "{key}"
        );
        assert!(
            key.contains("Wilson") && key.contains("small circles: seeds"),
            "{key}"
        );
    }

    fn cell_ab(a: &str, b: &str, values: &[f64]) -> Arm {
        let mut c = cell("a", a, values);
        c.params.insert("b".into(), b.into());
        c.label = format!("a={a},b={b}");
        c
    }

    #[test]
    fn compare_draws_each_pairs_difference_around_zero() {
        let arms = vec![
            cell("k", "1", &[1.0, 2.0, 3.0]),
            cell("k", "2", &[1.5, 2.0, 4.0]),
        ];
        let opts = compare::CompareOptions {
            against: Some("k=1".into()),
            metrics: vec!["m".into()],
            ..Default::default()
        };
        let r = compare::compare_arms(arms.clone(), &opts).unwrap();
        let rows: Vec<&Row> = r.rows.iter().filter(|row| row.metric == "m").collect();
        let fig = compare_grid(&rows, &arms).unwrap();
        let stack = &fig.columns[0];
        assert_eq!(stack.len(), 2, "a metric: value and difference");
        let diff = &stack[1];
        assert!(diff.zero_line && diff.threshold.is_none());
        assert_eq!(diff.points.len(), 1);
        let ys: Vec<f64> = diff.points[0].seeds.iter().map(|s| s.y).collect();
        assert_eq!(ys, vec![0.5, 0.0, 1.0]);
        assert!((diff.points[0].mean - 0.5).abs() < 1e-12);
        assert!(
            fig.key.iter().any(|l| l.contains("paired: Wilcoxon p = ")),
            "{:?}",
            fig.key
        );
    }
}
