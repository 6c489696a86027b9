//! What the figures share: the font, colours, panels of lines, colour bars, and the `Figure`
//! contract with its SVG + PNG rendering.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

use crate::experiment::{write_file, ExperimentError, Result};

/// A drawing error: plotters' errors are generic over the backend (SVG, bitmap), so a figure
/// drawn on either returns this.
#[derive(Debug)]
pub struct DrawError(Box<dyn std::error::Error + Send + Sync>);

impl std::fmt::Display for DrawError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}

impl std::error::Error for DrawError {}

pub(super) type R = std::result::Result<(), DrawError>;

/// `?` for the backends' errors: into a [`DrawError`].
pub(super) trait Str<T> {
    fn s(self) -> std::result::Result<T, DrawError>;
}
impl<T, E: std::error::Error + Send + Sync + 'static> Str<T> for std::result::Result<T, E> {
    fn s(self) -> std::result::Result<T, DrawError> {
        self.map_err(|e| DrawError(Box::new(e)))
    }
}

pub(super) const FONT: &str = "sans-serif";

/// Candidate font files, in order (after `$SENSORIMOTOR_FONT`).
pub const FONT_CANDIDATES: [&str; 5] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
];

/// No usable TrueType font among `$SENSORIMOTOR_FONT` and [`FONT_CANDIDATES`].
#[derive(Debug, Clone, thiserror::Error)]
#[error(
    "no usable TrueType font found (tried $SENSORIMOTOR_FONT and {}); install one (`apt-get install fonts-dejavu-core`) or set SENSORIMOTOR_FONT=/path/to/font.ttf",
    FONT_CANDIDATES.join(", ")
)]
pub struct NoFontError;

/// Registers the TrueType font plotters draws text with (once per process).
pub fn ensure_font() -> Result<()> {
    static DONE: OnceLock<std::result::Result<PathBuf, NoFontError>> = OnceLock::new();
    let r = DONE.get_or_init(|| {
        let mut paths: Vec<PathBuf> = Vec::new();
        if let Ok(p) = std::env::var("SENSORIMOTOR_FONT") {
            paths.push(PathBuf::from(p));
        }
        paths.extend(FONT_CANDIDATES.iter().map(PathBuf::from));
        for p in &paths {
            if let Ok(bytes) = std::fs::read(p) {
                // plotters keeps fonts for the whole process: leaking the bytes once is intended.
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                let ok = ["sans-serif", "serif", "monospace"]
                    .iter()
                    .all(|f| plotters::style::register_font(f, FontStyle::Normal, bytes).is_ok());
                if ok {
                    return Ok(p.clone());
                }
            }
        }
        Err(NoFontError)
    });
    r.as_ref()
        .map(|_| ())
        .map_err(|e| ExperimentError::NoFont(e.clone()))
}

pub(super) const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

