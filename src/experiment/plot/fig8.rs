//! Fig. 8: the RRT* tree and the planned path (`tree.csv`).

use std::collections::BTreeMap;
use std::path::Path;

use crate::experiment::table::Csv;
use crate::experiment::{ExperimentError, Result};
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::experiment::study::columns as col;

use super::style::*;
use super::units::RunInfo;

/// The `phase` of `trajectory.csv` rows that follow a plan.
const PLAN_PHASE: &str = "plan";

pub(super) struct Fig8 {
    pub(super) joint: String,
    pub(super) nodes: Vec<TreeNode>,
    /// The first plan's goal position of `joint` (its target at the first `plan` row of
    /// `trajectory.csv`; the tree is the first plan's), reached at rest.
    pub(super) goal: Option<f64>,
    pub(super) info: RunInfo,
}
pub(super) struct TreeNode {
    pub(super) id: i64,
    pub(super) parent: i64,
    pub(super) on_path: bool,
    pub(super) q: f64,
    pub(super) qd: f64,
    pub(super) tau: f64,
}
impl Figure for Fig8 {
    fn size(&self) -> (u32, u32) {
        (1000, 820)
    }
    fn draw<DB: DrawingBackend<ErrorType: 'static>>(&self, root: &DrawingArea<DB, Shift>) -> R {
        let (main, bar) = root.split_horizontally(880);
        let (main, strip) = main.split_vertically(780);
        let by_id: BTreeMap<i64, &TreeNode> = self.nodes.iter().map(|n| (n.id, n)).collect();
        let (x0, x1) = range(self.nodes.iter().map(|n| &n.q).chain(self.goal.iter()));
        let (y0, y1) = range(self.nodes.iter().map(|n| &n.qd).chain([0.0].iter()));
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
        let j = std::slice::from_ref(&self.joint);
        let (fx, fy) = (tick_label(x0, x1), tick_label(y0, y1));
        chart
            .configure_mesh()
            .x_desc(format!("q.{} [{}]", self.joint, self.info.position_unit(j)))
            .y_desc(format!(
                "qd.{} [{}]",
                self.joint,
                self.info.velocity_unit(j)
            ))
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 15))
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
            .s()?;
        let mut legend = vec![
            (
                Glyph::Line(RGBColor(160, 160, 160), 1),
                "tree edge".to_string(),
            ),
            (Glyph::Line(red, 3), "planned path".to_string()),
        ];
        if let Some(root_node) = self.nodes.iter().find(|n| n.parent < 0 && ok(n)) {
            chart
                .draw_series(std::iter::once(TriangleMarker::new(
                    (root_node.q, root_node.qd),
                    9,
                    BLACK.filled(),
                )))
                .s()?;
            legend.push((Glyph::Triangle(BLACK), "root (start)".into()));
        }
        if let Some(g) = self.goal.filter(|g| g.is_finite()) {
            let white = RGBColor(255, 255, 255);
            chart
                .draw_series([
                    Circle::new((g, 0.0), 8, BLACK.filled()),
                    Circle::new((g, 0.0), 6, white.filled()),
                ])
                .s()?;
            legend.push((Glyph::Ring(white), "goal (target, at rest)".into()));
        }
        legend.push((Glyph::Ring(viridis(0.5)), "node (colour: torque)".into()));
        draw_legend_strip(&strip, &legend)?;
        let (t0p, t1p) = (t0 + 0.05 / 1.1 * (t1 - t0), t1 - 0.05 / 1.1 * (t1 - t0));
        draw_colorbar(
            &bar,
            t0p,
            t1p,
            &format!("tau.{} [{}]", self.joint, self.info.effort_unit(j)),
            viridis,
        )
    }
}

pub(super) fn read(dir: &Path, joint: Option<&str>) -> Result<Option<Fig8>> {
    let p = dir.join("tree.csv");
    if !p.is_file() {
        return Ok(None);
    }
    let c = Csv::read(&p)?;
    let joints = c.suffixes(&format!("{}.", col::Q));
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
    let column = |k: &str| c.f64s(k).unwrap_or_else(|| vec![f64::NAN; n]);
    let (id, parent, on_path) = (column("node"), column("parent"), column("on_path"));
    let (q, qd, tau) = (
        column(&col::joint(col::Q, &joint)),
        column(&col::joint(col::QD, &joint)),
        column(&col::joint(col::TAU, &joint)),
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
    let traj = dir.join("trajectory.csv");
    let goal = if traj.is_file() {
        let t = Csv::read(&traj)?;
        let phase = t.strings(col::PHASE).unwrap_or_default();
        let target = t.f64s(&col::joint(col::TARGET, &joint)).unwrap_or_default();
        phase
            .iter()
            .zip(&target)
            .find(|(p, _)| p.as_str() == PLAN_PHASE)
            .map(|(_, t)| *t)
    } else {
        None
    };
    Ok(Some(Fig8 {
        joint,
        nodes,
        goal,
        info: RunInfo::default(),
    }))
}
