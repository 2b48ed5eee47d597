//! `residual_libration_rad` (issue 19, item 3): the state at the last arrival projected on the
//! model's own libration mode agrees with the amplitude that follows, on every scenario with
//! an arrival and on varied designs of both flexible models (parking at 0.1–0.5 L, 2,000 kg
//! climbers, descents). Short runs, coarse meshes, a fine output grid.
//!
//! "The amplitude that follows" is measured two ways over the tail after the last arrival:
//! max |α| over the output rows, and the amplitude of a sinusoid at the mode's frequency
//! fitted to α by least squares (which leaves out what faster modes add to α: a lowest-mode
//! projection can only match max |α| where the other modes carry little α).
use nalgebra::{Matrix3, Vector3};
use space_elevator::run::{run_scenario, RunResult};
use space_elevator::scenario::{Override, Scenario};
use std::path::Path;

const DAY_S: f64 = 86_400.0;

fn run(path: &str, sets: &[&str]) -> RunResult {
    let mut o: Vec<Override> = sets.iter().map(|s| Override::parse(s).unwrap()).collect();
    o.push(Override::parse("run.output_interval_s=900").unwrap());
    let s = Scenario::load(Path::new(path), &o).unwrap();
    run_scenario(&s, &mut |_| {}).unwrap()
}

/// Residual of the summary, max |α| after the last arrival, and the fitted amplitude.
fn figures(r: &RunResult) -> (f64, f64, f64) {
    let s = &r.summary;
    let res = s.residual_libration_rad.expect("an arrival");
    let post = s.post_arrival_max_abs_libration_rad.expect("an arrival");
    let w = 2.0 * std::f64::consts::PI / (s.libration_period_days * DAY_S);
    let ta = s.last_arrival_days.unwrap() * DAY_S;
    let (t, a) = (
        r.table.column("t_s").unwrap(),
        r.table.column("alpha_rad").unwrap(),
    );
    // α ≈ p cos ω(t − t_a) + q sin ω(t − t_a) + c by least squares.
    let (mut n, mut rhs) = (Matrix3::zeros(), Vector3::zeros());
    for (t, a) in t.iter().zip(&a).filter(|(t, _)| **t > ta) {
        let (sn, cs) = (w * (t - ta)).sin_cos();
        let b = Vector3::new(cs, sn, 1.0);
        n += b * b.transpose();
        rhs += b * *a;
    }
    let x = n.lu().solve(&rhs).unwrap();
    let tail_days = (t.last().unwrap() - ta) / DAY_S;
    assert!(
        tail_days * w * DAY_S > 4.0 * std::f64::consts::PI,
        "a tail of at least two periods: {tail_days} days"
    );
    (res, post, x[0].hypot(x[1]))
}

/// Asserts the residual within `tol` of max |α| after arrival and of the fitted amplitude.
fn assert_agrees(label: &str, r: &RunResult, tol_max: f64) {
    let (res, post, fit) = figures(r);
    let (e_max, e_fit) = (res / post - 1.0, res / fit - 1.0);
    println!(
        "{label}: residual {res:.5e}, max|α| after {post:.5e} ({:+.3} %), fitted {fit:.5e} ({:+.3} %), Eq. 4.23 {:.5e}",
        100.0 * e_max,
        100.0 * e_fit,
        r.summary.residual_eq4_23_rad.unwrap()
    );
    assert!(
        e_max.abs() <= tol_max,
        "{label}: {e_max:+e} against max |α|"
    );
    assert!(e_fit.abs() <= 0.01, "{label}: {e_fit:+e} against the fit");
}

#[test]
fn every_scenario_with_an_arrival() {
    for (path, sets) in [
        ("scenarios/thesis-fig4-2.toml", vec![]),
        ("scenarios/thesis-fig4-3.toml", vec![]),
        ("scenarios/thesis-fig4-5.toml", vec![]),
        ("scenarios/thesis-fig5-5.toml", vec![]),
        (
            "scenarios/fem-fig4-2.toml",
            vec!["finite_element.elements=20"],
        ),
    ] {
        let r = run(path, &sets);
        assert_agrees(path, &r, 0.01);
    }
    // The release after the arrival changes the ribbon's mass: the residual is the state at
    // the arrival on the ribbon then (checked up to the release only).
    let r = run(
        "scenarios/release-at-geo.toml",
        &["releases[0].time_s=2.0e6", "run.duration_s=2.0e6"],
    );
    assert_agrees("release-at-geo (release after the run)", &r, 0.01);
}

