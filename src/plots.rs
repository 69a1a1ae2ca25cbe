//! PNG plots of a flight, after the paper's Figs. 3-11: the morphing ratio,
//! the inputs, and the five states against their trim reference, every
//! controller overlaid, axes in user units; the ground track (east against
//! north on equal scales, home, every mission item, the direction of flight and
//! the morph marked) and the altitude profile against the altitude targets and
//! the pass bands.
//!
//! Controllers often fly the same trajectory to the pixel. They are drawn as
//! nested strokes: the first controller on top and thinnest, each later one
//! under it and wider, so every controller's colour shows as a rim where they
//! agree. References and targets go over them, dashed. The time plots carry one
//! legend above the panels, outside the data.

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::prelude::*;

use missions::Scenario;

use crate::flight::{mission_points, FlightRecord, MissionPoint, Sample};

pub(crate) const FONT: &str = "sans-serif";
pub(crate) const PALETTE: [RGBColor; 6] = [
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

/// Renders a `size` PNG with `paint` beside `path`, then renames it into place:
/// a reader never sees half a PNG.
pub(crate) fn render(path: &Path, size: (u32, u32), paint: impl FnOnce(&Area) -> PlotResult<()>) -> PlotResult<()> {
    register_font();
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp: PathBuf = path.with_file_name(format!(".tmp-{}-{name}", std::process::id()));
    let rendered = (|| -> PlotResult<()> {
        {
            let root = BitMapBackend::new(&tmp, size).into_drawing_area();
            root.fill(&WHITE)?;
            paint(&root)?;
            root.present()?;
        }
        std::fs::rename(&tmp, path)?;
        Ok(())
    })();
    if rendered.is_err() {
        // A full disk must not leave the temporary file behind.
        let _ = std::fs::remove_file(&tmp);
    }
    rendered
}

/// A whole picture or a part of it.
pub(crate) type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

/// The legend box every plot uses.
pub(crate) fn legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> PlotResult<()>
where
    DB::ErrorType: 'static,
{
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font((FONT, 13))
        .position(position)
        .draw()?;
    Ok(())
}

/// Draws the grid and labels every chart of morphsim uses.
pub(crate) fn mesh<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>>,
    x_desc: &str,
    y_desc: &str,
) -> PlotResult<()>
where
    DB::ErrorType: 'static,
{
    chart.configure_mesh().x_desc(x_desc).y_desc(y_desc).label_style((FONT, 13)).axis_desc_style((FONT, 14)).draw()?;
    Ok(())
}

/// (low, high) of `values` with a margin, (0, 1) when there is no finite value.
pub(crate) fn padded_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        (lo, hi) = (0.0, 1.0);
    }
    // 8 % of the span; a flat line (span ~ 0) gets a span of 0.2 % of its magnitude.
    let scale = hi.abs().max(lo.abs()).max(1.0);
    let pad = if hi - lo > 1e-6 * scale { (hi - lo) * 0.08 } else { 1e-3 * scale };
    (lo - pad, hi + pad)
}

/// About `max` of `samples`, evenly spaced, always with the last: a line of a
/// few thousand points draws the same picture as the 0.01 s record.
fn thinned(samples: &[Sample], max: usize) -> impl Iterator<Item = &Sample> {
    let every = samples.len().div_ceil(max.max(1)).max(1);
    let last = samples.len().saturating_sub(1);
    samples.iter().enumerate().filter(move |(i, _)| i % every == 0 || *i == last).map(|(_, s)| s)
}

const LINE_POINTS: usize = 1500;

/// Stroke width of the `i`-th of `n` controllers: the first on top at 2 px, each
/// later one 2 px wider, drawn before it (see the module docs).
fn nested_width(i: usize, n: usize) -> u32 {
    debug_assert!(i < n);
    2 + 2 * i as u32
}

/// One entry of a figure-wide legend: a line sample (solid or dashed) and its label.
struct LegendEntry {
    label: String,
    color: RGBAColor,
    dashed: bool,
}

const LEGEND_ROW_PX: u32 = 30;

