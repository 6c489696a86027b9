//! Fig. 6: adaptation to the payload.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::style::*;
use super::traj::{draw_joint_rows, Traj};
use super::units::RunInfo;
use crate::experiment::study::columns as col;

/// Fig. 6: one row per joint (position and holding effort, each on its own scale), then the
/// mismatch detection: the prediction error and the cumulative replaced samples on axes of
/// their own. The payload's time attached is shaded in every panel.
pub(super) struct Fig6<'a>(pub(super) &'a Traj, pub(super) &'a RunInfo);
impl Fig6<'_> {
    const ROW_H: u32 = 190;
}
impl Figure for Fig6<'_> {
    fn size(&self) -> (u32, u32) {
        let n = self.0.joints.len().max(1) as u32;
        (1400, 50 + (n + 1) * Self::ROW_H)
    }
    fn draw<DB: DrawingBackend<ErrorType: 'static>>(&self, root: &DrawingArea<DB, Shift>) -> R {
        let (t, info) = (self.0, self.1);
        let n = t.time.len();
        let payload = t.csv.f64s(col::PAYLOAD_KG).unwrap_or_else(|| vec![0.0; n]);
        let loaded = spans(
            &t.time,
            &payload.iter().map(|p| *p > 0.0).collect::<Vec<_>>(),
        );
        let red = RGBColor(255, 120, 120).mix(0.25);
        let (head, rest) = root.split_vertically(50);
        head.draw(&Text::new(
            format!(
                "Fig. 6: adaptation{}; payload attached: shaded red",
                info.seed_note()
            ),
            (20, 14),
            (FONT, 22).into_font(),
        ))
        .s()?;
        let (joints, bottom) = rest.split_vertically(t.joints.len().max(1) as u32 * Self::ROW_H);
        draw_joint_rows(&joints, t, info, &loaded, red)?;
        let cells = bottom.split_evenly((1, 2));
        let line = |y: Vec<f64>, color: RGBColor| Line {
            x: t.time.clone(),
            y,
            color,
            ..Line::default()
        };
        let err = t
            .csv
            .f64s(col::PRED_ERR)
            .unwrap_or_else(|| vec![f64::NAN; n]);
        let mut acc = 0.0;
        let replaced: Vec<f64> = t
            .csv
            .f64s(col::REPLACED)
            .unwrap_or_else(|| vec![f64::NAN; n])
            .iter()
            .map(|x| {
                if x.is_finite() {
                    acc += x;
                }
                acc
            })
            .collect();
        let q_unit = info.position_unit(&t.joints);
        let v_unit = info.velocity_unit(&t.joints);
        let panels = [
            Panel {
                title: "prediction error: largest |predicted - observed| over q, qd".into(),
                ylabel: format!("pred_err [{q_unit}, {v_unit}]"),
                lines: vec![line(err, pick(3))],
                ..Panel::default()
            },
            Panel {
                title: "replaced training samples, cumulative".into(),
                ylabel: "samples".into(),
                lines: vec![line(replaced, pick(4))],
                ..Panel::default()
            },
        ];
        for (cell, mut p) in cells.iter().zip(panels) {
            p.xlabel = "time [s]".into();
            p.shade = loaded.clone();
            p.shade_color = red;
            draw_panel(cell, &p)?;
        }
        Ok(())
    }
}
