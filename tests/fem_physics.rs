//! Physics checks of the finite-element ribbon (issue 11, "Checks"): the aerodynamic loads
//! (drag in still air dissipates the Jacobi integral; a steady wind's static offset against
//! the rigid model's closed form, Eq. 4.42), and what the rigid model's α is for a string (the
//! Rayleigh quotient of a rigid rotation is the rigid model's W; the string's own pendulum mode
//! lies below it). Run with `cargo test --release --locked --test fem_physics`.

mod common;

use common::load_scenario;
use space_elevator::aero::AeroForceModel;
use space_elevator::fem::FemModel;
use space_elevator::linear_modes::BandMatrix;
use space_elevator::model::Model;
use space_elevator::rigid::{closed_form, RigidModel};
use space_elevator::scenario::Scenario;
use space_elevator::solver::OdeSystem;

fn wind(extra: &[&str]) -> Scenario {
    load_scenario("scenarios/fem-fig4-6.toml", extra)
}

/// dE/dτ along the right-hand side at (0, y): central differences of the Jacobi integral on
/// the line y + s ẏ (its derivative at s = 0 is ∇E·ẏ), extrapolated.
fn energy_rate(m: &mut FemModel, y: &[f64]) -> f64 {
    let n = m.dim();
    let mut f = vec![0.0; n];
    m.rhs(0.0, y, &mut f).unwrap();
    let at = |s: f64| -> Vec<f64> { y.iter().zip(&f).map(|(a, b)| a + s * b).collect() };
    let mut central =
        |h: f64| (m.jacobi_integral(0.0, &at(h)) - m.jacobi_integral(0.0, &at(-h))) / (2.0 * h);
    // Richardson: O(h⁴).
    let (d1, d2) = (central(2e-4), central(1e-4));
    (4.0 * d2 - d1) / 3.0
}

/// The equilibrium with node velocities of ~1 m/s (model units ~1.4e−4) and small lateral
/// displacements, held components untouched.
fn moving_state(m: &FemModel) -> Vec<f64> {
    let (d, b) = (m.d, m.block());
    let mut y = m.equilibrium_state().to_vec();
    for i in 0..m.nodes() {
        for c in 0..d {
            if m.is_free(i, c) {
                let k = (i * d + c) as f64;
                y[i * b + d + c] = 1.4e-4 * (0.7 * k + 0.3).sin();
                if c > 0 {
                    y[i * b + c] += 1e-7 * (1.3 * k).cos();
                }
            }
        }
    }
    y
}

#[test]
fn drag_in_still_air_does_negative_work() {
    // dE/dτ of the Jacobi integral along the right-hand side is the loads' power Σ f·ṙ: with
    // no wind every force law dissipates; without aerodynamics the same state conserves E.
    for (oop, law) in [
        ("false", AeroForceModel::Thesis),
        ("true", AeroForceModel::Thesis),
        ("false", AeroForceModel::CrossFlow),
        ("true", AeroForceModel::DragOnly),
    ] {
        let mut s = wind(&[
            "finite_element.elements=40",
            "finite_element.mesh=graded",
            "finite_element.refinement_length_m=2e4",
            "finite_element.grading_ratio=1000",
            &format!("finite_element.out_of_plane={oop}"),
        ]);
        let a = s.aerodynamics.as_mut().unwrap();
        a.wind_eastward_m_s = Some(0.0);
        a.force_model = law;
        let mut with = FemModel::from_scenario(&s).unwrap();
        s.aerodynamics = None;
        let mut without = FemModel::from_scenario(&s).unwrap();
        let y = moving_state(&with);
        // Σ m_i (a_i − a_i⁰)·v_i: the aerodynamic nodal forces' power (lumped masses).
        let (n, d, b) = (with.dim(), with.d, with.block());
        let (mut f1, mut f0) = (vec![0.0; n], vec![0.0; n]);
        with.rhs(0.0, &y, &mut f1).unwrap();
        without.rhs(0.0, &y, &mut f0).unwrap();
        let power: f64 = (0..with.nodes())
            .flat_map(|i| (0..d).map(move |c| (i, c)))
            .map(|(i, c)| {
                let k = i * b + d + c;
                with.mass[i] * (f1[k] - f0[k]) * y[k]
            })
            .sum();
        let rate = energy_rate(&mut with, &y);
        let rate0 = energy_rate(&mut without, &y);
        println!("{oop} {law:?}: power {power:e}, dE/dτ {rate:e}, without aerodynamics {rate0:e}");
        assert!(power < 0.0 && power.abs() > 1e-10, "{law:?}: {power:e}");
        // rate0 (zero exactly) is the differences' truncation error, which the same state's
        // two rates share.
        assert!(
            ((rate - rate0 - power) / power).abs() < 1e-4,
            "{rate:e} − {rate0:e} vs {power:e}"
        );
        assert!((rate0 / power).abs() < 1e-2, "{rate0:e} vs {power:e}");
        assert!(rate < 0.0, "{rate:e}");
    }
}

