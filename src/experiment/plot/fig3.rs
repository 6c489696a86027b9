//! Fig. 3: positions and targets per joint, then the efforts (the learning run).

use plotters::coord::Shift;
use plotters::prelude::*;

use super::style::*;
use super::traj::Traj;

/// Fig. 3 as small multiples: one position panel per joint (each on its own scale: the
/// continuous roll joints wander radians while babbling, which would flatten every other joint's
/// 0.5 rad steps on a shared, offset axis), then the efforts.
pub(super) struct Fig3<'a>(pub(super) &'a Traj);
impl Fig3<'_> {
    pub(super) const JOINT_H: u32 = 170;
    pub(super) const EFFORT_H: u32 = 300;
}
impl Figure for Fig3<'_> {
    fn size(&self) -> (u32, u32) {
        let n = self.0.joints.len().max(1) as u32;
        (1100, 40 + n * Self::JOINT_H + Self::EFFORT_H)
    }
    fn draw<DB: DrawingBackend<ErrorType: 'static>>(&self, root: &DrawingArea<DB, Shift>) -> R {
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
