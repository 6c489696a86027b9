//! Fig. 3: per joint, position against target and effort (the learning run).

use plotters::coord::Shift;
use plotters::prelude::*;

use super::style::*;
use super::traj::{draw_joint_rows, Traj};
use super::units::RunInfo;

/// Fig. 3 as small multiples: one row per joint, its position (with the target, the reaching
/// tolerance and where it settled) and its effort, each on its own scale: the continuous roll
/// joints wander radians while babbling and a wrist's torques are a fraction of a shoulder's,
/// which a shared axis would flatten.
pub(super) struct Fig3<'a>(pub(super) &'a Traj, pub(super) &'a RunInfo);
impl Fig3<'_> {
    pub(super) const JOINT_H: u32 = 190;
}
impl Figure for Fig3<'_> {
    fn size(&self) -> (u32, u32) {
        let n = self.0.joints.len().max(1) as u32;
        (1400, 50 + n * Self::JOINT_H)
    }
    fn draw<DB: DrawingBackend<ErrorType: 'static>>(&self, root: &DrawingArea<DB, Shift>) -> R {
        let (t, info) = (self.0, self.1);
        let (head, rest) = root.split_vertically(50);
        head.draw(&Text::new(
            format!(
                "Fig. 3: joint positions and efforts{}; babbling shaded grey",
                info.seed_note()
            ),
            (20, 14),
            (FONT, 22).into_font(),
        ))
        .s()?;
        draw_joint_rows(
            &rest,
            t,
            info,
            &t.babble_spans(),
            RGBColor(200, 200, 200).mix(0.35),
        )
    }
}