#[test]
fn jacobi_integral_decreases_monotonically_with_drag_in_still_air() {
    // The ribbon moving east at 10 m/s on a free 50,000 t base, no wind: the drag on the lowest
    // 100 km brakes it and E falls at every output (0.1 day apart) by more than the drift of
    // the same run without aerodynamics, which conserves E.
    let run = |aero: bool| {
        let mut s = wind(&[
            "finite_element.elements=20",
            "base.fixed=false",
            "base.mass_kg=5e7",
            "initial.base_velocity_m_s=10",
            "aerodynamics.wind_eastward_m_s=0",
            "run.rtol=1e-11",
            "run.max_order=5",
            "run.atol_base_m=1e-6",
            "run.atol_base_velocity_m_s=1e-10",
        ]);
        if !aero {
            s.aerodynamics = None;
        }
        let mut m = FemModel::from_scenario(&s).unwrap();
        let times: Vec<f64> = (0..=10)
            .map(|k| k as f64 * 0.1 * 2.0 * std::f64::consts::PI)
            .collect();
        let opts = space_elevator::run::solver_options(&mut m, &s.run);
        let y0 = m.initial_state().to_vec();
        let sol = space_elevator::solver::solve(&mut m, 0.0, &y0, &times, &opts).unwrap();
        let e: Vec<f64> = sol
            .t
            .iter()
            .zip(&sol.y)
            .map(|(t, y)| m.jacobi_integral(*t, y))
            .collect();
        (e, sol.y.last().unwrap()[m.d + 1] * m.l0 * m.omega)
    };
    let (e, v_end) = run(true);
    let (e0, _) = run(false);
    let drift = e0.iter().map(|v| (v - e0[0]).abs()).fold(0.0, f64::max);
    let steps: Vec<f64> = e.windows(2).map(|w| w[1] - w[0]).collect();
    println!(
        "1 day: E falls by {:e} (relative {:e}); without drag drift {drift:e}; base velocity 10 → {v_end} m/s; steps {steps:?}",
        e[0] - e[e.len() - 1],
        (e[0] - e[e.len() - 1]) / e[0].abs()
    );
    assert!(
        steps.iter().all(|d| *d < -10.0 * drift),
        "{steps:?}, drift {drift:e}"
    );
}

/// The unit vector of a rigid rotation about the base node in the lateral coordinates of the
/// equilibrium `eq` (δy_i = x_i − x_0), `nodes × d` entries.
fn rigid_rotation(m: &FemModel, eq: &[f64]) -> Vec<f64> {
    let (d, b) = (m.d, m.block());
    let mut phi = vec![0.0; m.nodes() * d];
    for i in 0..m.nodes() {
        phi[i * d] = -(eq[i * b + 1] - eq[1]);
        phi[i * d + 1] = eq[i * b] - eq[0];
    }
    phi
}

/// φᵀ K ψ with K the stiffness about `eq`.
fn k_product(m: &FemModel, eq: &[f64], phi: &[f64], psi: &[f64]) -> f64 {
    let n = m.nodes() * m.d;
    let bw = m.stiffness_band();
    let mut k = BandMatrix::zeros(n, bw, bw);
    m.stiffness(eq, &mut k);
    let mut kp = vec![0.0; n];
    k.mul_vec(psi, &mut kp);
    phi.iter().zip(&kp).map(|(a, b)| a * b).sum()
}

