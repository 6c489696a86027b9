//! `plot`: the paper's figures (Figs. 3-8) from a run directory's CSVs, as SVG and PNG.
//!
//! Drawn with `plotters` (SVG backend + bitmap backend, PNG encoded with `image`). Text goes
//! through plotters' `ab_glyph` feature with a TrueType font read at run time
//! (`$SENSORIMOTOR_FONT`, else Debian's `fonts-dejavu-core` `DejaVuSans.ttf`, else a few common
//! paths), so the build needs no system font library (fontconfig/freetype) and the binary embeds
//! no font. A figure whose CSV is absent is skipped; the report says which were drawn.
//! The CSV formats are in `docs/FORMATS.md`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::table::Csv;
use super::{write_file, ExperimentError, Result};

type R = std::result::Result<(), String>;

trait Str<T> {
    fn s(self) -> std::result::Result<T, String>;
}
impl<T, E: std::fmt::Display> Str<T> for std::result::Result<T, E> {
    fn s(self) -> std::result::Result<T, String> {
        self.map_err(|e| e.to_string())
    }
}

const FONT: &str = "sans-serif";

/// Candidate font files, in order (after `$SENSORIMOTOR_FONT`).
pub const FONT_CANDIDATES: [&str; 5] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
];

/// Registers the TrueType font plotters draws text with (once per process).
pub fn ensure_font() -> Result<()> {
    static DONE: OnceLock<std::result::Result<String, String>> = OnceLock::new();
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
                    return Ok(p.display().to_string());
                }
            }
        }
        Err(format!(
            "no usable TrueType font found (tried $SENSORIMOTOR_FONT and {}); install one (`apt-get install fonts-dejavu-core`) or set SENSORIMOTOR_FONT=/path/to/font.ttf",
            FONT_CANDIDATES.join(", ")
        ))
    });
    r.as_ref().map(|_| ()).map_err(|m| ExperimentError::Plot {
        figure: "font".into(),
        message: m.clone(),
    })
}

/// Options of `sensorimotor plot`.
#[derive(Debug, Clone, Default)]
pub struct PlotOptions {
    /// Which seed's CSVs to draw (default: the lowest seed in the run).
    pub seed: Option<u64>,
    /// Output directory (default: `<csv dir>/figures`).
    pub out: Option<PathBuf>,
    /// Joint for Fig. 8 (default: the first `q.` column of `tree.csv`).
    pub joint: Option<String>,
}

/// What `plot` drew.
#[derive(Debug, Clone, Default)]
pub struct PlotReport {
    /// The directory the CSVs were read from.
    pub data_dir: PathBuf,
    /// Files written (SVG and PNG per figure).
    pub files: Vec<PathBuf>,
    /// Figures drawn.
    pub drawn: Vec<String>,
    /// Figures skipped, with why.
    pub skipped: Vec<(String, String)>,
}

