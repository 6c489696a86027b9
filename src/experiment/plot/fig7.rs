//! Fig. 7: tracking with and without relevance determination, on the same joints
//! (`trajectory_relevance.csv` beside `trajectory_no_relevance.csv`).

use plotters::coord::Shift;
use plotters::prelude::*;

use super::style::*;
use super::traj::Traj;
use super::units::RunInfo;

/// One row per joint, the run with relevance determination on the left and without on the
/// right, the two panels of a row on one scale.
pub(super) struct Fig7<'a> {
    pub(super) with: &'a Traj,
    pub(super) without: &'a Traj,
    pub(super) info: &'a RunInfo,
}
impl Figure for Fig7<'_> {
    fn size(&self) -> (u32, u32) {
        (1400, 50 + 230 * self.with.joints.len().max(1) as u32)
    }
    fn draw<DB: DrawingBackend<ErrorType: 'static>>(&self, root: &DrawingArea<DB, Shift>) -> R {
        let (head, rest) = root.split_vertically(50);
        head.draw(&Text::new(
            format!(
                "Fig. 7: with relevance determination (left) and without (right){}; babbling shaded",
                self.info.seed_note()
            ),
            (20, 14),
            (FONT, 22).into_font(),
        ))
        .s()?;
        let n = self.with.joints.len().max(1);
        let cells = rest.split_evenly((n, 2));
        let grey = RGBColor(200, 200, 200).mix(0.35);
        for i in 0..self.with.joints.len() {
            let mut panels = [
                (self.with, "with relevance"),
                (self.without, "without relevance"),
            ]
            .map(|(t, what)| {
                let mut p = t.position_panel(i, self.info, t.legend_at(i, self.info));
                p.title = format!("{}: {what}", t.joints[i]);
                p.shade = t.babble_spans();
                p.shade_color = grey;
                if i + 1 == self.with.joints.len() {
                    p.xlabel = "time [s]".into();
                }
                p
            });
            let yr = range(panels.iter().flat_map(|p| {
                p.lines
                    .iter()
                    .flat_map(|l| l.y.iter())
                    .chain(p.bands.iter().flat_map(|b| b.lo.iter().chain(&b.hi)))
            }));
            for (c, p) in panels.iter_mut().enumerate() {
                p.yrange = Some(yr);
                draw_panel(&cells[2 * i + c], p)?;
            }
        }
        Ok(())
    }
}
