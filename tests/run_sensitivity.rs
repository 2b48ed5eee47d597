//! `sensitivity` on the rigid model: the derivatives of the residual libration, the largest
//! |α| and the largest base displacement of the Fig. 4.2 climb against central differences
//! of independent runs at rtol 1e-10, to 0.1 %: the masses, stiffnesses and damping (with an
//! anchor, so that all act), and the climber's motion (speed, time ratio, departure, from
//! and to, which move the arrival the residual is taken at).

use space_elevator::run::{forward_sensitivities, Runner};
use space_elevator::scenario::{Override, Scenario};

/// A study: scenario file, keys, values, central-difference steps, fixed overrides and the
/// outputs (summary keys) to compare.
struct Study {
    file: &'static str,
    keys: &'static [&'static str],
    values: &'static [f64],
    steps: &'static [f64],
    fixed: &'static [&'static str],
    outputs: &'static [&'static str],
    /// How closely the sensitivity run's values agree with the plain run's (relative to the
    /// libration's largest for the libration outputs).
    value_tol: f64,
}

const RIGID_OUTPUTS: [&str; 3] = [
    "residual_libration_rad",
    "max_abs_libration_rad",
    "max_abs_base_displacement_m",
];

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
    Scenario::load(std::path::Path::new(study.file), &o).unwrap()
}

fn outputs(study: &Study, values: &[f64]) -> Vec<f64> {
    let r = Runner::new(&scenario(study, values)).run().unwrap();
    let s = &r.summary;
    study
        .outputs
        .iter()
        .map(|k| match *k {
            "residual_libration_rad" => s.residual_libration_rad.unwrap(),
            "max_abs_libration_rad" => s.max_abs_libration_rad,
            other => s
                .detail_f64(other)
                .unwrap_or_else(|| panic!("{other} in the summary")),
        })
        .collect()
}

/// Each derivative against the central difference, to 0.1 % or to the runs' own resolution
/// (ten times the difference between the sensitivity run's and the plain run's value, over
/// the step); returns how many stand above ten times that resolution.
fn check(study: &Study) -> usize {
    let s = scenario(study, study.values);
    let mut model = space_elevator::model::build(&s).unwrap();
    let keys: Vec<String> = study.keys.iter().map(|k| k.to_string()).collect();
    let r = forward_sensitivities(model.as_mut(), &s, &keys).unwrap();
    let names: Vec<&str> = r.outputs.iter().map(|o| o.name.as_str()).collect();
    assert_eq!(names, study.outputs);
    // The values are the plain run's, to the runs' accuracy (the residual is what the climb
    // leaves of a larger libration: 1e-6 of the latter).
    let plain = outputs(study, study.values);
    let mut noise = vec![0.0; plain.len()];
    for (k, (o, &p)) in r.outputs.iter().zip(&plain).enumerate() {
        let scale = if k < 2 { plain[1] } else { p };
        assert!(
            (o.value - p).abs() <= study.value_tol * scale,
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
        file: "scenarios/thesis-fig4-2.toml",
        outputs: &RIGID_OUTPUTS,
        value_tol: 1e-6,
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
        file: "scenarios/thesis-fig4-2.toml",
        outputs: &RIGID_OUTPUTS,
        value_tol: 1e-6,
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

#[test]
fn the_finite_elements_sensitivities_by_rebuilt_models_match_central_differences() {
    // 20 elements; ∂f/∂p from models rebuilt with each key moved (the finite element has no
    // parameters of its own), its equilibrium's sensitivity as the initial one. (With
    // damping the stress's extrema are not found by rootfinding, so the run's maximum stress
    // is a maximum over rows, not differentiated.)
    let study = Study {
        file: "scenarios/fem-fig4-2.toml",
        // BDF of order ≤ 2 (the scenario's): the two runs' steps differ, and so do their
        // values, by 3e-5 of the base's displacement.
        value_tol: 1e-4,
        outputs: &[
            "residual_libration_rad",
            "max_abs_libration_rad",
            "max_abs_base_displacement_m",
            "max_abs_tip_extension_m",
        ],
        keys: &[
            "climbers[0].mass_kg",
            "ribbon.modulus_pa",
            "base.mass_kg",
            "finite_element.damping_ratio",
            "climbers[0].speed_km_h",
        ],
        values: &[800.0, 1.0e12, 5.0e7, 0.01, 280.0],
        steps: &[0.8, 1e9, 5e5, 1e-4, 0.028],
        fixed: &["finite_element.elements=20", "run.atol_modal=1e-13"],
    };
    let resolved = check(&study);
    assert!(resolved >= 10, "{resolved} of 20 resolved");
}

#[test]
fn the_elastic_ribbons_sensitivities_by_rebuilt_models_match_central_differences() {
    // N = M = 3 (Fig. 5.5's), damped, to just past the arrival.
    let study = Study {
        file: "scenarios/thesis-fig5-5.toml",
        value_tol: 1e-5,
        outputs: &[
            "residual_libration_rad",
            "max_abs_libration_rad",
            "max_abs_tip_extension_m",
            "max_tension_base_n",
        ],
        keys: &[
            "climbers[0].mass_kg",
            "ribbon.modulus_pa",
            "elastic.damping_ratio",
            "ribbon.max_area_m2",
            "climbers[0].speed_km_h",
        ],
        values: &[800.0, 1.0e12, 0.01, 1.0e-5, 280.0],
        steps: &[0.8, 1e9, 1e-4, 1e-8, 0.028],
        fixed: &["run.duration_s=1.45e6"],
    };
    let resolved = check(&study);
    assert!(resolved >= 10, "{resolved} of 20 resolved");
}

#[test]
fn the_elastic_ribbon_at_n5_m20_matches_central_differences() {
    // N = 5, M = 20 on the Legendre basis, damped, to just past the arrival.
    let study = Study {
        file: "scenarios/thesis-fig5-5.toml",
        value_tol: 1e-5,
        outputs: &[
            "residual_libration_rad",
            "max_abs_libration_rad",
            "max_abs_tip_extension_m",
            "max_tension_base_n",
        ],
        keys: &[
            "climbers[0].mass_kg",
            "ribbon.modulus_pa",
            "ribbon.max_area_m2",
            "climbers[0].speed_km_h",
            "climbers[0].time_ratio",
        ],
        values: &[800.0, 1.0e12, 1.0e-5, 280.0, 0.1],
        steps: &[0.8, 1e9, 1e-8, 0.028, 1e-5],
        fixed: &[
            "run.duration_s=1.45e6",
            "elastic.damping_ratio=0.01",
            "elastic.longitudinal_modes=5",
            "elastic.lateral_modes=20",
            "elastic.basis=\"legendre\"",
        ],
    };
    let resolved = check(&study);
    assert!(resolved >= 12, "{resolved} of 20 resolved");
}