pub(super) fn pick(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// Viridis-like colour map on `[0, 1]` (piecewise linear through 6 viridis samples).
pub fn viridis(t: f64) -> RGBColor {
    const P: [(f64, f64, f64); 6] = [
        (68.0, 1.0, 84.0),
        (65.0, 68.0, 135.0),
        (42.0, 120.0, 142.0),
        (34.0, 168.0, 132.0),
        (122.0, 209.0, 81.0),
        (253.0, 231.0, 37.0),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (P.len() - 1) as f64;
    let i = (x.floor() as usize).min(P.len() - 2);
    let f = x - i as f64;
    let l = |a: f64, b: f64| (a + (b - a) * f).round() as u8;
    RGBColor(
        l(P[i].0, P[i + 1].0),
        l(P[i].1, P[i + 1].1),
        l(P[i].2, P[i + 1].2),
    )
}

/// White → dark blue on `[0, 1]` (for normalised ARD weights).
pub(super) fn blues(t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let l = |a: f64, b: f64| (a + (b - a) * t).round() as u8;
    RGBColor(l(247.0, 8.0), l(251.0, 48.0), l(255.0, 107.0))
}

/// The finite values' span, padded by 5% on each side, as a [`bounded`] axis range.
pub(super) fn range<'a>(xs: impl Iterator<Item = &'a f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &x in xs {
        if x.is_finite() {
            lo = lo.min(x);
            hi = hi.max(x);
        }
    }
    if lo > hi {
        return (0.0, 1.0);
    }
    let (lo, hi) = bounded((lo, hi));
    if lo == hi {
        return bounded((lo - 0.5, hi + 0.5));
    }
    let pad = 0.05 * (hi - lo);
    bounded((lo - pad, hi + pad))
}

/// The largest magnitude an axis reaches. plotters' tick search divides the range's ends by
/// ever finer tick spacings; near `f64::MAX` (or over a span that overflows to infinity) those
/// quotients become infinite or NaN and the search never ends. Data beyond this bound is drawn
/// at the axis's edge.
pub(super) const AXIS_LIMIT: f64 = 1e300;

/// Smallest width of an axis, relative to its largest magnitude: below it, consecutive ticks
/// would not be distinct `f64`s.
const AXIS_MIN_RELATIVE_WIDTH: f64 = 1e-9;

/// An axis range plotters can draw in bounded time, whatever the data: ordered, finite, within
/// [`AXIS_LIMIT`], and at least [`AXIS_MIN_RELATIVE_WIDTH`] of its magnitude wide (widened
/// about its middle if narrower). Every figure's axes and colour bars go through it.
pub(super) fn bounded((lo, hi): (f64, f64)) -> (f64, f64) {
    let clamp = |v: f64| {
        if v.is_nan() {
            0.0
        } else {
            v.clamp(-AXIS_LIMIT, AXIS_LIMIT)
        }
    };
    let (lo, hi) = (clamp(lo.min(hi)), clamp(hi.max(lo)));
    let min_width = (lo.abs().max(hi.abs()) * AXIS_MIN_RELATIVE_WIDTH).max(1e-300);
    if hi - lo >= min_width {
        return (lo, hi);
    }
    let mid = lo / 2.0 + hi / 2.0;
    (mid - min_width / 2.0, mid + min_width / 2.0)
}

/// Splits a polyline at non-finite points.
pub(super) fn segments(xs: &[f64], ys: &[f64]) -> Vec<Vec<(f64, f64)>> {
    let mut out = vec![];
    let mut cur = vec![];
    for (x, y) in xs.iter().zip(ys) {
        if x.is_finite() && y.is_finite() {
            cur.push((*x, *y));
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// Contiguous spans of `x` where `mask` holds.
pub(super) fn spans(x: &[f64], mask: &[bool]) -> Vec<(f64, f64)> {
    let mut out = vec![];
    let mut start: Option<usize> = None;
    for i in 0..x.len() {
        match (mask[i], start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                out.push((x[s], x[i]));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        out.push((x[s], x[x.len() - 1]));
    }
    out
}

pub(super) struct Line {
    pub(super) label: String,
    pub(super) x: Vec<f64>,
    pub(super) y: Vec<f64>,
    pub(super) color: RGBColor,
    pub(super) dashed: bool,
}

/// A shaded band between two series over the same `x` (a tolerance around a target).
pub(super) struct Band {
    pub(super) label: String,
    pub(super) x: Vec<f64>,
    pub(super) lo: Vec<f64>,
    pub(super) hi: Vec<f64>,
    pub(super) color: RGBAColor,
}

/// Marked points (where a joint settled), with their legend text.
pub(super) struct Marks {
    pub(super) label: String,
    pub(super) at: Vec<(f64, f64)>,
    pub(super) color: RGBColor,
}

pub(super) struct Panel {
    pub(super) title: String,
    pub(super) xlabel: String,
    pub(super) ylabel: String,
    pub(super) lines: Vec<Line>,
    pub(super) shade: Vec<(f64, f64)>,
    pub(super) shade_color: RGBAColor,
    pub(super) yrange: Option<(f64, f64)>,
    pub(super) bands: Vec<Band>,
    pub(super) marks: Vec<Marks>,
    /// Draw the legend of the labelled series (off on all but one of a grid's panels).
    pub(super) legend: bool,
}

impl Default for Panel {
    fn default() -> Self {
        Panel {
            title: String::new(),
            xlabel: String::new(),
            ylabel: String::new(),
            lines: vec![],
            shade: vec![],
            shade_color: WHITE.mix(0.0),
            yrange: None,
            bands: vec![],
            marks: vec![],
            legend: true,
        }
    }
}

impl Default for Line {
    fn default() -> Self {
        Line {
            label: String::new(),
            x: vec![],
            y: vec![],
            color: BLACK,
            dashed: false,
        }
    }
}

/// Tick labels for an axis over `lo..hi`: as many decimals as the span needs, scientific
/// notation for large or tiny magnitudes, and never "-0" (a tick a rounding error below zero).
pub(super) fn tick_label(lo: f64, hi: f64) -> impl Fn(&f64) -> String {
    let span = (hi - lo).abs();
    let mag = lo.abs().max(hi.abs());
    let scientific = mag >= 1e5 || (mag > 0.0 && mag < 1e-3) || span < 1e-4 * mag;
    let decimals = if span > 0.0 {
        (2.0 - span.log10().floor()).clamp(0.0, 8.0) as usize
    } else {
        2
    };
    move |v: &f64| {
        if v.abs() <= span * 1e-9 {
            return "0".into();
        }
        if scientific {
            format!("{v:.2e}")
        } else {
            let s = format!("{v:.decimals$}");
            let s = if s.contains('.') {
                s.trim_end_matches('0').trim_end_matches('.').to_string()
            } else {
                s
            };
            if s == "-0" {
                "0".into()
            } else {
                s
            }
        }
    }
}

pub(super) fn draw_panel<DB: DrawingBackend<ErrorType: 'static>>(
    area: &DrawingArea<DB, Shift>,
    p: &Panel,
) -> R {
    let (x0, x1) = range(p.lines.iter().flat_map(|l| l.x.iter()));
    let (y0, y1) = bounded(p.yrange.unwrap_or_else(|| {
        range(
            p.lines
                .iter()
                .flat_map(|l| l.y.iter())
                .chain(p.bands.iter().flat_map(|b| b.lo.iter().chain(&b.hi))),
        )
    }));
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, (FONT, 18))
        .margin(8)
        .x_label_area_size(if p.xlabel.is_empty() { 28 } else { 44 })
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .s()?;
    let (fx, fy) = (tick_label(x0, x1), tick_label(y0, y1));
    chart
        .configure_mesh()
        .x_desc(p.xlabel.as_str())
        .y_desc(p.ylabel.as_str())
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 15))
        .draw()
        .s()?;
    let sc = p.shade_color;
    chart
        .draw_series(
            p.shade
                .iter()
                .map(|&(a, b)| Rectangle::new([(a, y0), (b, y1)], sc.filled())),
        )
        .s()?;
    let mut labelled = false;
    for b in &p.bands {
        let c = b.color;
        let hi = segments(&b.x, &b.hi);
        let lo = segments(&b.x, &b.lo);
        for (k, (h, l)) in hi.into_iter().zip(lo).enumerate() {
            let mut poly = h;
            poly.extend(l.into_iter().rev());
            let anno = chart
                .draw_series(std::iter::once(Polygon::new(poly, c.filled())))
                .s()?;
            if k == 0 && !b.label.is_empty() {
                labelled = true;
                anno.label(b.label.clone()).legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 24, y + 5)], c.filled())
                });
            }
        }
    }
    for l in &p.lines {
        let c = l.color;
        let style = ShapeStyle::from(&c).stroke_width(2);
        for (k, seg) in segments(&l.x, &l.y).into_iter().enumerate() {
            let anno = if l.dashed {
                chart
                    .draw_series(DashedLineSeries::new(seg, 8, 5, style))
                    .s()?
            } else {
                chart.draw_series(LineSeries::new(seg, style)).s()?
            };
            if k == 0 && !l.label.is_empty() {
                labelled = true;
                let anno = anno.label(l.label.clone());
                if l.dashed {
                    anno.legend(move |(x, y)| {
                        DashedPathElement::new(vec![(x, y), (x + 24, y)], 6, 3, c.stroke_width(2))
                    });
                } else {
                    anno.legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(2))
                    });
                }
            }
        }
    }
    for m in &p.marks {
        let c = m.color;
        let pts = m.at.iter().filter(|p| p.0.is_finite() && p.1.is_finite());
        let anno = chart
            .draw_series(pts.map(|&p| TriangleMarker::new(p, 7, c.filled())))
            .s()?;
        if !m.label.is_empty() && !m.at.is_empty() {
            labelled = true;
            anno.label(m.label.clone())
                .legend(move |(x, y)| TriangleMarker::new((x + 12, y), 6, c.filled()));
        }
    }
    if labelled && p.legend {
        chart
            .configure_series_labels()
            .label_font((FONT, 13))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .s()?;
    }
    Ok(())
}

