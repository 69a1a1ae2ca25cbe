//! sweep.png.

use std::path::Path;

use missions::Scenario;

use super::{worst_cases, Axis, Row, Worst};
use crate::summary::STATE_KEYS;

/// Writes sweep.png: the worst-case |dV|, |dh| and |d| of every other state the
/// scenario's `max_abs_dev` bounds, against the first axis, a line per
/// controller and per combination of the other axes' values; a failed point is
/// a cross, a passed one a dot; the bound, where there is one, dashed.
pub fn write_plot(
    path: &Path,
    title: &str,
    base: &Scenario,
    axes: &[Axis],
    rows: &[Row],
) -> Result<(), Box<dyn std::error::Error>> {
    use crate::plots::{legend, mesh, padded_range, render, FONT, PALETTE};
    use plotters::prelude::*;

    let worst = worst_cases(rows);
    let x_name = axes.first().map(Axis::name).unwrap_or_default();
    // A curve per (controller, values of the other axes): colour by controller and
    // dash pattern by the other values when both vary, else colour by whichever does.
    let mut controllers: Vec<&str> = Vec::new();
    let mut combos: Vec<&[f64]> = Vec::new();
    let mut curves: Vec<(String, usize, usize, Vec<&Worst>)> = Vec::new();
    for w in &worst {
        let others = w.values.get(1..).unwrap_or(&[]);
        let c = controllers.iter().position(|c| *c == w.controller).unwrap_or_else(|| {
            controllers.push(&w.controller);
            controllers.len() - 1
        });
        let k = combos.iter().position(|o| *o == others).unwrap_or_else(|| {
            combos.push(others);
            combos.len() - 1
        });
        match curves.iter_mut().find(|(_, ci, ki, _)| (*ci, *ki) == (c, k)) {
            Some((_, _, _, points)) => points.push(w),
            None => {
                let named: Vec<String> = axes.iter().skip(1).zip(others).map(|(a, v)| format!("{} = {v}", a.name())).collect();
                let label =
                    if named.is_empty() { w.controller.clone() } else { format!("{}, {}", w.controller, named.join(", ")) };
                curves.push((label, c, k, vec![w]));
            }
        }
    }
    let by_controller = controllers.len() > 1;
    const DASHES: [(u32, u32); 4] = [(0, 0), (10, 5), (3, 4), (16, 4)];
    let bound = |key: &str| {
        base.pass
            .iter()
            .filter_map(|p| p.max_abs_dev)
            .find_map(|b| b.entries().into_iter().find(|(k, _)| *k == key).and_then(|(_, v)| v))
    };
    const LABELS: [&str; 5] = [
        "worst-case |V - V_ref| (m/s)",
        "worst-case |alpha - alpha_ref| (deg)",
        "worst-case |theta - theta_ref| (deg)",
        "worst-case |q - q_ref| (deg/s)",
        "worst-case |h - h_ref| (m)",
    ];
    let panels: Vec<(usize, &str, &str)> = STATE_KEYS
        .iter()
        .enumerate()
        .filter(|(i, (key, _))| *i == 0 || *i == 4 || bound(key).is_some())
        .map(|(i, (key, _))| (i, LABELS[i], *key))
        .collect();
    render(path, (1100, 60 + 420 * panels.len() as u32), |root| {
        let root = root.titled(title, (FONT, 24))?;
        let x_of = |w: &Worst| w.values.first().copied().unwrap_or(0.0);
        let (x_lo, x_hi) = padded_range(worst.iter().map(x_of));
        for ((state, y_label, key), area) in panels.iter().zip(root.split_evenly((panels.len(), 1))) {
            let b = bound(key);
            let (_, y_hi) = padded_range(worst.iter().map(|w| w.max_abs_dev[*state]).chain(b).chain([0.0]));
            let mut chart = ChartBuilder::on(&area)
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(70)
                .build_cartesian_2d(x_lo..x_hi, 0.0..y_hi)?;
            mesh(&mut chart, &x_name, y_label)?;
            if let Some(b) = b {
                chart
                    .draw_series(DashedLineSeries::new(vec![(x_lo, b), (x_hi, b)], 8, 5, BLACK.stroke_width(1)))?
                    .label(format!("pass bound {b}"))
                    .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK));
            }
            for (label, c, k, points) in &curves {
                let (color_index, dash) = if by_controller { (*c, DASHES[k % DASHES.len()]) } else { (*k, DASHES[0]) };
                let color = PALETTE[color_index % PALETTE.len()];
                let style = color.stroke_width(2);
                let pts: Vec<(f64, f64)> =
                    points.iter().map(|w| (x_of(w), w.max_abs_dev[*state])).filter(|(_, y)| y.is_finite()).collect();
                let series = if dash.0 == 0 {
                    chart.draw_series(LineSeries::new(pts, style))?
                } else {
                    chart.draw_series(DashedLineSeries::new(pts, dash.0, dash.1, style))?
                };
                series.label(label.as_str()).legend(move |(x, y)| {
                    let end = if dash.0 == 0 { 18 } else { dash.0 as i32 };
                    PathElement::new(vec![(x, y), (x + end, y)], style)
                });
                let at = |w: &&&Worst| (x_of(w), w.max_abs_dev[*state]);
                let measured = || points.iter().filter(|w| w.max_abs_dev[*state].is_finite());
                chart.draw_series(measured().filter(|w| w.passed).map(|w| Circle::new(at(&w), 4, color.filled())))?;
                chart.draw_series(measured().filter(|w| !w.passed).map(|w| Cross::new(at(&w), 6, color.stroke_width(3))))?;
            }
            legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
        }
        // How to read the marks, once, under the title.
        root.draw(&Text::new("dot: every seed passed; cross: a criterion failed", (80, 2), (FONT, 14)))?;
        Ok(())
    })
}