/// Draws `entries` in one row (wrapping) across `area`, outside every chart.
fn figure_legend(area: &Area, entries: &[LegendEntry]) -> PlotResult<()> {
    let (width, _) = area.dim_in_pixel();
    let font: TextStyle = (FONT, 14).into();
    let (mut x, mut y) = (90i32, 8i32);
    for e in entries {
        let text_w = area.estimate_text_size(&e.label, &font)?.0 as i32;
        if x + 40 + text_w > width as i32 - 10 {
            (x, y) = (90, y + 22);
        }
        let style = e.color.stroke_width(3);
        if e.dashed {
            for k in 0..3 {
                area.draw(&PathElement::new(vec![(x + 10 * k, y + 8), (x + 10 * k + 6, y + 8)], style))?;
            }
        } else {
            area.draw(&PathElement::new(vec![(x, y + 8), (x + 26, y + 8)], style))?;
        }
        area.draw(&Text::new(e.label.clone(), (x + 32, y), font.clone()))?;
        x += 32 + text_w + 24;
    }
    Ok(())
}

fn draw(path: &Path, title: &str, panels: &[Panel], records: &[FlightRecord]) -> PlotResult<()> {
    let height = 60 + LEGEND_ROW_PX + 260 * panels.len() as u32;
    render(path, (1100, height), |root| {
        let root = root.titled(title, (FONT, 26))?;
        let (legend_area, root) = root.split_vertically(LEGEND_ROW_PX);
        let mut entries = Vec::new();
        if panels.iter().any(|p| p.reference.is_some()) {
            entries.push(LegendEntry { label: "reference (trim)".into(), color: BLACK.to_rgba(), dashed: true });
        }
        let lpv = panels.iter().any(|p| p.lpv.is_some());
        for (i, r) in records.iter().enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            entries.push(LegendEntry { label: r.controller.as_str().into(), color: color.to_rgba(), dashed: false });
            if lpv && r.samples.first().is_some_and(|s| s.lpv.is_some()) {
                entries.push(LegendEntry { label: format!("{} (LPV model)", r.controller), color: color.mix(0.6), dashed: true });
            }
        }
        figure_legend(&legend_area, &entries)?;
        let t_max = records.iter().filter_map(|r| r.samples.last()).map(|s| s.time_s).fold(1.0, f64::max);
        for (panel, area) in panels.iter().zip(root.split_evenly((panels.len(), 1))) {
            let (lo, hi) = padded_range(
                records
                    .iter()
                    .flat_map(|r| &r.samples)
                    .flat_map(|s| [Some((panel.value)(s)), panel.reference.map(|f| f(s))].into_iter().flatten()),
            );
            let mut chart = ChartBuilder::on(&area)
                .caption(panel.title, (FONT, 18))
                .margin(8)
                .x_label_area_size(36)
                .y_label_area_size(80)
                .build_cartesian_2d(0.0..t_max, lo..hi)?;
            mesh(&mut chart, "time (s)", panel.y_label)?;
            let n = records.len();
            for (i, r) in records.iter().enumerate().rev() {
                let color = PALETTE[i % PALETTE.len()];
                let pts: Vec<(f64, f64)> = r.samples.iter().map(|s| (s.time_s, (panel.value)(s))).collect();
                chart.draw_series(LineSeries::new(pts, color.stroke_width(nested_width(i, n))))?;
            }
            for (i, r) in records.iter().enumerate() {
                if let (Some(k), Some(scale)) = (panel.lpv, r.samples.first().and_then(|s| s.lpv).map(|_| lpv_scale(panel))) {
                    let pts: Vec<(f64, f64)> = r.samples.iter().filter_map(|s| s.lpv.map(|l| (s.time_s, l[k] * scale))).collect();
                    let lpv_color = PALETTE[i % PALETTE.len()].mix(0.6);
                    chart.draw_series(DashedLineSeries::new(pts, 4, 3, lpv_color.stroke_width(2)))?;
                }
            }
            if let (Some(reference), Some(first)) = (panel.reference, records.first()) {
                let pts: Vec<(f64, f64)> = first.samples.iter().map(|s| (s.time_s, reference(s))).collect();
                chart.draw_series(DashedLineSeries::new(pts, 6, 4, BLACK.stroke_width(1)))?;
            }
        }
        Ok(())
    })
}