pub(super) fn draw_colorbar<DB: DrawingBackend<ErrorType: 'static>>(
    area: &DrawingArea<DB, Shift>,
    lo: f64,
    hi: f64,
    label: &str,
    cmap: fn(f64) -> RGBColor,
) -> R {
    let (lo, hi) = bounded(if lo < hi {
        (lo, hi)
    } else {
        (lo - 0.5, lo + 0.5)
    });
    let mut chart = ChartBuilder::on(area)
        .margin_top(40)
        .margin_bottom(50)
        .margin_right(10)
        .y_label_area_size(84)
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .s()?;
    let ticks = tick_label(lo, hi);
    chart
        .configure_mesh()
        .disable_x_mesh()
        .disable_x_axis()
        .y_desc(label)
        .y_label_formatter(&ticks)
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 14))
        .draw()
        .s()?;
    let n = 100;
    chart
        .draw_series((0..n).map(|i| {
            let a = lo + (hi - lo) * i as f64 / n as f64;
            let b = lo + (hi - lo) * (i + 1) as f64 / n as f64;
            Rectangle::new(
                [(0.0, a), (1.0, b)],
                cmap((i as f64 + 0.5) / n as f64).filled(),
            )
        }))
        .s()?;
    Ok(())
}

/// What a legend entry shows.
#[derive(Clone, Copy)]
pub(super) enum Glyph {
    /// A line of this colour and width.
    Line(RGBColor, u32),
    /// A filled triangle (a start).
    Triangle(RGBColor),
    /// A cross (an end).
    Cross(RGBColor),
    /// A filled circle with a black ring (a marked point: a minimum, a goal).
    Ring(RGBColor),
}

