//! `plot`: the paper's figures (Figs. 3-8) from a run directory's CSVs, as SVG and PNG; and
//! (`sweep_fig.rs`) a sweep's claims and metrics against its axes, and `compare`'s figures.
//!
//! Drawn with `plotters` (SVG backend + bitmap backend, PNG encoded with `image`). Text goes
//! through plotters' `ab_glyph` feature with a TrueType font read at run time
//! (`$SENSORIMOTOR_FONT`, else Debian's `fonts-dejavu-core` `DejaVuSans.ttf`, else a few common
//! paths), so the build needs no system font library (fontconfig/freetype) and the binary embeds
//! no font. A figure whose CSV is absent is skipped; the report says which were drawn.
//! The CSV formats are in `docs/FORMATS.md`.

mod fig3;
mod fig4;
mod fig5;
mod fig6;
mod fig7;
mod fig8;
mod style;
mod sweep_fig;
mod traj;
mod units;

pub use style::{ensure_font, viridis, DrawError, NoFontError, FONT_CANDIDATES};
pub use sweep_fig::{compare_figure, plot_sweep, SweepPlotOptions, MAX_PANELS};

use std::path::{Path, PathBuf};

use fig3::Fig3;
use fig6::Fig6;
use fig7::Fig7;
use style::render;
use traj::Traj;
use units::RunInfo;

use super::study::columns as col;
use super::table::Csv;
use super::{ExperimentError, Result};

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