/// Where the morph moved: (start, end) sample indices of each stretch in which xi changed.
fn morph_stretches(samples: &[Sample]) -> Vec<(usize, usize)> {
    const MOVING_PER_S: f64 = 1e-4;
    let mut stretches = Vec::new();
    let mut start = None;
    for (k, w) in samples.windows(2).enumerate() {
        let dt = w[1].time_s - w[0].time_s;
        let moving = dt > 0.0 && ((w[1].xi - w[0].xi) / dt).abs() > MOVING_PER_S;
        match (start, moving) {
            (None, true) => start = Some(k),
            (Some(s0), false) => {
                stretches.push((s0, k));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s0) = start {
        stretches.push((s0, samples.len() - 1));
    }
    stretches
}

/// Arrowheads along a track every `spacing_m` of path, `size_m` long, pointing the way flown.
fn arrowheads(track: &[(f64, f64)], spacing_m: f64, size_m: f64) -> Vec<[(f64, f64); 3]> {
    let mut heads = Vec::new();
    let mut run = 0.5 * spacing_m;
    for w in track.windows(2) {
        let (de, dn) = (w[1].0 - w[0].0, w[1].1 - w[0].1);
        let len = de.hypot(dn);
        // Repeated points (and NaN) give no direction.
        if len.is_nan() || len <= 0.0 {
            continue;
        }
        run += len;
        if run >= spacing_m {
            run = 0.0;
            let (ue, un) = (de / len, dn / len);
            let tip = w[1];
            let back = (tip.0 - size_m * ue, tip.1 - size_m * un);
            let half = 0.45 * size_m;
            heads.push([tip, (back.0 - half * un, back.1 + half * ue), (back.0 + half * un, back.1 - half * ue)]);
        }
    }
    heads
}

/// Labels of the mission's points: the item's number, and the numbers of the
/// items without a position that follow it (run where it is reached) in brackets.
fn point_labels(points: &[MissionPoint], item_count: usize) -> Vec<String> {
    points
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let next = points.get(k + 1).map_or(item_count, |q| usize::from(q.seq));
            let then: Vec<String> = (usize::from(p.seq) + 1..next).map(|i| i.to_string()).collect();
            if then.is_empty() {
                p.seq.to_string()
            } else {
                format!("{} ({})", p.seq, then.join(", "))
            }
        })
        .collect()
}