/// Draws `glyph` centred at `(x, y)` in pixels.
pub(super) fn draw_glyph<DB: DrawingBackend<ErrorType: 'static>>(
    area: &DrawingArea<DB, Shift>,
    glyph: Glyph,
    (x, y): (i32, i32),
) -> R {
    match glyph {
        Glyph::Line(c, w) => area
            .draw(&PathElement::new(
                vec![(x - 12, y), (x + 12, y)],
                c.stroke_width(w),
            ))
            .s(),
        Glyph::Triangle(c) => area.draw(&TriangleMarker::new((x, y), 8, c.filled())).s(),
        Glyph::Cross(c) => area.draw(&Cross::new((x, y), 7, c.stroke_width(3))).s(),
        Glyph::Ring(c) => {
            area.draw(&Circle::new((x, y), 8, BLACK.filled())).s()?;
            area.draw(&Circle::new((x, y), 6, c.filled())).s()
        }
    }
}

/// A legend as rows of entries in its own strip (under a chart, so it covers no data).
pub(super) fn draw_legend_strip<DB: DrawingBackend<ErrorType: 'static>>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(Glyph, String)],
) -> R {
    let width = area.dim_in_pixel().0 as i32;
    let (mut x, mut y) = (70, 14);
    for (glyph, text) in entries {
        let w = 44 + 8 * text.chars().count() as i32;
        if x > 70 && x + w > width {
            (x, y) = (70, y + 24);
        }
        draw_glyph(area, *glyph, (x, y))?;
        area.draw(&Text::new(
            text.clone(),
            (x + 18, y - 8),
            (FONT, 15).into_font(),
        ))
        .s()?;
        x += w;
    }
    Ok(())
}