/// Designs of a flexible scenario: parking at 0.1, 0.3, 0.5 L, a 2,000 kg climber, two
/// descents; fast climbers and 12-day tails keep the runs short.
fn designs(path: &str, mesh: &[&str], tol_descent: f64) {
    let cases: [(&str, &[&str], f64); 6] = [
        ("to 0.1 L", &["climbers[0].to_fraction=0.1"], 0.01),
        ("to 0.3 L", &["climbers[0].to_fraction=0.3"], 0.01),
        ("to 0.5 L", &["climbers[0].to_fraction=0.5"], 0.01),
        ("2,000 kg", &["climbers[0].mass_kg=2000"], 0.01),
        (
            "descent 0.5 → 0 L",
            &[
                "climbers[0].from_fraction=0.5",
                "climbers[0].to_fraction=0.0",
            ],
            tol_descent,
        ),
        (
            "descent 1 → 0.2 L",
            &[
                "climbers[0].from_fraction=1.0",
                "climbers[0].to_fraction=0.2",
            ],
            tol_descent,
        ),
    ];
    for (label, sets, tol) in cases {
        let mut all: Vec<&str> = mesh.to_vec();
        all.extend_from_slice(sets);
        let r = run(path, &all);
        assert_agrees(&format!("{path} {label}"), &r, tol);
    }
}

#[test]
fn elastic_designs() {
    // Measured: the two descents' residuals are 1.70 % and 1.75 % below max |α| after the
    // arrival, and within 1 % of the fitted lowest-mode amplitude: the lateral modes B_k, not
    // damped here (damping_ratio = 0), add that much α once the climber has come down.
    designs("scenarios/thesis-fig5-5.toml", &[], 0.02);
}

#[test]
fn finite_element_designs() {
    designs(
        "scenarios/fem-fig4-2.toml",
        &["finite_element.elements=20"],
        0.01,
    );
}

#[test]
fn the_band_route_agrees_with_the_dense_linearisation() {
    // What meshes beyond the dense size use (1,000 elements), against the dense
    // linearisation at 60 elements: frequency, and the projection of a state.
    use space_elevator::fem::FemModel;
    use space_elevator::model::Model;
    for to in ["1.0", "0.3"] {
        let o: Vec<Override> = [
            "finite_element.elements=60".to_string(),
            format!("climbers[0].to_fraction={to}"),
            "initial.alpha_rad=1e-3".into(),
        ]
        .iter()
        .map(|s| Override::parse(s).unwrap())
        .collect();
        let s = Scenario::load(Path::new("scenarios/fem-fig4-2.toml"), &o).unwrap();
        let mut m = FemModel::from_scenario(&s).unwrap();
        let dense = m.libration_mode().unwrap();
        let tau = space_elevator::model::libration::parked_tau(m.climbers());
        let band = m.libration_mode_banded(tau, String::new()).unwrap();
        let y = m.initial_state().to_vec();
        let ((a1, p1), (a2, p2)) = (dense.project(&y), band.project(&y));
        println!(
            "to {to}: ω {} / {}, amplitude {a1:e} / {a2:e}, phase {p1} / {p2}",
            dense.frequency, band.frequency
        );
        // Measured: at the tip ω 1.2e-3 above the dense one, amplitude 8e-4, phase 7e-4 rad;
        // at 0.3 L ω 2e-4, amplitude 8e-5, phase 2.1e-3 rad.
        assert!((band.frequency / dense.frequency - 1.0).abs() < 2e-3);
        assert!((a2 / a1 - 1.0).abs() < 2e-3 && (p2 - p1).abs() < 5e-3);
    }
}

/// The band route of the 1,000-element mesh (`cargo test --release --test residual -- --ignored`).
#[test]
#[ignore = "a 1,000-element run of 30 days"]
fn finite_element_1000_elements() {
    let r = run("scenarios/fem-fig4-2.toml", &["run.duration_s=3.2e6"]);
    assert!(r.summary.libration_frequency_source.contains("band"));
    assert_agrees("fem-fig4-2 at 1,000 elements", &r, 0.01);
}
