//! `trim`, `envelope`, `lpv`: the aircraft's trims, envelope and linear models, printed.

use crate::*;

#[derive(Serialize)]
pub(crate) struct TrimPoint {
    xi: f64,
    alpha_deg: f64,
    theta_deg: f64,
    elevator_deg: f64,
    throttle_pct: f64,
    lift_coefficient: f64,
    paper_alpha_deg: f64,
    paper_elevator_deg: f64,
    paper_throttle_pct: f64,
}

pub(crate) fn trim_cmd(aircraft: &Aircraft, altitude: f64, airspeed: f64, json: bool) -> Result<ExitCode> {
    let mut points = Vec::new();
    for xi in paper::xi_grid() {
        let t = sim::trim(aircraft, airspeed, altitude, xi, 0.0).with_context(|| format!("trim at xi = {xi}"))?;
        points.push(TrimPoint {
            xi,
            alpha_deg: t.state.alpha.to_degrees(),
            theta_deg: t.state.theta.to_degrees(),
            elevator_deg: t.controls.elevator.to_degrees(),
            throttle_pct: 100.0 * t.controls.throttle,
            lift_coefficient: t.lift_coefficient,
            paper_alpha_deg: paper::alpha_e().eval(xi).to_degrees(),
            paper_elevator_deg: paper::elevator_e().eval(xi).to_degrees(),
            paper_throttle_pct: paper::throttle_e_pct().eval(xi),
        });
    }
    if json {
        say!("{}", serde_json::to_string_pretty(&json!({"altitude_m": altitude, "airspeed_mps": airspeed, "points": points}))?);
        return Ok(ExitCode::SUCCESS);
    }
    let paper_point = altitude == paper::TRIM_ALTITUDE_M && airspeed == paper::TRIM_AIRSPEED_MPS;
    say!("Level trim at {altitude} m, {airspeed} m/s ({})", aircraft.name);
    if !paper_point {
        say!("(the paper's curves hold at 5000 m, 40 m/s only; shown for reference)");
    }
    say!(
        "{:>4} {:>9} {:>9} {:>11} {:>11} {:>6} | {:>9} {:>11} {:>11} | {:>7} {:>7} {:>7}",
        "xi",
        "alpha_deg",
        "theta_deg",
        "elevator_deg",
        "throttle_pct",
        "C_L",
        "paper_a",
        "paper_de",
        "paper_dt",
        "err_a",
        "err_de",
        "err_dt"
    );
    for p in &points {
        say!(
            "{:>4.1} {:>9.3} {:>9.3} {:>12.3} {:>12.2} {:>6.3} | {:>9.3} {:>11.3} {:>11.2} | {:>7.3} {:>7.3} {:>7.3}",
            p.xi,
            p.alpha_deg,
            p.theta_deg,
            p.elevator_deg,
            p.throttle_pct,
            p.lift_coefficient,
            p.paper_alpha_deg,
            p.paper_elevator_deg,
            p.paper_throttle_pct,
            p.alpha_deg - p.paper_alpha_deg,
            p.elevator_deg - p.paper_elevator_deg,
            p.throttle_pct - p.paper_throttle_pct
        );
    }
    Ok(ExitCode::SUCCESS)
}

pub(crate) fn envelope_cmd(aircraft: &Aircraft, altitudes: &[f64], json: bool) -> Result<ExitCode> {
    let xis = [0.0, 0.25, 0.5, 0.75, 1.0];
    let mut table = Vec::new();
    for &h in altitudes {
        for &xi in &xis {
            let r = sim::envelope::speed_range(aircraft, h, xi, 0.0);
            table.push((h, xi, r));
        }
    }
    if json {
        let points: Vec<_> = table
            .iter()
            .map(|(h, xi, r)| match r {
                Ok(r) => {
                    json!({"altitude_m": h, "xi": xi, "min_airspeed_mps": r.min_airspeed, "max_airspeed_mps": r.max_airspeed})
                }
                Err(e) => json!({"altitude_m": h, "xi": xi, "error": e.to_string()}),
            })
            .collect();
        say!("{}", serde_json::to_string_pretty(&json!({"points": points}))?);
        return Ok(ExitCode::SUCCESS);
    }
    say!("Level-flight airspeed range, m/s (min from stall or alpha limit, max from thrust or alpha limit)");
    say_inline!("{:>10}", "altitude_m");
    for xi in xis {
        say_inline!(" | {:>15}", format!("xi = {xi}"));
    }
    say!("");
    for row in table.chunks(xis.len()) {
        say_inline!("{:>10}", row[0].0);
        for (_, _, r) in row {
            match r {
                Ok(r) => say_inline!(" | {:>6.1} .. {:>5.1}", r.min_airspeed, r.max_airspeed),
                Err(_) => say_inline!(" | {:>15}", "no trim"),
            }
        }
        say!("");
    }
    Ok(ExitCode::SUCCESS)
}

