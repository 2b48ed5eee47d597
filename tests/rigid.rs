//! Invariants of the rigid-ribbon model (thesis Chs. 3–4): equilibrium, Jacobi integral,
//! linearised frequency, Jacobian against finite differences, agreement with the linear
//! Eq. (4.13) and with the closed forms, BDF against Dormand–Prince.

use space_elevator::aero::AeroParams;
use space_elevator::climber::{Climber, Leg};
use space_elevator::design::{Ribbon, RibbonParams};
use space_elevator::earth::{Earth, SOLAR_DAY_RATE_RAD_S};
use space_elevator::rigid::closed_form::ConstantSpeedTransit;
use space_elevator::rigid::{BaseParams, RigidModel};
use space_elevator::run::run_scenario;
use space_elevator::scenario::{Override, Scenario};
use space_elevator::solver::{
    solve, Jacobian, JacobianMatrix, Method, ModelError, OdeSystem, SolverOptions, Tolerance,
};

fn earth() -> Earth {
    Earth {
        rotation_rate_rad_s: SOLAR_DAY_RATE_RAD_S,
        ..Earth::default()
    }
}

fn model(base: BaseParams, climbers: Vec<Climber>, aero: Option<AeroParams>) -> RigidModel {
    let ribbon = Ribbon::rigid(earth(), RibbonParams::default()).unwrap();
    RigidModel::new(ribbon, base, climbers, aero)
}

/// A climber that arrived at `at` before τ = 0 and stays there.
fn parked(mass: f64, at: f64) -> Climber {
    Climber {
        mass_kg: mass,
        legs: vec![Leg {
            start: -1000.0,
            from: 0.0,
            to: at,
            cruise_speed: 0.01,
            time_ratio: 0.1,
        }],
    }
}

fn ascending(mass: f64, tr: f64) -> Climber {
    Climber {
        mass_kg: mass,
        legs: vec![Leg {
            start: 0.0,
            from: 0.0,
            to: 1.0,
            cruise_speed: 280.0 / 3.6 / (1.0e8 * SOLAR_DAY_RATE_RAD_S),
            time_ratio: tr,
        }],
    }
}

fn tight(method: Method, dim: usize, rtol: f64) -> SolverOptions {
    SolverOptions {
        atol: Tolerance::PerComponent(vec![rtol * 1e-3; dim]),
        max_steps: 1_000_000,
        ..SolverOptions::new(method, rtol, 0.0)
    }
}

#[test]
fn equilibrium_has_zero_residual() {
    for fixed in [false, true] {
        let base = BaseParams {
            fixed,
            anchor_stiffness_n_m: 1e4,
            ..BaseParams::default()
        };
        let mut m = model(base, vec![parked(800.0, 0.4)], None);
        let n = m.dim();
        let mut ydot = vec![1.0; n];
        m.rhs(3.0, &vec![0.0; n], &mut ydot).unwrap();
        assert!(ydot.iter().all(|v| v.abs() < 1e-15), "{ydot:?}");
    }
}

#[test]
fn jacobi_integral_is_conserved_over_60_days() {
    // Parked climber, no wind, no damping, anchor spring on: nothing does work in the
    // rotating frame.
    let base = BaseParams {
        anchor_stiffness_n_m: 2.0e4,
        ..BaseParams::default()
    };
    let mut m = model(base, vec![parked(800.0, 0.5)], None);
    let y0 = [1e-3, 0.0, 30.0, 0.0];
    let h0 = m.jacobi_integral(0.0, &y0);
    let heq = m.jacobi_integral(0.0, &[0.0; 4]);
    let tau_end = 60.0 * 2.0 * std::f64::consts::PI; // 60 days of 86,400 s
    let times: Vec<f64> = (1..=240).map(|k| tau_end * k as f64 / 240.0).collect();
    let sol = solve(&mut m, 0.0, &y0, &times, &tight(Method::Bdf, 4, 1e-11)).unwrap();
    let mut worst: f64 = 0.0;
    for (t, y) in sol.t.iter().zip(&sol.y) {
        worst = worst.max((m.jacobi_integral(*t, y) - h0).abs());
    }
    assert!(
        worst <= 1e-8 * h0.abs(),
        "drift {worst:e} of |H| = {:e}",
        h0.abs()
    );
    // Stronger: against the energy of the perturbation itself (libration and base mode).
    assert!(
        worst <= 1e-4 * (h0 - heq).abs(),
        "drift {worst:e} of ΔH = {:e}",
        h0 - heq
    );
}