/// A figure that can be drawn on any plotters backend.
pub(super) trait Figure {
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend<ErrorType: 'static>>(&self, root: &DrawingArea<DB, Shift>) -> R;
}

pub(super) fn render(fig: &impl Figure, name: &str, out: &Path) -> Result<Vec<PathBuf>> {
    let (w, h) = fig.size();
    let err = |source: DrawError| ExperimentError::Plot {
        figure: name.to_string(),
        source,
    };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        root.fill(&WHITE).s().map_err(err)?;
        fig.draw(&root).map_err(err)?;
        root.present().s().map_err(err)?;
    }
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        root.fill(&WHITE).s().map_err(err)?;
        fig.draw(&root).map_err(err)?;
        root.present().s().map_err(err)?;
    }
    let mut png = Vec::new();
    {
        use image::ImageEncoder;
        image::codecs::png::PngEncoder::new(&mut png)
            .write_image(&rgb, w, h, image::ColorType::Rgb8)
            .s()
            .map_err(err)?;
    }
    let svg_path = out.join(format!("{name}.svg"));
    let png_path = out.join(format!("{name}.png"));
    write_file(&svg_path, svg.as_bytes())?;
    write_file(&png_path, &png)?;
    Ok(vec![svg_path, png_path])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spans_and_segments() {
        let x = [0.0, 1.0, 2.0, 3.0, 4.0];
        assert_eq!(
            spans(&x, &[false, true, true, false, true]),
            vec![(1.0, 3.0), (4.0, 4.0)]
        );
        let s = segments(&x, &[1.0, f64::NAN, 2.0, 3.0, 4.0]);
        assert_eq!(s.len(), 2);
        assert_eq!(s[1].len(), 3);
    }

    #[test]
    fn colour_maps_are_bounded() {
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
        assert_eq!(viridis(f64::NAN), viridis(0.0));
        assert_eq!(blues(2.0), blues(1.0));
    }

    #[test]
    fn bounded_axes_tick_in_bounded_time() {
        use plotters::coord::ranged1d::Ranged;
        use plotters::coord::types::RangedCoordf64;
        let m = f64::MAX;
        let cases = [
            (0.0, 1.7e308),
            (-1e308, 1e308),
            (-m, m),
            (m, m),
            (1e308, 1e308),
            (1e300, 1e300 * (1.0 + 1e-15)),
            (-5e-324, 5e-324),
            (f64::NAN, 1.0),
            (2.0, 1.0),
            (f64::NEG_INFINITY, f64::INFINITY),
        ];
        for (lo, hi) in cases {
            let (a, b) = bounded((lo, hi));
            assert!(
                a.is_finite() && b.is_finite() && a < b,
                "{lo}..{hi} -> {a}..{b}"
            );
            assert!((b - a).is_finite() && a.abs().max(b.abs()) <= 1.01 * AXIS_LIMIT);
            // plotters' tick search over the range, on a thread: a range it cannot tick spins.
            let (tx, rx) = std::sync::mpsc::channel();
            std::thread::spawn(move || {
                let axis = RangedCoordf64::from(a..b);
                let n = [10, 100, 1000]
                    .map(|k| axis.key_points(k).len())
                    .iter()
                    .sum::<usize>();
                tx.send(n).ok();
            });
            let n = rx
                .recv_timeout(std::time::Duration::from_secs(10))
                .unwrap_or_else(|_| panic!("ticks of {a}..{b} (from {lo}..{hi}) did not finish"));
            assert!(n > 0, "{lo}..{hi}: no ticks");
        }
        // Data spans within the bound are kept as they are.
        assert_eq!(bounded((-2.0, 3.0)), (-2.0, 3.0));
        let (lo, hi) = range([0.0, 1.7e308].iter());
        assert!(lo < 0.0 && hi <= AXIS_LIMIT * 1.01);
    }
}
