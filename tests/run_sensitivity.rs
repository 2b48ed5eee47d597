//! `sensitivity` on the rigid model: the derivatives of the residual libration, the largest
//! |α| and the largest base displacement of the Fig. 4.2 climb (with an anchor, so that all
//! five parameters act) against central differences of independent runs at rtol 1e-10, to
//! 0.1 %; the CLI's JSON and its refusals.

mod common;

use space_elevator::run::{forward_sensitivities, Runner};
use space_elevator::scenario::{Override, Scenario};

const KEYS: [&str; 5] = [
    "climbers[0].mass_kg",
    "base.mass_kg",
    "base.anchor_stiffness_n_m",
    "base.anchor_damping_n_s_m",
    "base.torsional_stiffness_n_m_rad",
];
const VALUES: [f64; 5] = [800.0, 5.0e7, 10.0, 1.0e5, 1.0e14];

fn scenario(values: &[f64]) -> Scenario {
    let mut o: Vec<Override> = KEYS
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
    ] {
        o.push(Override::parse(extra).unwrap());
    }
    Scenario::load(std::path::Path::new("scenarios/thesis-fig4-2.toml"), &o).unwrap()
}

fn outputs(values: &[f64]) -> [f64; 3] {
    let r = Runner::new(&scenario(values)).run().unwrap();
    let s = &r.summary;
    [
        s.residual_libration_rad.unwrap(),
        s.max_abs_libration_rad,
        s.detail_f64("max_abs_base_displacement_m").unwrap(),
    ]
}

#[test]
fn rigid_sensitivities_match_central_differences_of_independent_runs() {
    let s = scenario(&VALUES);
    let mut model = space_elevator::model::build(&s).unwrap();
    let keys: Vec<String> = KEYS.iter().map(|k| k.to_string()).collect();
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
    // The values are the plain run's, to the runs' accuracy (the residual, 2e-7 rad, is
    // what the climb leaves of an 8.6e-6 rad libration: 1e-6 of the latter).
    let plain = outputs(&VALUES);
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
    for (i, key) in KEYS.iter().enumerate() {
        // Larger steps where the output is nearly linear in the parameter and the effect is
        // small (the base's mass and damping), to stand above the runs' resolution.
        let h = if i == 1 || i == 3 { 1e-2 } else { 1e-3 } * VALUES[i];
        let mut up = VALUES;
        up[i] += h;
        let mut down = VALUES;
        down[i] -= h;
        let (a, b) = (outputs(&up), outputs(&down));
        for (k, o) in r.outputs.iter().enumerate() {
            let fd = (a[k] - b[k]) / (2.0 * h);
            let d = o.derivatives[i];
            // 0.1 % of the derivative, or the runs' own resolution (ten times the two runs'
            // difference in the output, over the step).
            let floor = noise[k] / h;
            assert!(
                (d - fd).abs() <= 1e-3 * d.abs() + floor,
                "d {} / d {key}: {d:e} vs central difference {fd:e} (floor {floor:e})",
                o.name
            );
            resolved += usize::from(d.abs() > 10.0 * floor);
        }
    }
    // Most derivatives stand above the runs' resolution (so the 0.1 % is tested there).
    assert!(resolved >= 9, "{resolved} of 15 resolved");
}