#[test]
fn a_rigid_rotation_of_the_string_has_the_rigid_models_frequency() {
    // The rigid model is the string restricted to one shape, a rotation φ_R about the base: its
    // W² is φ_Rᵀ K φ_R / φ_Rᵀ M φ_R of the finite-element ribbon (inextensible limit, E × 1000).
    // The string's own lowest lateral mode minimises that quotient (Rayleigh) and lies well
    // below: the pendulum mode bends, and no output of the string librates at the rigid W.
    let s = load_scenario(
        "scenarios/fem-fig4-2.toml",
        &[
            "finite_element.elements=1000",
            "ribbon.modulus_pa=1e15",
            "base.fixed=true",
        ],
    );
    let m = FemModel::from_scenario(&s).unwrap();
    let eq = m.equilibrium_state().to_vec();
    let phi = rigid_rotation(&m, &eq);
    let kq = k_product(&m, &eq, &phi, &phi);
    let mq: f64 = (0..m.nodes())
        .map(|i| m.mass[i] * (phi[i * m.d] * phi[i * m.d] + phi[i * m.d + 1] * phi[i * m.d + 1]))
        .sum();
    let w_rot = (kq / mq).sqrt();
    let rigid = RigidModel::from_scenario(&load_scenario(
        "scenarios/thesis-fig4-2.toml",
        &["ribbon.modulus_pa=1e15"],
    ))
    .unwrap();
    let w_rigid = rigid.libration_frequency();
    let w_pend = m.pendulum_frequency(&eq).unwrap();
    println!(
        "rigid rotation of the string {w_rot:.6}, rigid model W {w_rigid:.6}, string's pendulum mode {w_pend:.6}"
    );
    assert!(
        ((w_rot - w_rigid) / w_rigid).abs() < 1e-3,
        "{w_rot} vs {w_rigid}"
    );
    assert!(w_pend < 0.9 * w_rigid, "{w_pend} vs {w_rigid}");
}

#[test]
fn steady_wind_offset_against_the_rigid_closed_form() {
    // Static equilibrium in a steady westward wind (E × 1000, fixed base, 200 elements). The
    // rigid model's offset is α_ss = k b_eff v_w² (the mean of Eq. 4.42). The string's
    // projection on the rigid rotation through its stiffness, α_K = φᵀK Δy / φᵀKφ, is that
    // offset (K Δy = the loads in the linear regime and φᵀKφ the rigid K_α); the tip seen from
    // the base turns further, by the string's larger static compliance.
    let rigid =
        RigidModel::from_scenario(&load_scenario("scenarios/thesis-fig4-6.toml", &[])).unwrap();
    for v in [-1.0, -30.0] {
        let s = wind(&[
            "ribbon.modulus_pa=1e15",
            &format!("aerodynamics.wind_eastward_m_s={v}"),
        ]);
        let a = s.aerodynamics.clone().unwrap();
        let k = closed_form::wind_coefficient(
            &rigid,
            a.drag_coefficient,
            a.sea_level_density_kg_m3,
            a.scale_height_m,
        );
        let alpha_rigid = -k * a.effective_width_m * v * v;
        let mut m = FemModel::from_scenario(&s).unwrap();
        let eq = m.equilibrium_state().to_vec();
        // Continuation in v_w² (the 30 m/s load bends the lowest kilometres by tens of degrees).
        let mut y = eq.clone();
        let mut iterations = 0;
        for step in 1..=10 {
            let vk = v * (step as f64 / 10.0).sqrt();
            m.aero.as_mut().unwrap().params.wind_eastward_m_s = Some(vk);
            let (next, it) = m.wind_equilibrium(0.0, &y).unwrap();
            y = next;
            iterations += it;
        }
        let tip = m.libration(&y)[0];
        let phi = rigid_rotation(&m, &eq);
        let (d, b) = (m.d, m.block());
        let mut dy = vec![0.0; m.nodes() * d];
        for i in 0..m.nodes() {
            for c in 0..d {
                dy[i * d + c] = y[i * b + c] - eq[i * b + c];
            }
        }
        let alpha_k = k_product(&m, &eq, &phi, &dy) / k_product(&m, &eq, &phi, &phi);
        let base_slope = (y[b + 1] - y[1]) / (y[b] - y[0]);
        println!(
            "wind {v} m/s: rigid α_ss {alpha_rigid:e} rad; string: rigid-rotation projection {alpha_k:e} rad, tip {tip:e} rad, lowest element's slope {base_slope:e} ({iterations} Newton iterations)"
        );
        if v == -1.0 {
            assert!(
                ((alpha_k - alpha_rigid) / alpha_rigid).abs() < 0.01,
                "{alpha_k} vs {alpha_rigid}"
            );
        }
        assert!(
            tip < 0.0 && tip.abs() > alpha_rigid.abs(),
            "{tip} vs {alpha_rigid}"
        );
    }
}