/// The ground track: east against north on equal scales (a circle looks round),
/// home and every mission item marked and numbered, loiter circles dashed at
/// their radius, arrowheads in the direction of flight, and where the morph
/// started (circle) and ended (square).
fn draw_track(
    path: &Path,
    title: &str,
    records: &[FlightRecord],
    points: &[MissionPoint],
    labels: &[String],
    before_first: &str,
) -> PlotResult<()> {
    render(path, (1000, 1000), |root| {
        let root = root.titled(title, (FONT, 26))?;
        let track = |r: &FlightRecord| -> Vec<(f64, f64)> {
            thinned(&r.samples, LINE_POINTS).map(|s| (s.state.east, s.state.north)).collect()
        };
        let mut east: Vec<f64> = vec![0.0];
        let mut north: Vec<f64> = vec![0.0];
        for r in records {
            for (e, n) in track(r) {
                east.push(e);
                north.push(n);
            }
        }
        for p in points {
            let r = p.radius_m.unwrap_or(0.0);
            east.extend([p.east_m - r, p.east_m + r]);
            north.extend([p.north_m - r, p.north_m + r]);
        }
        let (e_lo, e_hi) = padded_range(east.into_iter());
        let (n_lo, n_hi) = padded_range(north.into_iter());
        // Equal scales: widen the narrower range to the plotting area's aspect.
        let build = |e: (f64, f64), n: (f64, f64)| {
            ChartBuilder::on(&root).margin(12).x_label_area_size(40).y_label_area_size(80).build_cartesian_2d(e.0..e.1, n.0..n.1)
        };
        let (w_px, h_px) = build((e_lo, e_hi), (n_lo, n_hi))?.plotting_area().dim_in_pixel();
        let m_per_px = ((e_hi - e_lo) / f64::from(w_px.max(1))).max((n_hi - n_lo) / f64::from(h_px.max(1)));
        let (ec, nc) = (0.5 * (e_lo + e_hi), 0.5 * (n_lo + n_hi));
        let (he, hn) = (0.5 * m_per_px * f64::from(w_px), 0.5 * m_per_px * f64::from(h_px));
        let mut chart = build((ec - he, ec + he), (nc - hn, nc + hn))?;
        mesh(&mut chart, "east of home (m)", "north of home (m)")?;
        for p in points {
            if let Some(r) = p.radius_m.filter(|r| *r > 0.0) {
                let circle: Vec<(f64, f64)> = (0..=96)
                    .map(|k| {
                        let a = f64::from(k) / 96.0 * std::f64::consts::TAU;
                        (p.east_m + r * a.sin(), p.north_m + r * a.cos())
                    })
                    .collect();
                chart.draw_series(DashedLineSeries::new(circle, 6, 4, BLACK.mix(0.5).stroke_width(1)))?;
            }
        }
        let n = records.len();
        for (i, r) in records.iter().enumerate().rev() {
            let color = PALETTE[i % PALETTE.len()];
            let width = nested_width(i, n);
            // Segment by segment: plotters fills a thick polyline as one polygon,
            // so where a track retraces itself (a second lap) the overlap would cancel out.
            let pts = track(r);
            chart
                .draw_series(pts.windows(2).map(|w| PathElement::new(vec![w[0], w[1]], color.stroke_width(width))))?
                .label(r.controller.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2)));
        }
        if let Some(first) = records.first() {
            let pts = track(first);
            let length_m: f64 = pts.windows(2).map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1)).sum();
            let heads = arrowheads(&pts, (length_m / 14.0).max(1.0), 16.0 * m_per_px);
            chart
                .draw_series(heads.into_iter().map(|h| Polygon::new(h.to_vec(), BLACK.filled())))?
                .label("direction of flight")
                .legend(|(x, y)| Polygon::new(vec![(x + 16, y), (x + 4, y - 5), (x + 4, y + 5)], BLACK.filled()));
        }
        let mut morph_labelled = false;
        for (i, r) in records.iter().enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            for (start, end) in morph_stretches(&r.samples) {
                let at = |k: usize| (r.samples[k].state.east, r.samples[k].state.north);
                let start_mark = chart.draw_series(std::iter::once(Circle::new(at(start), 7, color.stroke_width(3))))?;
                let (xs, xe) = (r.samples[start].xi, r.samples[end].xi);
                if !morph_labelled {
                    morph_labelled = true;
                    start_mark
                        .label(format!("morph starts (xi {xs:.2}) / ends (xi {xe:.2})"))
                        .legend(move |(x, y)| Circle::new((x + 9, y), 5, BLACK.stroke_width(2)));
                }
                chart.draw_series(std::iter::once(
                    EmptyElement::at(at(end)) + Rectangle::new([(-6, -6), (6, 6)], color.stroke_width(3)),
                ))?;
            }
        }
        let mark = RGBColor(120, 40, 140);
        chart
            .draw_series(points.iter().zip(labels).map(|(p, label)| {
                // On a white patch: a track or an arrowhead under the number must not hide it.
                let width_px = 9 * label.chars().count() as i32 + 4;
                EmptyElement::at((p.east_m, p.north_m))
                    + Cross::new((0, 0), 7, mark.stroke_width(3))
                    + Rectangle::new([(8, -24), (8 + width_px, -4)], WHITE.mix(0.85).filled())
                    + Text::new(label.clone(), (10, -22), (FONT, 16).into_font().color(&mark))
            }))?
            .label("mission item: number (items run there)")
            .legend(move |(x, y)| Cross::new((x + 9, y), 5, mark.stroke_width(2)));
        let home_label = if before_first.is_empty() { "home".to_owned() } else { format!("home ({before_first})") };
        chart
            .draw_series(std::iter::once(
                EmptyElement::at((0.0, 0.0))
                    + TriangleMarker::new((0, 0), 9, BLACK.filled())
                    + Text::new(home_label, (10, 4), (FONT, 16)),
            ))?
            .label("home")
            .legend(|(x, y)| TriangleMarker::new((x + 9, y), 5, BLACK.filled()));
        legend(&mut chart, SeriesLabelPosition::UpperLeft)
    })
}

