//! The tethered pendulum (src/pendulum/), the worked example of docs/adding-a-model.md: its
//! Jacobi integral, its exact Jacobian, its closed-form libration frequency, and the commands
//! `run`, `sweep` and `plan` on it from the command line.

mod common;
use common::bin;

use space_elevator::pendulum::PendulumModel;
use space_elevator::run::run_scenario;
use space_elevator::scenario::Scenario;
use space_elevator::solver::{Jacobian, JacobianMatrix, OdeSystem};

const DESIGN: &str = "model = \"pendulum\"\n[earth]\nrotation_rate_rad_s = 7.27220521664304e-5\n[ribbon]\nlength_m = 1.0e8\n";

fn scenario(body: &str) -> Scenario {
    Scenario::from_toml(&format!("{DESIGN}{body}"), "test", &[]).unwrap()
}

/// A heavy climber (a quarter of the tip mass) parked at 0.4 L for the whole run: its leg
/// starts after the run ends.
const PARKED: &str = "[pendulum]\ntip_mass_kg = 2000.0\n[[climbers]]\nmass_kg = 500.0\nstart_s = 1.0e9\nfrom_fraction = 0.4\nto_fraction = 0.5\nspeed_km_h = 100.0\ntime_ratio = 0.1\n";

const FREE_RUN: &str = "[initial]\nalpha_rad = 1.0e-3\n[run]\nduration_s = 1.728e6\noutput_interval_s = 600.0\nrtol = 1e-11\natol_alpha_rad = 1e-16\natol_alpha_rate_rad_s = 1e-21\naccept_overstress = true\n";

#[test]
fn jacobi_integral_is_conserved_without_damping_with_parked_climbers() {
    let s = scenario(&format!("{PARKED}{FREE_RUN}"));
    let r = run_scenario(&s, &mut |_| {}).unwrap();
    let e = r.table.column("libration_energy_j").unwrap();
    let e0 = e[0];
    assert!(e0 > 0.0);
    let drift = e.iter().map(|v| ((v - e0) / e0).abs()).fold(0.0, f64::max);
    assert!(
        drift < 1e-7,
        "relative drift of the Jacobi integral {drift:e}"
    );
}

#[test]
fn damping_takes_the_energy_at_twice_zeta_w0() {
    let s = scenario(&format!("[pendulum]\ndamping_ratio = 0.05\n{FREE_RUN}"));
    let w0 = PendulumModel::from_scenario(&s).unwrap().w0;
    let r = run_scenario(&s, &mut |_| {}).unwrap();
    let e = r.table.column("libration_energy_j").unwrap();
    let tau_end = s.run.duration_s.unwrap() * s.earth.rotation_rate_rad_s;
    let rate = -(e.last().unwrap() / e[0]).ln() / tau_end;
    let expected = 2.0 * 0.05 * w0;
    assert!(
        ((rate - expected) / expected).abs() < 0.05,
        "decay rate {rate} per τ against 2ζW0 = {expected}"
    );
    assert!(
        e.windows(2).all(|p| p[1] <= p[0] * (1.0 + 1e-9)),
        "E never grows"
    );
}

#[test]
fn jacobian_is_the_derivative_of_the_right_hand_side() {
    let s = scenario(
        "[pendulum]\ntip_mass_kg = 3000.0\n[[climbers]]\nmass_kg = 500.0\nfrom_fraction = 0.1\nto_fraction = 0.9\nspeed_km_h = 2000.0\ntime_ratio = 0.3\n[run]\naccept_overstress = true\n",
    );
    let mut m = PendulumModel::from_scenario(&s).unwrap();
    let arrival = m.climbers[0].final_arrival();
    let mut worst: f64 = 0.0;
    for (k, (a, ap)) in [(0.0, 0.0), (0.1, -0.05), (-0.3, 0.2), (0.02, 0.5)]
        .into_iter()
        .enumerate()
    {
        for tau in [0.3, 0.5, 0.8].map(|f| f * arrival + 0.01 * k as f64) {
            let y = [a, ap];
            let mut f = [0.0; 2];
            m.rhs(tau, &y, &mut f).unwrap();
            let mut data = vec![0.0; 4];
            let mut jac = JacobianMatrix::dense(&mut data, 2);
            m.jacobian(tau, &y, &f, &mut jac).unwrap();
            for c in 0..2 {
                let h = 1e-6;
                let (mut yp, mut ym) = (y, y);
                yp[c] += h;
                ym[c] -= h;
                let (mut fp, mut fm) = ([0.0; 2], [0.0; 2]);
                m.rhs(tau, &yp, &mut fp).unwrap();
                m.rhs(tau, &ym, &mut fm).unwrap();
                for r in 0..2 {
                    let fd = (fp[r] - fm[r]) / (2.0 * h);
                    let exact = jac.get(r, c);
                    worst = worst.max((fd - exact).abs() / exact.abs().max(1e-3));
                }
            }
        }
    }
    assert!(
        worst < 1e-7,
        "Jacobian against central differences: {worst:e}"
    );
}