const PALETTE: [RGBColor; 10] = [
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

fn pick(i: usize) -> RGBColor {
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
fn blues(t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let l = |a: f64, b: f64| (a + (b - a) * t).round() as u8;
    RGBColor(l(247.0, 8.0), l(251.0, 48.0), l(255.0, 107.0))
}

fn range<'a>(xs: impl Iterator<Item = &'a f64>) -> (f64, f64) {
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
    if lo == hi {
        return (lo - 0.5, hi + 0.5);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

/// Splits a polyline at non-finite points.
fn segments(xs: &[f64], ys: &[f64]) -> Vec<Vec<(f64, f64)>> {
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
fn spans(x: &[f64], mask: &[bool]) -> Vec<(f64, f64)> {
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

struct Line {
    label: String,
    x: Vec<f64>,
    y: Vec<f64>,
    color: RGBColor,
    dashed: bool,
}

struct Panel<'a> {
    title: String,
    xlabel: &'a str,
    ylabel: &'a str,
    lines: Vec<Line>,
    shade: Vec<(f64, f64)>,
    shade_color: RGBAColor,
    yrange: Option<(f64, f64)>,
}

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel) -> R {
    let (x0, x1) = range(p.lines.iter().flat_map(|l| l.x.iter()));
    let (y0, y1) = p
        .yrange
        .unwrap_or_else(|| range(p.lines.iter().flat_map(|l| l.y.iter())));
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, (FONT, 20))
        .margin(8)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)
        .s()?;
    chart
        .configure_mesh()
        .x_desc(p.xlabel)
        .y_desc(p.ylabel)
        .label_style((FONT, 13))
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
    if labelled {
        chart
            .configure_series_labels()
            .label_font((FONT, 12))
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .s()?;
    }
    Ok(())
}

fn draw_colorbar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    lo: f64,
    hi: f64,
    label: &str,
    cmap: fn(f64) -> RGBColor,
) -> R {
    let (lo, hi) = if lo < hi {
        (lo, hi)
    } else {
        (lo - 0.5, lo + 0.5)
    };
    let mut chart = ChartBuilder::on(area)
        .margin_top(40)
        .margin_bottom(50)
        .margin_right(10)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .s()?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .disable_x_axis()
        .y_desc(label)
        .label_style((FONT, 12))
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

/// A figure that can be drawn on any plotters backend.
trait Figure {
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> R;
}

fn render(fig: &impl Figure, name: &str, out: &Path) -> Result<Vec<PathBuf>> {
    let (w, h) = fig.size();
    let err = |message: String| ExperimentError::Plot {
        figure: name.to_string(),
        message,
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
            .map_err(|e| err(format!("encoding PNG: {e}")))?;
    }
    let svg_path = out.join(format!("{name}.svg"));
    let png_path = out.join(format!("{name}.png"));
    write_file(&svg_path, svg.as_bytes())?;
    write_file(&png_path, &png)?;
    Ok(vec![svg_path, png_path])
}

// ---------------------------------------------------------------- data

struct Traj {
    time: Vec<f64>,
    phase: Vec<String>,
    joints: Vec<String>,
    q: Vec<Vec<f64>>,
    target: Vec<Vec<f64>>,
    tau: Vec<Vec<f64>>,
    csv: Csv,
}

impl Traj {
    fn read(path: &Path) -> Result<Traj> {
        let csv = Csv::read(path)?;
        let bad = |m: &str| ExperimentError::Malformed {
            path: path.to_path_buf(),
            message: m.to_string(),
        };
        let time = csv.f64s("time").ok_or_else(|| bad("no `time` column"))?;
        let joints = csv.suffixes("q.");
        if joints.is_empty() {
            return Err(bad("no `q.<joint>` columns"));
        }
        let n = time.len();
        let col = |p: &str, j: &str| {
            csv.f64s(&format!("{p}{j}"))
                .unwrap_or_else(|| vec![f64::NAN; n])
        };
        Ok(Traj {
            phase: csv
                .strings("phase")
                .unwrap_or_else(|| vec![String::new(); n]),
            q: joints.iter().map(|j| col("q.", j)).collect(),
            target: joints.iter().map(|j| col("target.", j)).collect(),
            tau: joints.iter().map(|j| col("tau.", j)).collect(),
            time,
            joints,
            csv,
        })
    }

    /// Vertical offset between joints in the stacked position plot.
    fn offset(&self) -> f64 {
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

    fn position_lines(&self, offset: f64) -> Vec<Line> {
        let mut out = vec![];
        for (i, j) in self.joints.iter().enumerate() {
            let off = offset * i as f64;
            let label = if i == 0 {
                format!("q.{j}")
            } else {
                format!("q.{j} (+{})", super::claims::fmt_value(off))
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

    fn effort_lines(&self) -> Vec<Line> {
        self.joints
            .iter()
            .enumerate()
            .map(|(i, j)| Line {
                label: format!("tau.{j}"),
                x: self.time.clone(),
                y: self.tau[i].clone(),
                color: pick(i),
                dashed: false,
            })
            .collect()
    }

    fn babble_spans(&self) -> Vec<(f64, f64)> {
        let m: Vec<bool> = self.phase.iter().map(|p| p == "babble").collect();
        spans(&self.time, &m)
    }
}

// ---------------------------------------------------------------- figures

/// Fig. 3 as small multiples: one position panel per joint (each on its own scale: the
/// continuous roll joints wander radians while babbling, which would flatten every other joint's
/// 0.5 rad steps on a shared, offset axis), then the efforts.
struct Fig3<'a>(&'a Traj);
impl Fig3<'_> {
    const JOINT_H: u32 = 170;
    const EFFORT_H: u32 = 300;
}
impl Figure for Fig3<'_> {
    fn size(&self) -> (u32, u32) {
        let n = self.0.joints.len().max(1) as u32;
        (1100, 40 + n * Self::JOINT_H + Self::EFFORT_H)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> R {
        let t = self.0;
        let grey = RGBColor(200, 200, 200).mix(0.35);
        let (head, rest) = root.split_vertically(40);
        head.draw(&Text::new(
            "Fig. 3: joint positions (solid) vs targets (dashed), babbling shaded",
            (20, 10),
            (FONT, 20).into_font(),
        ))
        .s()?;
        let n = t.joints.len() as u32;
        let (joints_area, bottom) = rest.split_vertically(n * Self::JOINT_H);
        let rows = joints_area.split_evenly((t.joints.len().max(1), 1));
        for (i, area) in rows.iter().enumerate().take(t.joints.len()) {
            let mine = [(&t.q[i], false), (&t.target[i], true)]
                .map(|(y, dashed)| Line {
                    label: String::new(),
                    x: t.time.clone(),
                    y: y.clone(),
                    color: pick(i),
                    dashed,
                })
                .into_iter()
                .collect();
            draw_panel(
                area,
                &Panel {
                    title: t.joints[i].clone(),
                    xlabel: "",
                    ylabel: "q [rad or m]",
                    lines: mine,
                    shade: t.babble_spans(),
                    shade_color: grey,
                    yrange: None,
                },
            )?;
        }
        draw_panel(
            &bottom,
            &Panel {
                title: "efforts".into(),
                xlabel: "time [s]",
                ylabel: "effort [N m or N]",
                lines: t.effort_lines(),
                shade: t.babble_spans(),
                shade_color: grey,
                yrange: None,
            },
        )
    }
}

struct Fig6<'a>(&'a Traj);
impl Figure for Fig6<'_> {
    fn size(&self) -> (u32, u32) {
        (1100, 1000)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> R {
        let t = self.0;
        let n = t.time.len();
        let payload = t.csv.f64s("payload_kg").unwrap_or_else(|| vec![0.0; n]);
        let loaded = spans(
            &t.time,
            &payload.iter().map(|p| *p > 0.0).collect::<Vec<_>>(),
        );
        let red = RGBColor(255, 120, 120).mix(0.25);
        let areas = root.split_evenly((3, 1));
        draw_panel(
            &areas[0],
            &Panel {
                title: "Fig. 6: adaptation (payload attached: shaded)".into(),
                xlabel: "time [s]",
                ylabel: "position (offset per joint)",
                lines: t.position_lines(t.offset()),
                shade: loaded.clone(),
                shade_color: red,
                yrange: None,
            },
        )?;
        draw_panel(
            &areas[1],
            &Panel {
                title: "efforts (holding torque)".into(),
                xlabel: "time [s]",
                ylabel: "effort [N m or N]",
                lines: t.effort_lines(),
                shade: loaded.clone(),
                shade_color: red,
                yrange: None,
            },
        )?;
        let mut lines = vec![];
        if let Some(e) = t.csv.f64s("pred_err") {
            lines.push(Line {
                label: "pred_err".into(),
                x: t.time.clone(),
                y: e,
                color: pick(3),
                dashed: false,
            });
        }
        if let Some(r) = t.csv.f64s("replaced") {
            // Cumulative replaced samples, scaled into the prediction-error axis.
            let mut acc = 0.0;
            let cum: Vec<f64> = r
                .iter()
                .map(|x| {
                    if x.is_finite() {
                        acc += x;
                    }
                    acc
                })
                .collect();
            let emax = lines.first().map(|l| range(l.y.iter()).1).unwrap_or(1.0);
            let cmax = cum.iter().cloned().fold(0.0, f64::max);
            let scale = if cmax > 0.0 { emax / cmax } else { 1.0 };
            lines.push(Line {
                label: format!(
                    "replaced samples, cumulative (x{})",
                    super::claims::fmt_value(scale)
                ),
                x: t.time.clone(),
                y: cum.iter().map(|c| c * scale).collect(),
                color: pick(4),
                dashed: true,
            });
        }
        if lines.is_empty() {
            lines.push(Line {
                label: String::new(),
                x: t.time.clone(),
                y: payload.clone(),
                color: pick(3),
                dashed: false,
            });
        }
        draw_panel(
            &areas[2],
            &Panel {
                title: "mismatch detection".into(),
                xlabel: "time [s]",
                ylabel: "prediction error",
                lines,
                shade: loaded,
                shade_color: red,
                yrange: None,
            },
        )
    }
}

struct Fig7<'a>(&'a Traj, &'a Traj);
impl Figure for Fig7<'_> {
    fn size(&self) -> (u32, u32) {
        (1400, 600)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> R {
        let (a, b) = (self.0, self.1);
        let off = a.offset().max(b.offset());
        let (la, lb) = (a.position_lines(off), b.position_lines(off));
        let yr = range(la.iter().chain(lb.iter()).flat_map(|l| l.y.iter()));
        let areas = root.split_evenly((1, 2));
        let grey = RGBColor(200, 200, 200).mix(0.35);
        draw_panel(
            &areas[0],
            &Panel {
                title: "Fig. 7: with relevance determination".into(),
                xlabel: "time [s]",
                ylabel: "position (offset per joint)",
                lines: la,
                shade: a.babble_spans(),
                shade_color: grey,
                yrange: Some(yr),
            },
        )?;
        draw_panel(
            &areas[1],
            &Panel {
                title: "without relevance determination".into(),
                xlabel: "time [s]",
                ylabel: "position (offset per joint)",
                lines: lb,
                shade: b.babble_spans(),
                shade_color: grey,
                yrange: Some(yr),
            },
        )
    }
}

struct Fig4 {
    j: [String; 2],
    grid: Vec<(f64, f64, f64)>,
    paths: BTreeMap<String, Vec<(f64, f64, f64)>>,
}
impl Figure for Fig4 {
    fn size(&self) -> (u32, u32) {
        (1000, 820)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> R {
        let (main, bar) = root.split_horizontally(880);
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
            .build_cartesian_2d(ex[0]..ex[ex.len() - 1], ey[0]..ey[ey.len() - 1])
            .s()?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(format!("a.{}", self.j[0]))
            .y_desc(format!("a.{}", self.j[1]))
            .label_style((FONT, 13))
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
                .s()?
                .label(format!("start {start}"))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 3, c.filled())))
                .s()?;
            if let (Some(&first), Some(&last)) = (pts.first(), pts.last()) {
                chart
                    .draw_series(std::iter::once(TriangleMarker::new(
                        first,
                        8,
                        WHITE.filled(),
                    )))
                    .s()?;
                chart
                    .draw_series(std::iter::once(Cross::new(last, 8, WHITE.stroke_width(3))))
                    .s()?;
            }
        }
        if !self.paths.is_empty() {
            chart
                .configure_series_labels()
                .label_font((FONT, 12))
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()
                .s()?;
        }
        draw_colorbar(&bar, c0, c1, "cost", viridis)
    }
}

