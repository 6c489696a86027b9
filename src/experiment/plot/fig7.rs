//! Fig. 7: tracking with and without relevance determination.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::style::*;
use super::traj::Traj;

pub(super) struct Fig7<'a>(pub(super) &'a Traj, pub(super) &'a Traj);
impl Figure for Fig7<'_> {
    fn size(&self) -> (u32, u32) {
        (1400, 600)
    }
    fn draw<DB: DrawingBackend<ErrorType: 'static>>(&self, root: &DrawingArea<DB, Shift>) -> R {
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
