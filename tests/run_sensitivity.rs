//! `sensitivity` on the rigid model: the derivatives of the residual libration, the largest
//! |α| and the largest base displacement of the Fig. 4.2 climb against central differences
//! of independent runs at rtol 1e-10, to 0.1 %: the masses, stiffnesses and damping (with an
//! anchor, so that all act), and the climber's motion (speed, time ratio, departure, from
//! and to, which move the arrival the residual is taken at).

use space_elevator::run::{forward_sensitivities, Runner};
use space_elevator::scenario::{Override, Scenario};

/// A study: keys, values, central-difference steps, and fixed overrides.
struct Study {
    keys: &'static [&'static str],
    values: &'static [f64],
    steps: &'static [f64],
    fixed: &'static [&'static str],
}

fn scenario(study: &Study, values: &[f64]) -> Scenario {
    let mut o: Vec<Override> = study
        .keys
        .iter()
        .zip(values)
        .map(|(k, v)| Override::parse(&format!("{k}={v:e}")).unwrap())
        .collect();
    // 20 days: the climb (15 days) and a libration period after it.
    for extra in [
        "run.rtol=1e-10",
        "run.duration_s=1.728e6",
        "run.method=\"bdf\"",
        "run.atol_base_m=1e-10",
        "run.atol_base_velocity_m_s=1e-12",
        "run.atol_alpha_rad=1e-16",
        "run.atol_alpha_rate_rad_s=1e-21",
    ]
    .iter()
    .chain(study.fixed)
    {
        o.push(Override::parse(extra).unwrap());
    }
    Scenario::load(std::path::Path::new("scenarios/thesis-fig4-2.toml"), &o).unwrap()
}

fn outputs(study: &Study, values: &[f64]) -> [f64; 3] {
    let r = Runner::new(&scenario(study, values)).run().unwrap();
    let s = &r.summary;
    [
        s.residual_libration_rad.unwrap(),
        s.max_abs_libration_rad,
        s.detail_f64("max_abs_base_displacement_m").unwrap(),
    ]
}

/// Each derivative against the central difference, to 0.1 % or to the runs' own resolution
/// (ten times the difference between the sensitivity run's and the plain run's value, over
/// the step); returns how many stand above ten times that resolution.
fn check(study: &Study) -> usize {
    let s = scenario(study, study.values);
    let mut model = space_elevator::model::build(&s).unwrap();
    let keys: Vec<String> = study.keys.iter().map(|k| k.to_string()).collect();
    let r = forward_sensitivities(model.as_mut(), &s.run, &s.releases, &keys).unwrap();
    let names: Vec<&str> = r.outputs.iter().map(|o| o.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "residual_libration_rad",
            "max_abs_libration_rad",
            "max_abs_base_displacement_m"
        ]
    );
    // The values are the plain run's, to the runs' accuracy (the residual is what the climb
    // leaves of a larger libration: 1e-6 of the latter).
    let plain = outputs(study, study.values);
    let mut noise = [0.0; 3];
    for (k, (o, p)) in r.outputs.iter().zip(plain).enumerate() {
        let scale = if k < 2 { plain[1] } else { p };
        assert!(
            (o.value - p).abs() <= 1e-6 * scale,
            "{}: {} vs {p}",
            o.name,
            o.value
        );
        noise[k] = 10.0 * (o.value - p).abs() + 1e-9 * p.abs();
    }
    let mut resolved = 0;
    for (i, key) in study.keys.iter().enumerate() {
        let h = study.steps[i];
        let (mut up, mut down) = (study.values.to_vec(), study.values.to_vec());
        up[i] += h;
        down[i] -= h;
        let (a, b) = (outputs(study, &up), outputs(study, &down));
        for (k, o) in r.outputs.iter().enumerate() {
            let fd = (a[k] - b[k]) / (2.0 * h);
            let d = o.derivatives[i];
            let floor = noise[k] / h;
            assert!(
                (d - fd).abs() <= 1e-3 * d.abs() + floor,
                "d {} / d {key}: {d:e} vs central difference {fd:e} (floor {floor:e})",
                o.name
            );
            resolved += usize::from(d.abs() > 10.0 * floor);
        }
    }
    resolved
}

#[test]
fn masses_stiffnesses_and_damping_match_central_differences_of_independent_runs() {
    let study = Study {
        keys: &[
            "climbers[0].mass_kg",
            "base.mass_kg",
            "base.anchor_stiffness_n_m",
            "base.anchor_damping_n_s_m",
            "base.torsional_stiffness_n_m_rad",
        ],
        values: &[800.0, 5.0e7, 10.0, 1.0e5, 1.0e14],
        // Larger steps where the output is nearly linear in the parameter and the effect is
        // small (the base's mass and damping), to stand above the runs' resolution.
        steps: &[0.8, 5.0e5, 1e-2, 1e3, 1e11],
        fixed: &[],
    };
    let resolved = check(&study);
    assert!(resolved >= 9, "{resolved} of 15 resolved");
}

#[test]
fn the_climbers_motion_moves_the_arrival_and_matches_central_differences() {
    // A climb from 2 % to 98 % of the length a day after the start, so that every motion
    // parameter can move both ways.
    let study = Study {
        keys: &[
            "climbers[0].speed_km_h",
            "climbers[0].time_ratio",
            "climbers[0].start_s",
            "climbers[0].from_fraction",
            "climbers[0].to_fraction",
        ],
        values: &[280.0, 0.1, 86400.0, 0.02, 0.98],
        // Small steps: the base's fast mode (ω ≈ 17 per τ) answers a moved ramp with a phase.
        steps: &[0.028, 1e-5, 60.0, 2e-6, 1e-4],
        fixed: &["run.duration_s=1.8144e6"],
    };
    let resolved = check(&study);
    assert!(resolved >= 10, "{resolved} of 15 resolved");
}