pub(crate) fn rows<const R: usize, const C: usize>(m: &nalgebra::SMatrix<f64, R, C>) -> Vec<Vec<f64>> {
    (0..R).map(|r| (0..C).map(|c| m[(r, c)]).collect()).collect()
}

pub(crate) fn print_matrix<const R: usize, const C: usize>(name: &str, m: &nalgebra::SMatrix<f64, R, C>) {
    say!("{name} =");
    for r in 0..R {
        let row: Vec<String> = (0..C).map(|c| format!("{:>12.5e}", m[(r, c)])).collect();
        say!("  [{}]", row.join(" "));
    }
}

pub(crate) fn lpv_cmd(aircraft: &Aircraft, ts: f64, degree: usize, altitude: f64, airspeed: f64, json: bool) -> Result<ExitCode> {
    anyhow::ensure!(ts.is_finite() && ts > 0.0 && ts <= 10.0, "--sample-time must be in (0, 10] s, got {ts}");
    let fit = LpvModel::fit(aircraft, airspeed, altitude, degree)?;
    let m = &fit.model;
    let grid = paper::xi_grid();
    if json {
        let coeff = |k: usize| json!({"a": rows(&m.a[k]), "b": rows(&m.b[k]), "e": rows(&m.e[k])});
        let discrete: Vec<_> = grid
            .iter()
            .map(|&xi| {
                let d = m.discretise(xi, ts);
                json!({"xi": xi, "ad": rows(&d.ad), "bd": rows(&d.bd), "ed": rows(&d.ed)})
            })
            .collect();
        let mode_list: Vec<_> = fit
            .jacobians
            .iter()
            .zip(grid)
            .map(|(j, xi)| {
                let ms: Vec<_> = modes(&j.a)
                    .iter()
                    .map(|md| {
                        json!({"name": md.name, "re": md.eigenvalue.re, "im": md.eigenvalue.im,
                        "natural_frequency_rad_s": md.natural_frequency, "damping_ratio": md.damping_ratio})
                    })
                    .collect();
                json!({"xi": xi, "modes": ms})
            })
            .collect();
        let out = json!({
            "altitude_m": altitude, "airspeed_mps": airspeed, "degree": degree, "sample_time_s": ts,
            "state": ["airspeed_mps", "alpha_rad", "theta_rad", "pitch_rate_rad_s", "altitude_m"],
            "input": ["elevator_rad", "throttle_fraction"],
            "disturbance": ["lift_n", "drag_n", "moment_nm"],
            "continuous": (0..=degree).map(coeff).collect::<Vec<_>>(),
            "discrete": discrete,
            "residual": {"max_relative_a": fit.residual.max_relative_a, "max_relative_b": fit.residual.max_relative_b,
                "points": fit.residual.points.iter().map(|p| json!({"xi": p.0, "relative_a": p.1, "relative_b": p.2})).collect::<Vec<_>>()},
            "modes": mode_list,
        });
        say!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(ExitCode::SUCCESS);
    }
    say!("LPV model at {altitude} m, {airspeed} m/s, degree {degree} in xi; x = [V m/s, alpha rad, theta rad, q rad/s, h m], u = [elevator rad, throttle 0..1]");
    for k in 0..=degree {
        print_matrix(&format!("A{k}"), &m.a[k]);
        print_matrix(&format!("B{k}"), &m.b[k]);
    }
    say!(
        "fit residual ||A_fit - A||_F / ||A||_F: max {:.3e}; for B: max {:.3e}",
        fit.residual.max_relative_a,
        fit.residual.max_relative_b
    );
    for xi in [0.0, 1.0] {
        let d = m.discretise(xi, ts);
        print_matrix(&format!("Ad(xi = {xi}, Ts = {ts} s)"), &d.ad);
        print_matrix(&format!("Bd(xi = {xi}, Ts = {ts} s)"), &d.bd);
    }
    say!("modes of the Jacobian at each trim point (rad/s):");
    for (j, xi) in fit.jacobians.iter().zip(grid) {
        let text: Vec<String> = modes(&j.a)
            .iter()
            .map(|md| {
                if md.eigenvalue.im > 0.0 {
                    format!(
                        "{} {:.3}±{:.3}i (wn {:.3}, zeta {:.3})",
                        md.name, md.eigenvalue.re, md.eigenvalue.im, md.natural_frequency, md.damping_ratio
                    )
                } else {
                    format!("{} {:.3e}", md.name, md.eigenvalue.re)
                }
            })
            .collect();
        say!("  xi {xi:.1}: {}", text.join("; "));
    }
    Ok(ExitCode::SUCCESS)
}