#[test]
fn fig_4_2_at_e_times_1000_converges_to_the_string_not_to_the_rigid_rod() {
    // Fig. 4.2's transit (mobile 50,000 t base) with E × 1000 at 50 elements (≈ 1 s): the
    // residual libration (the libration mode's amplitude at the arrival) is within 1 % of
    // the converged string's, 0.9820 mrad (fixed base, 400 elements; Eq. 4.23 there gives
    // 0.9842 mrad, max |α| after the arrival 0.9843; the mobile base's 200-element run gives
    // 0.9843 mrad by Eq. 4.23:
    // `space-elevator run scenarios/fem-fig4-2.toml --set ribbon.modulus_pa=1e15 --set
    // finite_element.elements=400 --set base.fixed=true`), and 22 % above the rigid model's
    // 0.809 mrad: the string's pendulum mode (0.156 Ω) is not the rigid rod's libration
    // (0.1833 Ω), whatever E (docs/finite-element.md). It librates at its own frequency.
    let s = load_scenario(
        "scenarios/fem-fig4-2.toml",
        &["ribbon.modulus_pa=1e15", "finite_element.elements=50"],
    );
    let r = space_elevator::run::run_scenario(&s, &mut |_| {}).unwrap();
    let res = r.summary.residual_libration_rad.unwrap();
    let w = r.summary.libration_frequency;
    let rigid =
        RigidModel::from_scenario(&load_scenario("scenarios/thesis-fig4-2.toml", &[])).unwrap();
    println!(
        "residual {res:e} rad at W = {w} (rigid W {})",
        rigid.libration_frequency()
    );
    assert!(((res - 0.9820e-3) / 0.9820e-3).abs() < 0.01, "{res:e}");
    assert!(res > 1.15 * 0.809e-3, "{res:e}");
    assert!(((w - 0.1562) / 0.1562).abs() < 0.01 && w < 0.9 * rigid.libration_frequency());
}

