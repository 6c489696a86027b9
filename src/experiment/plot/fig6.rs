//! Fig. 6: adaptation to the payload.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::style::*;
use super::traj::Traj;
use crate::experiment::study::columns as col;

pub(super) struct Fig6<'a>(pub(super) &'a Traj);
impl Figure for Fig6<'_> {
    fn size(&self) -> (u32, u32) {
        (1100, 1000)
    }
    fn draw<DB: DrawingBackend<ErrorType: 'static>>(&self, root: &DrawingArea<DB, Shift>) -> R {
        let t = self.0;
        let n = t.time.len();
        let payload = t.csv.f64s(col::PAYLOAD_KG).unwrap_or_else(|| vec![0.0; n]);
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
        if let Some(e) = t.csv.f64s(col::PRED_ERR) {
            lines.push(Line {
                label: col::PRED_ERR.into(),
                x: t.time.clone(),
                y: e,
                color: pick(3),
                dashed: false,
            });
        }
        if let Some(r) = t.csv.f64s(col::REPLACED) {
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
                    crate::experiment::claims::fmt_value(scale)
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