/// The directory holding a run's CSVs: `dir` itself if it has any of them, else its
/// `seed-<n>/` (the requested seed, or the lowest).
pub fn data_dir(dir: &Path, seed: Option<u64>) -> Result<PathBuf> {
    const FILES: [&str; 7] = [
        "trajectory.csv",
        "cost_grid.csv",
        "ard.csv",
        "trajectory_relevance.csv",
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

/// `sensorimotor plot <run-dir>`: draws every figure whose CSVs are present.
pub fn plot(dir: &Path, opts: &PlotOptions) -> Result<PlotReport> {
    let data = data_dir(dir, opts.seed)?;
    let out = opts.out.clone().unwrap_or_else(|| data.join("figures"));
    let mut rep = PlotReport {
        data_dir: data.clone(),
        ..Default::default()
    };
    let need_font = [
        "trajectory.csv",
        "cost_grid.csv",
        "ard.csv",
        "tree.csv",
        "trajectory_relevance.csv",
    ]
    .iter()
    .any(|f| data.join(f).is_file());
    if need_font {
        ensure_font()?;
    }
    let info = RunInfo::read(&data);
    let done = |rep: &mut PlotReport, name: &str, files: Vec<PathBuf>| {
        rep.drawn.push(name.to_string());
        rep.files.extend(files);
    };
    // A CSV with a header and no rows is no data: its figures are skipped, not drawn empty.
    let mut empty = Vec::new();
    for f in [
        "trajectory.csv",
        "trajectory_relevance.csv",
        "trajectory_no_relevance.csv",
        "cost_grid.csv",
        "ard.csv",
        "tree.csv",
    ] {
        let p = data.join(f);
        if p.is_file() && Csv::read(&p)?.rows.is_empty() {
            empty.push(f);
        }
    }
    let skip_empty = |rep: &mut PlotReport, figs: &[&str], file: &str| -> bool {
        if !empty.contains(&file) {
            return false;
        }
        for fig in figs {
            rep.skipped
                .push((fig.to_string(), format!("{file} has a header but no rows")));
        }
        true
    };
    let traj_path = data.join("trajectory.csv");
    let traj = if traj_path.is_file() && !empty.contains(&"trajectory.csv") {
        Some(Traj::read(&traj_path)?)
    } else {
        None
    };
    // Rows without one finite joint position draw nothing: no figure.
    let traj = match traj {
        Some(t) if !has_positions(&t) => {
            for fig in ["fig3", "fig6"] {
                rep.skipped.push((
                    fig.to_string(),
                    "trajectory.csv has no finite joint position".into(),
                ));
            }
            None
        }
        t => t,
    };
    let traj_drawable = traj.is_some() || !traj_path.is_file();
    match &traj {
        Some(t) => {
            let f = render(&Fig3(t, &info), "fig3", &out)?;
            done(&mut rep, "fig3", f);
            if t.csv.index(col::PAYLOAD_KG).is_some()
                && t.csv
                    .f64s(col::PAYLOAD_KG)
                    .is_some_and(|p| p.iter().any(|x| *x > 0.0))
            {
                let f = render(&Fig6(t, &info), "fig6", &out)?;
                done(&mut rep, "fig6", f);
            } else {
                rep.skipped.push((
                    "fig6".into(),
                    "trajectory.csv has no rows with payload_kg > 0".into(),
                ));
            }
        }
        None if !traj_drawable => {}
        None => {
            if !skip_empty(&mut rep, &["fig3", "fig6"], "trajectory.csv") {
                rep.skipped
                    .push(("fig3".into(), "no trajectory.csv".into()));
                rep.skipped
                    .push(("fig6".into(), "no trajectory.csv".into()));
            }
        }
    }
    if !skip_empty(&mut rep, &["fig4"], "cost_grid.csv") {
        if let Some(mut f4) = fig4::read(&data)? {
            f4.info = info.clone();
            if f4
                .grid
                .iter()
                .any(|p| p.0.is_finite() && p.1.is_finite() && p.2.is_finite())
            {
                let f = render(&f4, "fig4", &out)?;
                done(&mut rep, "fig4", f);
            } else {
                rep.skipped
                    .push(("fig4".into(), "cost_grid.csv has no finite cost".into()));
            }
        } else {
            rep.skipped.push(("fig4".into(), "no cost_grid.csv".into()));
        }
    }
    if !skip_empty(&mut rep, &["fig5"], "ard.csv") {
        if let Some(f5) = fig5::read(&data)? {
            let shown = |k: &(i64, usize, usize)| f5.iterations.contains(&k.0);
            if f5.w.iter().any(|(k, w)| shown(k) && w.is_finite()) {
                let f = render(&f5, "fig5", &out)?;
                done(&mut rep, "fig5", f);
            } else {
                rep.skipped.push((
                    "fig5".into(),
                    "ard.csv has no finite weight at a drawn iteration".into(),
                ));
            }
        } else {
            rep.skipped.push(("fig5".into(), "no ard.csv".into()));
        }
    }
    if !skip_empty(&mut rep, &["fig7"], "trajectory_relevance.csv")
        && !skip_empty(&mut rep, &["fig7"], "trajectory_no_relevance.csv")
    {
        match fig7_sources(&data)? {
            Ok((with, without)) => {
                let fig = Fig7 {
                    with: &with,
                    without: &without,
                    info: &info,
                };
                let f = render(&fig, "fig7", &out)?;
                done(&mut rep, "fig7", f);
            }
            Err(why) => rep.skipped.push(("fig7".into(), why)),
        }
    }
    if !skip_empty(&mut rep, &["fig8"], "tree.csv") {
        if let Some(mut f8) = fig8::read(&data, opts.joint.as_deref())? {
            f8.info = info.clone();
            if f8.nodes.iter().any(|n| n.q.is_finite() && n.qd.is_finite()) {
                let f = render(&f8, "fig8", &out)?;
                done(&mut rep, "fig8", f);
            } else {
                rep.skipped.push((
                    "fig8".into(),
                    format!(
                        "tree.csv has no node with a finite q and qd of `{}`",
                        f8.joint
                    ),
                ));
            }
        } else {
            rep.skipped.push(("fig8".into(), "no tree.csv".into()));
        }
    }
    Ok(rep)
}

/// Fig. 7's two runs: `trajectory_relevance.csv` (with relevance determination) and
/// `trajectory_no_relevance.csv` (without), or why Fig. 7 is skipped. They must be runs of the
/// same joints: a figure comparing unlike runs is an error.
fn fig7_sources(data: &Path) -> Result<std::result::Result<(Traj, Traj), String>> {
    let (wp, np) = (
        data.join("trajectory_relevance.csv"),
        data.join("trajectory_no_relevance.csv"),
    );
    if !(wp.is_file() && np.is_file()) {
        return Ok(Err("needs trajectory_relevance.csv and trajectory_no_relevance.csv (written by the relevance study)".into()));
    }
    let (with, without) = (Traj::read(&wp)?, Traj::read(&np)?);
    if with.joints != without.joints {
        return Err(ExperimentError::Malformed {
            path: wp,
            message: format!(
                "Fig. 7 compares runs of the same joints, but this file has {} and {} has {}; write both from one relevance run",
                with.joints.join(", "),
                np.display(),
                without.joints.join(", ")
            ),
        });
    }
    for (t, f) in [
        (&with, "trajectory_relevance.csv"),
        (&without, "trajectory_no_relevance.csv"),
    ] {
        if !has_positions(t) {
            return Ok(Err(format!("{f} has no finite joint position")));
        }
    }
    Ok(Ok((with, without)))
}

/// Whether a trajectory has at least one finite joint position (else its figures would be
/// drawn with nothing in them).
fn has_positions(t: &Traj) -> bool {
    t.q.iter().flatten().any(|v| v.is_finite())
}