struct Fig5 {
    iterations: Vec<i64>,
    outputs: Vec<String>,
    inputs: Vec<String>,
    // (iteration, output index, input index) -> weight
    w: BTreeMap<(i64, usize, usize), f64>,
}
impl Figure for Fig5 {
    fn size(&self) -> (u32, u32) {
        (1500, 1300)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> R {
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

struct Fig8 {
    joint: String,
    nodes: Vec<TreeNode>,
}
struct TreeNode {
    id: i64,
    parent: i64,
    on_path: bool,
    q: f64,
    qd: f64,
    tau: f64,
}
impl Figure for Fig8 {
    fn size(&self) -> (u32, u32) {
        (1000, 820)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> R {
        let (main, bar) = root.split_horizontally(880);
        let by_id: BTreeMap<i64, &TreeNode> = self.nodes.iter().map(|n| (n.id, n)).collect();
        let (x0, x1) = range(self.nodes.iter().map(|n| &n.q));
        let (y0, y1) = range(self.nodes.iter().map(|n| &n.qd));
        let (t0, t1) = range(self.nodes.iter().map(|n| &n.tau));
        let norm = |t: f64| if t1 > t0 { (t - t0) / (t1 - t0) } else { 0.5 };
        let mut chart = ChartBuilder::on(&main)
            .caption(
                format!(
                    "Fig. 8: RRT* tree in (q, qd) of {} (colour: torque)",
                    self.joint
                ),
                (FONT, 20),
            )
            .margin(10)
            .x_label_area_size(45)
            .y_label_area_size(65)
            .build_cartesian_2d(x0..x1, y0..y1)
            .s()?;
        chart
            .configure_mesh()
            .x_desc(format!("q.{}", self.joint))
            .y_desc(format!("qd.{}", self.joint))
            .label_style((FONT, 13))
            .draw()
            .s()?;
        let ok = |n: &TreeNode| n.q.is_finite() && n.qd.is_finite();
        let edge = |n: &TreeNode| {
            by_id
                .get(&n.parent)
                .filter(|p| ok(p) && ok(n))
                .map(|p| ((p.q, p.qd), (n.q, n.qd)))
        };
        chart
            .draw_series(self.nodes.iter().filter_map(|n| {
                let (a, b) = edge(n)?;
                Some(PathElement::new(
                    vec![a, b],
                    RGBColor(160, 160, 160).stroke_width(1),
                ))
            }))
            .s()?;
        chart
            .draw_series(
                self.nodes
                    .iter()
                    .filter(|n| ok(n))
                    .map(|n| Circle::new((n.q, n.qd), 3, viridis(norm(n.tau)).filled())),
            )
            .s()?;
        let red = RGBColor(220, 20, 60);
        chart
            .draw_series(self.nodes.iter().filter(|n| n.on_path).filter_map(|n| {
                let parent = by_id.get(&n.parent)?;
                if !parent.on_path {
                    return None;
                }
                let (a, b) = edge(n)?;
                Some(PathElement::new(vec![a, b], red.stroke_width(3)))
            }))
            .s()?
            .label("planned path")
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], red.stroke_width(3)));
        if let Some(root_node) = self.nodes.iter().find(|n| n.parent < 0 && ok(n)) {
            chart
                .draw_series(std::iter::once(TriangleMarker::new(
                    (root_node.q, root_node.qd),
                    9,
                    BLACK.filled(),
                )))
                .s()?
                .label("root (start)")
                .legend(|(x, y)| TriangleMarker::new((x + 10, y), 6, BLACK.filled()));
        }
        chart
            .configure_series_labels()
            .label_font((FONT, 12))
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .s()?;
        let (t0p, t1p) = (t0 + 0.05 / 1.1 * (t1 - t0), t1 - 0.05 / 1.1 * (t1 - t0));
        draw_colorbar(
            &bar,
            t0p,
            t1p,
            &format!("tau.{} [N m]", self.joint),
            viridis,
        )
    }
}

// ---------------------------------------------------------------- entry

/// The directory holding a run's CSVs: `dir` itself if it has any of them, else its
/// `seed-<n>/` (the requested seed, or the lowest).
pub fn data_dir(dir: &Path, seed: Option<u64>) -> Result<PathBuf> {
    const FILES: [&str; 6] = [
        "trajectory.csv",
        "cost_grid.csv",
        "ard.csv",
        "trajectory_no_relevance.csv",
        "tree.csv",
        "rprop_paths.csv",
    ];
    if let Some(s) = seed {
        let d = dir.join(format!("seed-{s}"));
        if d.is_dir() {
            return Ok(d);
        }
        return Err(ExperimentError::io(
            "plotting",
            &d,
            std::io::Error::new(
                std::io::ErrorKind::NotFound,
                "no such seed directory in this run",
            ),
        ));
    }
    if FILES.iter().any(|f| dir.join(f).is_file()) {
        return Ok(dir.to_path_buf());
    }
    let rd =
        std::fs::read_dir(dir).map_err(|e| ExperimentError::io("reading run directory", dir, e))?;
    let mut seeds: Vec<u64> = rd
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            e.file_name()
                .to_str()
                .and_then(|n| n.strip_prefix("seed-"))
                .and_then(|n| n.parse().ok())
        })
        .collect();
    seeds.sort_unstable();
    match seeds.first() {
        Some(s) => Ok(dir.join(format!("seed-{s}"))),
        None => Err(ExperimentError::io(
            "plotting",
            dir,
            std::io::Error::new(std::io::ErrorKind::NotFound, "neither CSVs nor seed-<n>/ directories here; give a run directory written by `sensorimotor run`"),
        )),
    }
}