#[test]
fn free_libration_oscillates_at_w_with_constant_amplitude() {
    // Fixed base: the linearised frequency is W of Eq. (4.16) exactly.
    let mut m = model(
        BaseParams {
            fixed: true,
            ..BaseParams::default()
        },
        vec![],
        None,
    );
    let w = m.libration_frequency();
    assert!((w - 0.183).abs() < 5e-4, "W = {w}");
    let a0 = 1e-5;
    let period = 2.0 * std::f64::consts::PI / w;
    let n = 4000;
    let times: Vec<f64> = (1..=n)
        .map(|k| 10.0 * period * k as f64 / n as f64)
        .collect();
    let sol = solve(
        &mut m,
        0.0,
        &[a0, 0.0],
        &times,
        &tight(Method::Bdf, 2, 1e-12),
    )
    .unwrap();
    // Downward zero crossings, interpolated.
    let mut crossings = Vec::new();
    for k in 1..sol.t.len() {
        let (a, b) = (sol.y[k - 1][0], sol.y[k][0]);
        if a > 0.0 && b <= 0.0 {
            crossings.push(sol.t[k - 1] + (sol.t[k] - sol.t[k - 1]) * a / (a - b));
        }
    }
    let measured = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
    assert!(
        ((measured - period) / period).abs() < 1e-5,
        "{measured} vs {period}"
    );
    let amp = sol.y.iter().map(|y| y[0].abs()).fold(0.0, f64::max);
    assert!(((amp - a0) / a0).abs() < 1e-6, "amplitude {amp}");
}

#[test]
fn jacobian_matches_finite_differences() {
    let aero = AeroParams {
        wind_eastward_m_s: Some(-30.0),
        ..AeroParams::default()
    };
    let base = BaseParams {
        anchor_stiffness_n_m: 1e4,
        anchor_damping_n_s_m: 1e5,
        ..BaseParams::default()
    };
    for thrust in ["internal", "thesis-external"] {
        let base = BaseParams {
            thrust_reaction: serde_json::from_str(&format!("\"{thrust}\"")).unwrap(),
            ..base
        };
        let mut m = model(
            base,
            vec![ascending(800.0, 0.1), ascending(500.0, 0.5)],
            Some(aero.clone()),
        );
        for (tau, y) in [
            (3.0, [2e-3, -1e-3, 12.0, 3.0]),
            (40.0, [-4e-2, 2e-2, -300.0, 50.0]),
            (80.0, [0.1, 0.0, 5.0, -7.0]),
        ] {
            jacobian_checked_against_fd(&mut m, tau, y, 0.0, thrust);
        }
    }
}

/// The exact Jacobian at (τ, y), checked column by column against central differences: each
/// entry to 1e-6 of max(|J_rc|, `row_floor` × its row's largest entry, 1e-9). Steps large
/// enough that round-off in the cancelling gravity and centrifugal terms stays below the
/// tolerance, small enough for O(h²) truncation.
fn jacobian_checked_against_fd(
    m: &mut RigidModel,
    tau: f64,
    y: [f64; 4],
    row_floor: f64,
    label: &str,
) -> nalgebra::Matrix4<f64> {
    let mut data = vec![0.0; 16];
    let mut jac = JacobianMatrix::dense(&mut data, 4);
    m.jacobian(tau, &y, &[0.0; 4], &mut jac).unwrap();
    let j = nalgebra::Matrix4::<f64>::from_fn(|r, c| jac.get(r, c));
    for c in 0..4 {
        let h = 1e-5 * y[c].abs().max(1e-2);
        let (mut yp, mut ym) = (y, y);
        yp[c] += h;
        ym[c] -= h;
        let (mut fp, mut fm) = ([0.0; 4], [0.0; 4]);
        m.rhs(tau, &yp, &mut fp).unwrap();
        m.rhs(tau, &ym, &mut fm).unwrap();
        for r in 0..4 {
            let fd = (fp[r] - fm[r]) / (2.0 * h);
            let row = (0..4).map(|k| j[(r, k)].abs()).fold(0.0, f64::max);
            let scale = j[(r, c)].abs().max(row_floor * row).max(1e-9);
            assert!(
                ((fd - j[(r, c)]) / scale).abs() < 1e-6,
                "{label} τ = {tau}: J[{r}][{c}] = {:e}, FD {fd:e}",
                j[(r, c)]
            );
        }
    }
    j
}

/// Eq. (4.13): α'' + g(τ)α' + h(τ)α = −g(τ), the linearised fixed-base equation.
struct Linear413 {
    m: RigidModel,
}

