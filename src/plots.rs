//! PNG plots of a flight, after the paper's Figs. 3-11: the morphing ratio,
//! the inputs, and the five states against their trim reference, every
//! controller overlaid, axes in user units.

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::prelude::*;

use crate::flight::{FlightRecord, Sample};

const FONT: &str = "sans-serif";
const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(23, 190, 207),
];

/// One panel: a title, a y label and a value per sample.
struct Panel {
    title: &'static str,
    y_label: &'static str,
    value: fn(&Sample) -> f64,
    /// The reference, drawn dashed in black where present.
    reference: Option<fn(&Sample) -> f64>,
    /// Index into the LPV state flown alongside (open loop), drawn dashed in the run's colour.
    lpv: Option<usize>,
}

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The embedded DejaVu Sans is a valid font; a failure would only cost the labels.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular());
    });
}

/// Angles are plotted in degrees, everything else in SI.
fn lpv_scale(panel: &Panel) -> f64 {
    if panel.y_label.contains("deg") {
        180.0 / std::f64::consts::PI
    } else {
        1.0
    }
}

type PlotResult<T> = Result<T, Box<dyn std::error::Error>>;

fn draw(path: &Path, title: &str, panels: &[Panel], records: &[FlightRecord]) -> PlotResult<()> {
    register_font();
    let height = 60 + 260 * panels.len() as u32;
    // Render beside the target, then rename: a reader never sees half a PNG.
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp: PathBuf = path.with_file_name(format!(".tmp-{}-{name}", std::process::id()));
    {
        let root = BitMapBackend::new(&tmp, (1100, height)).into_drawing_area();
        root.fill(&WHITE)?;
        let root = root.titled(title, (FONT, 26))?;
        let t_max = records.iter().filter_map(|r| r.samples.last()).map(|s| s.time_s).fold(1.0, f64::max);
        for (panel, area) in panels.iter().zip(root.split_evenly((panels.len(), 1))) {
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for s in records.iter().flat_map(|r| &r.samples) {
                for v in [Some((panel.value)(s)), panel.reference.map(|f| f(s))].into_iter().flatten() {
                    if v.is_finite() {
                        lo = lo.min(v);
                        hi = hi.max(v);
                    }
                }
            }
            if !lo.is_finite() {
                (lo, hi) = (0.0, 1.0);
            }
            let pad = ((hi - lo) * 0.08).max(1e-3 * hi.abs().max(1.0));
            let mut chart = ChartBuilder::on(&area)
                .caption(panel.title, (FONT, 18))
                .margin(8)
                .x_label_area_size(36)
                .y_label_area_size(80)
                .build_cartesian_2d(0.0..t_max, (lo - pad)..(hi + pad))?;
            chart
                .configure_mesh()
                .x_desc("time (s)")
                .y_desc(panel.y_label)
                .label_style((FONT, 13))
                .axis_desc_style((FONT, 14))
                .draw()?;
            if let (Some(reference), Some(first)) = (panel.reference, records.first()) {
                let pts: Vec<(f64, f64)> = first.samples.iter().map(|s| (s.time_s, reference(s))).collect();
                chart
                    .draw_series(DashedLineSeries::new(pts, 6, 4, BLACK.stroke_width(1)))?
                    .label("reference (trim)")
                    .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK));
            }
            for (i, r) in records.iter().enumerate() {
                let color = PALETTE[i % PALETTE.len()];
                let pts: Vec<(f64, f64)> = r.samples.iter().map(|s| (s.time_s, (panel.value)(s))).collect();
                chart
                    .draw_series(LineSeries::new(pts, color.stroke_width(2)))?
                    .label(r.controller.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2)));
                if let (Some(i), Some(scale)) = (panel.lpv, r.samples.first().and_then(|s| s.lpv).map(|_| lpv_scale(panel))) {
                    let pts: Vec<(f64, f64)> = r.samples.iter().filter_map(|s| s.lpv.map(|l| (s.time_s, l[i] * scale))).collect();
                    let lpv_color = color.mix(0.6);
                    chart
                        .draw_series(DashedLineSeries::new(pts, 4, 3, lpv_color.stroke_width(2)))?
                        .label(format!("{} (LPV model)", r.controller))
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], lpv_color.stroke_width(2)));
                }
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .label_font((FONT, 13))
                .position(SeriesLabelPosition::UpperRight)
                .draw()?;
        }
        root.present()?;
    }
    std::fs::rename(&tmp, path)?;
    Ok(())
}

/// Writes morph.png, inputs.png and states.png into `dir`; returns their paths.
pub fn write_plots(dir: &Path, scenario: &str, records: &[FlightRecord]) -> PlotResult<Vec<PathBuf>> {
    let morph = [Panel {
        title: "morphing ratio xi (solid) and its command",
        y_label: "xi",
        value: |s| s.xi,
        reference: Some(|s| s.xi_command),
        lpv: None,
    }];
    let inputs = [
        Panel { title: "elevator", y_label: "elevator (deg)", value: |s| s.elevator.to_degrees(), reference: None, lpv: None },
        Panel { title: "throttle", y_label: "throttle (%)", value: |s| 100.0 * s.throttle, reference: None, lpv: None },
    ];
    let states = [
        Panel {
            title: "airspeed",
            y_label: "V (m/s)",
            value: |s| s.state.airspeed,
            reference: Some(|s| s.reference[0]),
            lpv: Some(0),
        },
        Panel {
            title: "angle of attack",
            y_label: "alpha (deg)",
            value: |s| s.state.alpha.to_degrees(),
            reference: Some(|s| s.reference[1].to_degrees()),
            lpv: Some(1),
        },
        Panel {
            title: "pitch angle",
            y_label: "theta (deg)",
            value: |s| s.state.theta.to_degrees(),
            reference: Some(|s| s.reference[2].to_degrees()),
            lpv: Some(2),
        },
        Panel {
            title: "pitch rate",
            y_label: "q (deg/s)",
            value: |s| s.state.pitch_rate.to_degrees(),
            reference: Some(|s| s.reference[3].to_degrees()),
            lpv: Some(3),
        },
        Panel {
            title: "altitude",
            y_label: "h (m)",
            value: |s| s.state.altitude,
            reference: Some(|s| s.reference[4]),
            lpv: Some(4),
        },
    ];
    let mut written = Vec::new();
    for (file, title, panels) in [
        ("morph.png", format!("{scenario}: morphing ratio"), &morph[..]),
        ("inputs.png", format!("{scenario}: elevator and throttle"), &inputs[..]),
        ("states.png", format!("{scenario}: states"), &states[..]),
    ] {
        let path = dir.join(file);
        draw(&path, &title, panels, records)?;
        written.push(path);
    }
    Ok(written)
}