fn read_fig4(dir: &Path) -> Result<Option<Fig4>> {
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
    }))
}

fn read_fig5(dir: &Path) -> Result<Option<Fig5>> {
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

fn read_fig8(dir: &Path, joint: Option<&str>) -> Result<Option<Fig8>> {
    let p = dir.join("tree.csv");
    if !p.is_file() {
        return Ok(None);
    }
    let c = Csv::read(&p)?;
    let joints = c.suffixes("q.");
    let joint = match joint {
        Some(j) if joints.iter().any(|x| x == j) => j.to_string(),
        Some(j) => {
            return Err(ExperimentError::Malformed {
                path: p,
                message: format!("no joint `{j}`; joints: {}", joints.join(", ")),
            })
        }
        None => joints
            .first()
            .cloned()
            .ok_or_else(|| ExperimentError::Malformed {
                path: p.clone(),
                message: "no `q.<joint>` columns".into(),
            })?,
    };
    let n = c.rows.len();
    let col = |k: &str| c.f64s(k).unwrap_or_else(|| vec![f64::NAN; n]);
    let (id, parent, on_path) = (col("node"), col("parent"), col("on_path"));
    let (q, qd, tau) = (
        col(&format!("q.{joint}")),
        col(&format!("qd.{joint}")),
        col(&format!("tau.{joint}")),
    );
    let nodes = (0..n)
        .map(|k| TreeNode {
            id: if id[k].is_finite() {
                id[k] as i64
            } else {
                k as i64
            },
            parent: if parent[k].is_finite() {
                parent[k] as i64
            } else {
                -1
            },
            on_path: on_path[k] == 1.0,
            q: q[k],
            qd: qd[k],
            tau: tau[k],
        })
        .collect();
    Ok(Some(Fig8 { joint, nodes }))
}

/// `sensorimotor plot <run-dir>`: draws every figure whose CSVs are present.
pub fn plot(dir: &Path, opts: &PlotOptions) -> Result<PlotReport> {
    let data = data_dir(dir, opts.seed)?;
    let out = opts.out.clone().unwrap_or_else(|| data.join("figures"));
    let mut rep = PlotReport {
        data_dir: data.clone(),
        ..Default::default()
    };
    let need_font = ["trajectory.csv", "cost_grid.csv", "ard.csv", "tree.csv"]
        .iter()
        .any(|f| data.join(f).is_file());
    if need_font {
        ensure_font()?;
    }
    let done = |rep: &mut PlotReport, name: &str, files: Vec<PathBuf>| {
        rep.drawn.push(name.to_string());
        rep.files.extend(files);
    };
    let traj_path = data.join("trajectory.csv");
    let traj = if traj_path.is_file() {
        Some(Traj::read(&traj_path)?)
    } else {
        None
    };
    match &traj {
        Some(t) => {
            let f = render(&Fig3(t), "fig3", &out)?;
            done(&mut rep, "fig3", f);
            if t.csv.index("payload_kg").is_some()
                && t.csv
                    .f64s("payload_kg")
                    .is_some_and(|p| p.iter().any(|x| *x > 0.0))
            {
                let f = render(&Fig6(t), "fig6", &out)?;
                done(&mut rep, "fig6", f);
            } else {
                rep.skipped.push((
                    "fig6".into(),
                    "trajectory.csv has no rows with payload_kg > 0".into(),
                ));
            }
        }
        None => {
            rep.skipped
                .push(("fig3".into(), "no trajectory.csv".into()));
            rep.skipped
                .push(("fig6".into(), "no trajectory.csv".into()));
        }
    }
    match read_fig4(&data)? {
        Some(f4) => {
            let f = render(&f4, "fig4", &out)?;
            done(&mut rep, "fig4", f);
        }
        None => rep.skipped.push(("fig4".into(), "no cost_grid.csv".into())),
    }
    match read_fig5(&data)? {
        Some(f5) => {
            let f = render(&f5, "fig5", &out)?;
            done(&mut rep, "fig5", f);
        }
        None => rep.skipped.push(("fig5".into(), "no ard.csv".into())),
    }
    let nr = data.join("trajectory_no_relevance.csv");
    match (&traj, nr.is_file()) {
        (Some(t), true) => {
            let b = Traj::read(&nr)?;
            let f = render(&Fig7(t, &b), "fig7", &out)?;
            done(&mut rep, "fig7", f);
        }
        _ => rep.skipped.push((
            "fig7".into(),
            "needs trajectory.csv and trajectory_no_relevance.csv".into(),
        )),
    }
    match read_fig8(&data, opts.joint.as_deref())? {
        Some(f8) => {
            let f = render(&f8, "fig8", &out)?;
            done(&mut rep, "fig8", f);
        }
        None => rep.skipped.push(("fig8".into(), "no tree.csv".into())),
    }
    Ok(rep)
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
}