/// The period between upward zero crossings of α, linearly interpolated, averaged.
fn measured_period_s(t: &[f64], alpha: &[f64]) -> f64 {
    let crossings: Vec<f64> = (1..t.len())
        .filter(|&i| alpha[i - 1] < 0.0 && alpha[i] >= 0.0)
        .map(|i| t[i - 1] + (t[i] - t[i - 1]) * -alpha[i - 1] / (alpha[i] - alpha[i - 1]))
        .collect();
    assert!(crossings.len() >= 3, "{} crossings", crossings.len());
    (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64
}

#[test]
fn libration_frequency_matches_the_period_of_a_run() {
    for body in ["", PARKED] {
        let s = scenario(&format!("{body}{FREE_RUN}").replace("1.0e-3", "1.0e-5"));
        let m = PendulumModel::from_scenario(&s).unwrap();
        let parked: Vec<f64> = m.climbers.iter().map(|c| c.kinematics(0.0)[0]).collect();
        let w = m.parked_frequency(&parked);
        let r = run_scenario(&s, &mut |_| {}).unwrap();
        let period = measured_period_s(
            &r.table.column("t_s").unwrap(),
            &r.table.column("alpha_rad").unwrap(),
        );
        let expected = 2.0 * std::f64::consts::PI / (w * m.omega);
        assert!(
            ((period - expected) / expected).abs() < 1e-6,
            "measured {period} s, closed form {expected} s (W = {w})"
        );
        if body.is_empty() {
            // The bare tether: W0² = (R/L)(1 − (R_G/(R + L))³).
            let e = s.earth;
            let rg = (e.gravitational_parameter_m3_s2 / e.rotation_rate_rad_s.powi(2)).cbrt();
            let w0 = (e.radius_m / 1e8 * (1.0 - (rg / (e.radius_m + 1e8)).powi(3))).sqrt();
            assert!(
                (w - w0).abs() < 1e-12 && (w - 0.24451).abs() < 1e-5,
                "W0 = {w}"
            );
        } else {
            // The parked climber (a quarter of the tip mass at 0.4 L) changes W measurably.
            assert!((w - m.w0).abs() > 1e-3, "W = {w}, W0 = {}", m.w0);
        }
    }
}

fn summary(dir: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn run_sweep_and_plan_go_through_the_registry_from_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    bin()
        .args(["run", "scenarios/pendulum.toml", "--out"])
        .arg(&out)
        .assert()
        .success()
        .stdout(predicates::str::contains("tethered pendulum"));
    let s = summary(&out);
    assert_eq!(s["model"], "pendulum");
    let w = s["libration_frequency"].as_f64().unwrap();
    assert!((w - 0.2445).abs() < 1e-3, "W = {w}");
    // After arrival the pendulum swings freely: Eq. (4.23)'s residual with its own W is the
    // amplitude that follows.
    let res = s["residual_libration_rad"].as_f64().unwrap();
    let after = s["post_arrival_max_abs_libration_rad"].as_f64().unwrap();
    assert!(
        res > 1e-4 && ((res - after) / after).abs() < 1e-3,
        "{res} against {after}"
    );
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(header.starts_with(
        "t_s,t_days,alpha_rad,alpha_rate_rad_s,libration_energy_j,climber0_position_m"
    ));

    // The residual is linear in the climber's mass (Eq. 4.23: a small-angle response).
    let sweep = dir.path().join("sweep.csv");
    bin()
        .args([
            "sweep",
            "scenarios/pendulum.toml",
            "--param",
            "climbers[0].mass_kg=100,500",
            "--column",
            "final_libration_energy_j",
            "--out",
        ])
        .arg(&sweep)
        .assert()
        .success();
    let table = std::fs::read_to_string(&sweep).unwrap();
    let mut lines = table.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (res, energy) = (
        col("residual_libration_rad"),
        col("final_libration_energy_j"),
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 2, "{table}");
    assert!(
        ((rows[1][res] / rows[0][res]) - 5.0).abs() < 0.01,
        "{table}"
    );
    // The energy left goes as the amplitude squared.
    assert!(
        ((rows[1][energy] / rows[0][energy]) - 25.0).abs() < 0.05,
        "{table}"
    );

    bin()
        .args([
            "plan",
            "cancel",
            "scenarios/pendulum.toml",
            "--alpha-res-rad",
            "5e-4",
            "--simulate",
        ])
        .assert()
        .success()
        .stdout(predicates::str::contains("simulated: residual libration"));
}

#[test]
fn bad_pendulum_keys_are_refused_with_the_key_range_and_unit() {
    let dir = tempfile::tempdir().unwrap();
    for (set, needle) in [
        ("pendulum.damping_ratio=1.5", "[0, 1)"),
        ("pendulum.tip_mass_kg=-3", "kg"),
        ("initial.base_displacement_m=1", "fixed"),
    ] {
        bin()
            .args(["run", "scenarios/pendulum.toml", "--set", set, "--out"])
            .arg(dir.path().join("bad"))
            .assert()
            .code(2)
            .stderr(predicates::str::contains(set.split('=').next().unwrap()))
            .stderr(predicates::str::contains(needle));
    }
}