#[test]
fn steady_wind_bubble_against_the_elastic_models_aerodynamic_mode() {
    // The base region in a steady 1 m/s westward wind, resolved by a mesh graded towards the
    // base (400 elements, the lowest ~400 m long): the departure angle at the base and the
    // lateral displacement at s* = −H ln(H/L0) against the elastic model's one-shape
    // bubble (V_a of Eq. 5.6, C_ss of Eq. 5.52). Linear string statics give the angle
    // directly: tan θ(s) = (the wind's lateral load above s)/T = ½ C_D ρ0 b_eff v_w² H e^{−s/H}
    // / (σ0 A(0)).
    use space_elevator::elastic::ElasticModel;
    let v = -1.0;
    let s = wind(&[
        "finite_element.elements=400",
        "finite_element.mesh=graded",
        "finite_element.refinement_length_m=2e4",
        "finite_element.grading_ratio=1000",
        &format!("aerodynamics.wind_eastward_m_s={v}"),
    ]);
    let a = s.aerodynamics.clone().unwrap();
    let mut m = FemModel::from_scenario(&s).unwrap();
    let eq = m.equilibrium_state().to_vec();
    let (y, _) = m.wind_equilibrium(0.0, &eq).unwrap();
    let b = m.block();
    let theta = ((y[b + 1] - y[1]) / (y[b] - y[0])).atan();
    let ribbon = space_elevator::design::Ribbon::new(s.earth, s.ribbon).unwrap();
    let h = a.scale_height_m;
    let mut el = ElasticModel::for_bubble(ribbon.clone(), a.clone());
    let bubble = el.steady_bubble(v).unwrap();
    let xs = bubble.bubble_position_m / m.l0;
    let disp = (m.point_at(xs, &y)[1] - m.point_at(xs, &eq)[1]) * m.l0;
    let load =
        0.5 * a.drag_coefficient * a.sea_level_density_kg_m3 * a.effective_width_m * v * v * h;
    // The lowest element's slope is the string's at its middle, where the load above is
    // e^{−h/2H} of the whole.
    let mid = 0.5 * m.l0e[0] * m.l0 * (1.0 + ribbon.strain);
    let string = -(load * (-mid / h).exp() / (s.ribbon.stress_pa * ribbon.base_area_m2())).atan();
    println!(
        "departure angle: fem {theta:e} rad, string statics {string:e}, elastic bubble {:e}; displacement at s* = {:.0} m: fem {disp:.3} m, elastic bubble {:.3} m; lowest element {:.0} m",
        bubble.base_departure_angle_rad,
        bubble.bubble_position_m,
        bubble.bubble_displacement_m,
        m.l0e[0] * m.l0
    );
    // 1.2e-3 apart: the estimate ignores the taper's change of T and the lateral gravity and
    // centrifugal terms over the element.
    assert!(
        ((theta - string) / string).abs() < 5e-3,
        "{theta} vs {string}"
    );
    // The elastic model's bubble is one assumed shape (a Ritz approximation): 1.9 % apart.
    let (db, dbb) = (disp, bubble.bubble_displacement_m);
    assert!(((db - dbb) / dbb).abs() < 0.05, "{db} vs {dbb}");
}

#[test]
fn fig_5_5_fixed_base_transit_converges_and_librates_at_the_elastic_models_frequency() {
    // Fig. 5.5's transit (E = 1 TPa, fixed base) at 200 elements (under a second): the
    // residual libration (Eq. 4.23) within 1 % of the 2,000-element value, 0.2297 mrad
    // (`space-elevator run scenarios/fem-fig4-2.toml --set base.fixed=true --set
    // finite_element.elements=2000`, whose 100 km climber kernel spans two elements; 0.2299
    // with a one-element kernel). The amplitude after arrival converges as 0.2329, 0.2317,
    // 0.2308, 0.2304, 0.2304 mrad at 100, 200, 400, 1,000, 2,000 elements with the cubic
    // climber kernel, whose smoothing over four elements is what 100 elements still feel,
    // and the libration frequency within 0.5 % of the
    // assumed-modes model's at N = 10, M = 100 (0.1449). That model's residual, 0.2412 mrad
    // (`space-elevator run scenarios/thesis-fig5-5.toml --set elastic.longitudinal_modes=10
    // --set elastic.lateral_modes=100 --set elastic.basis=legendre --set
    // run.method=ARKODE_ESDIRK547L2SA2_7_4_5`, 68 min under load), is 4.6 % above the string's
    // and moves by per cents with N and M (N = 10, M = 50: 0.2339; N = 5, M = 50: 0.3829 mrad),
    // so the 1 % check against it is not asserted (docs/finite-element.md).
    let s = load_scenario(
        "scenarios/fem-fig4-2.toml",
        &["finite_element.elements=200", "base.fixed=true"],
    );
    let r = space_elevator::run::run_scenario(&s, &mut |_| {}).unwrap();
    let res = r.summary.residual_libration_rad.unwrap();
    let w = r.summary.libration_frequency;
    println!("residual {res:e} rad, W = {w}");
    assert!(((res - 0.2297e-3) / 0.2297e-3).abs() < 0.01, "{res:e}");
    assert!(((w - 0.1449) / 0.1449).abs() < 0.005, "{w}");
}