impl OdeSystem for Linear413 {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, tau: f64, y: &[f64], ydot: &mut [f64]) -> Result<(), ModelError> {
        let m = &mut self.m;
        let [de, dep, _] = m.climber_kinematics(0, tau);
        let me = m.me[0];
        let r = m.r_l;
        let den = me * de * de + m.mc + m.mp * m.i_hat[2];
        let g = 2.0 * me * de * dep / den;
        let integral = m.ribbon_integral(|x| x / (x + r).powi(3));
        let h = (r * (m.mp * m.i_hat[1] + me * de + m.mc)
            - m.lambda
                * r.powi(4)
                * (me * de / (de + r).powi(3) + m.mp * integral + m.mc / (1.0 + r).powi(3))
            + m.kt)
            / den;
        ydot[0] = y[1];
        ydot[1] = -g * y[1] - h * y[0] - g;
        Ok(())
    }
}

#[test]
fn linear_eq_4_13_and_the_nonlinear_model_agree_for_small_excitation() {
    let fixed = BaseParams {
        fixed: true,
        ..BaseParams::default()
    };
    let mut nonlinear = model(fixed, vec![ascending(800.0, 0.1)], None);
    let mut linear = Linear413 {
        m: model(fixed, vec![ascending(800.0, 0.1)], None),
    };
    let end = nonlinear.climbers[0].final_arrival() + 20.0;
    let times: Vec<f64> = (1..=400).map(|k| end * k as f64 / 400.0).collect();
    let opts = tight(Method::Bdf, 2, 1e-10);
    let a = solve(&mut nonlinear, 0.0, &[0.0, 0.0], &times, &opts).unwrap();
    let b = solve(&mut linear, 0.0, &[0.0, 0.0], &times, &opts).unwrap();
    let peak = a.y.iter().map(|y| y[0].abs()).fold(0.0, f64::max);
    let diff =
        a.y.iter()
            .zip(&b.y)
            .map(|(p, q)| (p[0] - q[0]).abs())
            .fold(0.0, f64::max);
    // The linearisation drops O(α) relative terms: α ~ 1e-3.
    assert!(
        peak > 5e-4 && diff < 1e-2 * peak,
        "peak {peak:e}, difference {diff:e}"
    );
}

#[test]
fn closed_form_matches_a_nearly_instantaneous_ramp() {
    // With T_R → 0 the numerical residual approaches Eq. (4.24)'s ("practically
    // indecipherable", §4.2); the closed form also neglects M_e against M_c + M_p Î3.
    let fixed = BaseParams {
        fixed: true,
        ..BaseParams::default()
    };
    let mut m = model(fixed, vec![ascending(800.0, 0.001)], None);
    let leg = m.climbers[0].legs[0];
    let t_arr = leg.arrival();
    let sol = solve(
        &mut m,
        0.0,
        &[0.0, 0.0],
        &[t_arr],
        &tight(Method::Bdf, 2, 1e-10),
    )
    .unwrap();
    let y = &sol.y[0];
    let w = m.libration_frequency();
    let numerical = space_elevator::rigid::closed_form::residual(y[0], y[1], w).0;
    let cf = ConstantSpeedTransit {
        w,
        mass_ratio_bar: m.mass_ratio_bar(800.0),
        speed: leg.cruise_speed,
        from: 0.0,
        alpha0: 0.0,
        alpha0_prime: 0.0,
    };
    let predicted = cf.residual(1.0).0;
    assert!(
        ((numerical - predicted) / predicted).abs() < 0.02,
        "{numerical:e} vs {predicted:e}"
    );
}

fn fig42(overrides: &[&str]) -> Scenario {
    let o: Vec<Override> = overrides
        .iter()
        .map(|s| Override::parse(s).unwrap())
        .collect();
    Scenario::load(std::path::Path::new("scenarios/thesis-fig4-2.toml"), &o).unwrap()
}