/// The altitude profile: altitude against time with the target the autopilot
/// flew (dashed), the mission's altitude target at each item reached (marks)
/// and the pass criteria's altitude bands (grey, from their `after_s`).
fn draw_altitude(
    path: &Path,
    title: &str,
    scenario: &Scenario,
    records: &[FlightRecord],
    points: &[MissionPoint],
) -> PlotResult<()> {
    render(path, (1100, 560), |root| {
        let root = root.titled(title, (FONT, 26))?;
        let t_max = records.iter().filter_map(|r| r.samples.last()).map(|s| s.time_s).fold(1.0, f64::max);
        let bands: Vec<(f64, [f64; 2])> =
            scenario.pass.iter().filter_map(|p| p.altitude_band_m.map(|b| (p.after_s, b))).collect();
        let target_of = |seq: u16| points.iter().find(|p| p.seq == seq).and_then(|p| p.altitude_m);
        let reached: Vec<(f64, f64)> =
            records.iter().flat_map(|r| &r.reached).filter_map(|r| target_of(r.seq).map(|h| (r.time_s, h))).collect();
        let (lo, hi) = padded_range(
            records
                .iter()
                .flat_map(|r| thinned(&r.samples, LINE_POINTS))
                .flat_map(|s| [s.state.altitude, s.reference[4]])
                .chain(bands.iter().flat_map(|(_, b)| *b))
                .chain(reached.iter().map(|(_, h)| *h)),
        );
        let mut chart = ChartBuilder::on(&root)
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(80)
            .build_cartesian_2d(0.0..t_max, lo..hi)?;
        mesh(&mut chart, "time (s)", "altitude (m AMSL)")?;
        let grey = RGBColor(150, 150, 150);
        for (k, (after, band)) in bands.iter().enumerate() {
            for h in band {
                let series = chart.draw_series(LineSeries::new(vec![(*after, *h), (t_max, *h)], grey.stroke_width(2)))?;
                if k == 0 && *h == band[0] {
                    series
                        .label("pass: altitude band")
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], grey.stroke_width(2)));
                }
            }
        }
        let n = records.len();
        for (i, r) in records.iter().enumerate().rev() {
            let color = PALETTE[i % PALETTE.len()];
            let pts: Vec<(f64, f64)> = thinned(&r.samples, LINE_POINTS).map(|s| (s.time_s, s.state.altitude)).collect();
            chart
                .draw_series(LineSeries::new(pts, color.stroke_width(nested_width(i, n))))?
                .label(r.controller.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2)));
        }
        // Over the aircraft's lines, white-edged, so the target shows where they fly on it.
        if let Some(first) = records.first() {
            let pts: Vec<(f64, f64)> = thinned(&first.samples, LINE_POINTS).map(|s| (s.time_s, s.reference[4])).collect();
            chart.draw_series(LineSeries::new(pts.clone(), WHITE.mix(0.7).stroke_width(4)))?;
            chart
                .draw_series(DashedLineSeries::new(pts, 8, 5, BLACK.stroke_width(2)))?
                .label("altitude target flown")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK.stroke_width(2)));
        }
        let mark = RGBColor(120, 40, 140);
        if !reached.is_empty() {
            chart
                .draw_series(reached.iter().map(|p| Cross::new(*p, 6, mark.stroke_width(2))))?
                .label("item reached: its altitude target")
                .legend(move |(x, y)| Cross::new((x + 9, y), 5, mark.stroke_width(2)));
        }
        legend(&mut chart, SeriesLabelPosition::LowerRight)
    })
}

/// Writes morph.png, inputs.png, states.png, track.png and altitude.png into
/// `dir`; returns their paths.
pub fn write_plots(dir: &Path, scenario: &Scenario, records: &[FlightRecord]) -> PlotResult<Vec<PathBuf>> {
    let name = &scenario.name;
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
        ("morph.png", format!("{name}: morphing ratio"), &morph[..]),
        ("inputs.png", format!("{name}: elevator and throttle"), &inputs[..]),
        ("states.png", format!("{name}: states"), &states[..]),
    ] {
        let path = dir.join(file);
        draw(&path, &title, panels, records)?;
        written.push(path);
    }
    let home = records.first().map(|r| r.home).unwrap_or_default();
    let mission = scenario.mission();
    let points = mission.as_ref().map(|m| mission_points(m, &home)).unwrap_or_default();
    let item_count = mission.as_ref().map_or(0, |m| m.items.len());
    let labels = point_labels(&points, item_count);
    let first_point = points.first().map_or(item_count, |p| usize::from(p.seq));
    let before_first: Vec<String> = (0..first_point).map(|i| i.to_string()).collect();
    let path = dir.join("track.png");
    draw_track(&path, &format!("{name}: ground track"), records, &points, &labels, &before_first.join(", "))?;
    written.push(path);
    let path = dir.join("altitude.png");
    draw_altitude(&path, &format!("{name}: altitude profile"), scenario, records, &points)?;
    written.push(path);
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A render that fails after its temporary file exists (here the rename, onto a
    /// directory; on a full disk, the PNG's write) leaves no temporary file behind.
    #[test]
    fn a_failed_render_leaves_no_temporary_file() {
        let dir = std::env::temp_dir().join(format!("morphsim-plots-{}", std::process::id()));
        let target = dir.join("blocked.png");
        std::fs::create_dir_all(target.join("occupied")).unwrap();
        assert!(render(&target, (32, 32), |_| Ok(())).is_err());
        let left: Vec<_> = std::fs::read_dir(&dir).unwrap().filter_map(|e| e.ok()).map(|e| e.file_name()).collect();
        assert_eq!(left, [std::ffi::OsString::from("blocked.png")], "temporary files left: {left:?}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