#[test]
fn fig_4_2_bdf_and_dormand_prince_agree_and_match_the_thesis() {
    let mut results = Vec::new();
    for method in ["bdf", "erk-dp"] {
        let s = fig42(&[&format!("run.method={method:?}"), "run.rtol=1e-9"]);
        results.push(run_scenario(&s, &mut |_| {}).unwrap());
    }
    let (bdf, dp) = (&results[0].summary, &results[1].summary);
    let (a, b) = (
        bdf.residual_libration_rad.unwrap(),
        dp.residual_libration_rad.unwrap(),
    );
    assert!(((a - b) / a).abs() < 1e-5, "BDF {a:e} vs DP {b:e}");
    let alpha = |k: usize| results[k].table.column("alpha_rad").unwrap();
    let days = results[0].table.column("t_days").unwrap();
    let max_diff = alpha(0)
        .iter()
        .zip(&alpha(1))
        .map(|(p, q)| (p - q).abs())
        .fold(0.0, f64::max);
    assert!(max_diff < 1e-5 * bdf.max_abs_libration_rad, "{max_diff:e}");
    // Thesis §4.2: residual ≈ 0.81 mrad, westward (negative) libration in transit, a base
    // displacement of a few metres, ramps of 32 h.
    assert!((a - 0.81e-3).abs() < 0.01e-3, "residual {a:e}");
    let min_alpha = alpha(0).iter().copied().fold(0.0, f64::min);
    assert!(min_alpha < -0.5e-3);
    let arrival = bdf.last_arrival_days.unwrap();
    assert!(alpha(0)
        .iter()
        .zip(&days)
        .filter(|(_, d)| **d < arrival)
        .all(|(a, _)| *a <= 1e-9));
    let base = bdf.detail_f64("max_abs_base_displacement_m").unwrap();
    assert!(base > 0.5 && base < 10.0);
    assert!((bdf.climbers[0].first_ramp_hours - 32.0).abs() < 1.0);
    // The numerical amplitude after arrival equals Eq. (4.23)'s.
    let post = bdf.post_arrival_max_abs_libration_rad.unwrap();
    assert!(((post - a) / a).abs() < 2e-3);
    // The thrust at departure is the climber's weight less the centrifugal force.
    let f0 = results[0].table.column("climber0_thrust_n").unwrap()[0];
    let g = earth().net_load_per_mass(earth().radius_m);
    assert!(((f0 - 800.0 * g) / f0).abs() < 1e-3, "thrust {f0}");
    // BDF's work is counted, never timed.
    assert!(bdf.solver.steps > 0 && bdf.solver.jac_evals > 0);
    assert_eq!(dp.solver.jac_evals, 0);
}

#[test]
fn thesis_thrust_convention_changes_the_base_a_little() {
    let internal = fig42(&[]);
    let external = fig42(&["base.thrust_reaction=\"thesis-external\""]);
    let run = |s: &Scenario| run_scenario(s, &mut |_| {}).unwrap().summary;
    let (a, b) = (run(&internal), run(&external));
    let rel_alpha = ((a.residual_libration_rad.unwrap() - b.residual_libration_rad.unwrap())
        / a.residual_libration_rad.unwrap())
    .abs();
    let base =
        |x: &space_elevator::run::RunSummary| x.detail_f64("max_abs_base_displacement_m").unwrap();
    let rel_base = ((base(&a) - base(&b)) / base(&a)).abs();
    eprintln!("thrust convention: residual changes by {rel_alpha:e}, base by {rel_base:e}");
    assert!(rel_alpha < 1e-3);
    assert!(rel_base > 0.0);
}

#[test]
fn fig_4_6_wind_response_matches_eq_4_42() {
    let s = Scenario::load(std::path::Path::new("scenarios/thesis-fig4-6.toml"), &[]).unwrap();
    let r = run_scenario(&s, &mut |_| {}).unwrap();
    let predicted = r.summary.detail_f64("wind_closed_form_peak_rad").unwrap();
    let peak = r.summary.max_abs_libration_rad;
    assert!(
        ((peak - predicted) / predicted).abs() < 2e-3,
        "{peak:e} vs {predicted:e}"
    );
    // Westward wind pushes the ribbon westward (negative α).
    assert!(r
        .table
        .column("alpha_rad")
        .unwrap()
        .iter()
        .all(|a| *a <= 1e-12));
    // And the thesis's "8e-5" does not follow from Eq. (4.42): the coefficient is 3.4e-5.
    let k = predicted / (2.0 * 0.05 * 900.0);
    assert!((k - 3.42e-5).abs() < 0.02e-5, "k = {k:e}");
}

/// Issue 10 (why Fig. 4.2 takes the steps it takes): the exact Jacobian against central
/// differences along the whole Fig. 4.2 trajectory (acceleration ramp, cruise, deceleration,
/// parked), not only at chosen states; and the fast mode it carries. The 4 × 4 Jacobian has
/// two nearly imaginary pairs: the libration ±iW (W ≈ 0.18 per τ, 5.5 days) and the base
/// mode ±iω_b, the floating base pulled back by gravity on the Earth's curvature, ω_b ≈
/// √(μ/R³)/Ω = √λ ≈ 17 per τ (Schuler's 84-minute period), undamped without an anchor.
#[test]
fn jacobian_matches_finite_differences_along_fig_4_2_and_has_the_base_mode() {
    let s = fig42(&[]);
    let mut m = RigidModel::from_scenario(&s).unwrap();
    let end = m.climbers[0].final_arrival() + 10.0;
    let mut times: Vec<f64> = (1..=120).map(|k| end * k as f64 / 120.0).collect();
    // The kinks themselves: ramp ends and arrival (the acceleration's derivative jumps).
    times.extend(m.climbers[0].legs[0].breakpoints().iter().skip(1));
    times.sort_by(f64::total_cmp);
    let sol = solve(&mut m, 0.0, &[0.0; 4], &times, &tight(Method::Bdf, 4, 1e-9)).unwrap();
    let sqrt_lambda = m.lambda.sqrt();
    let w = m.libration_frequency();
    for (&tau, y) in sol.t.iter().zip(&sol.y) {
        let y: [f64; 4] = [y[0], y[1], y[2], y[3]];
        // Entries far below their row's largest (∂D_b''/∂D_b' ~ 1e-12 against λ ~ 290) are
        // compared at 1e-11 of the row.
        let j = jacobian_checked_against_fd(&mut m, tau, y, 1e-5, "Fig. 4.2");
        let mut im: Vec<(f64, f64)> = j
            .complex_eigenvalues()
            .iter()
            .map(|e| (e.im.abs(), e.re))
            .collect();
        im.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (libration, base) = (im[0], im[3]);
        assert!(
            ((libration.0 - w) / w).abs() < 0.1,
            "τ = {tau}: libration {libration:?}, W = {w}"
        );
        assert!(
            ((base.0 - sqrt_lambda) / sqrt_lambda).abs() < 0.05 && base.1.abs() < 1e-6 * base.0,
            "τ = {tau}: base mode {base:?}, √λ = {sqrt_lambda}"
        );
    }
}

/// Relative difference.
fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn maxima_come_from_the_solution_not_the_output_rows() {
    // Fig. 4.2 at its 1-hour rows and at rows 5 days apart: the maxima are the same to 1e-4
    // (over the rows they were 0.8085 and 0.525 mrad at 5 days; true 0.8337 and 0.809).
    let run = |extra: &[&str]| run_scenario(&fig42(extra), &mut |_| {}).unwrap().summary;
    let (fine, coarse) = (run(&[]), run(&["run.output_interval_s=432000"]));
    for s in [&fine, &coarse] {
        assert!(
            rel(s.max_abs_libration_rad, 0.8337e-3) < 1e-4,
            "{}",
            s.max_abs_libration_rad
        );
        let post = s.post_arrival_max_abs_libration_rad.unwrap();
        assert!(rel(post, 0.8089e-3) < 1e-4, "{post}");
    }
    let pairs = [
        (fine.max_abs_libration_rad, coarse.max_abs_libration_rad),
        (
            fine.post_arrival_max_abs_libration_rad.unwrap(),
            coarse.post_arrival_max_abs_libration_rad.unwrap(),
        ),
        (
            fine.max_abs_libration_in_transit_rad,
            coarse.max_abs_libration_in_transit_rad,
        ),
        (
            fine.detail_f64("max_abs_base_displacement_m").unwrap(),
            coarse.detail_f64("max_abs_base_displacement_m").unwrap(),
        ),
    ];
    for (a, b) in pairs {
        assert!(rel(a, b) < 1e-4, "{a} vs {b}");
    }
}

#[test]
fn a_run_that_ends_before_the_arrival_reports_no_post_arrival_figures() {
    let s = run_scenario(&fig42(&["run.duration_s=86400"]), &mut |_| {})
        .unwrap()
        .summary;
    assert_eq!(s.last_arrival_days, None);
    assert_eq!(s.post_arrival_max_abs_libration_rad, None);
    assert_eq!(s.residual_libration_rad, None);
    assert!(s.arrivals.is_empty());
    // The maxima over what was run are there.
    assert!(s.max_abs_libration_rad > 0.0 && s.max_abs_libration_in_transit_rad > 0.0);
    let json = serde_json::to_value(&s).unwrap();
    for key in [
        "last_arrival_days",
        "post_arrival_max_abs_libration_rad",
        "residual_libration_rad",
    ] {
        assert!(json[key].is_null(), "{key}: {}", json[key]);
    }
}
