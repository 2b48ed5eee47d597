//! The coded rigid-ribbon equations are Lagrange's equations of the energies (3.1)–(3.4).
//!
//! An independent Lagrangian L = K − P is written here from the thesis's velocity and position
//! vectors (3.1)–(3.2) in SI, with its own quadrature of the ribbon; num-dual's `hessian` gives
//! its exact first and second derivatives, and the residual of
//!     d/dt ∂L/∂q̇ − ∂L/∂q = Q,   q = α, d_b,
//! with the model's accelerations (d_e prescribed, its d̈_e included) must vanish to round-off
//! at random states with several moving climbers. The d_e equation gives the thrust (3.6).

use nalgebra::SVector;
use space_elevator::ad::Real;
use space_elevator::climber::{Climber, Leg};
use space_elevator::design::{Ribbon, RibbonParams};
use space_elevator::earth::{Earth, SOLAR_DAY_RATE_RAD_S};
use space_elevator::quadrature::GaussLegendre;
use space_elevator::rigid::{BaseParams, RigidModel};
use space_elevator::solver::OdeSystem;

const NV: usize = 8; // α, d_b, d_e1, d_e2 and their rates

struct Masses {
    mu: f64,
    r: f64,
    omega: f64,
    m_b: f64,
    m_c: f64,
    l0: f64,
    m_e: [f64; 2],
    k_b: f64,
    k_t: f64,
    /// Ribbon quadrature: (s_k, ρ(s_k) w_k).
    ribbon: Vec<(f64, f64)>,
}

/// L = K − P of Eqs. (3.2)–(3.4), generic for automatic differentiation.
fn lagrangian<D: Real>(m: &Masses, z: &[D]) -> D {
    let (alpha, db) = (z[0], z[1]);
    let (ad, dbd) = (z[4], z[5]);
    let (sa, ca) = alpha.sin_cos();
    let om = m.omega;
    // v_B in the rotating (i, j) basis, Eq. (3.2).
    let vbi = dbd * sa + sa * (m.r * om) - db * ca * om;
    let vbj = dbd * ca + ca * (m.r * om) + db * sa * om;
    let w = ad + om;
    // Kinetic and potential energy of a point at s with ṡ, Eqs. (3.2)–(3.4).
    let point = |s: D, sd: D, mass: f64| -> D {
        let vi = vbi + sd;
        let vj = vbj + w * s;
        let r2 = db * db + s * s + ca * s * (2.0 * m.r) + db * s * sa * 2.0 + m.r * m.r;
        (vi * vi + vj * vj) * (0.5 * mass) + r2.sqrt().recip() * (m.mu * mass)
    };
    let zero = D::from(0.0);
    let mut l = point(zero, zero, m.m_b) + point(D::from(m.l0), zero, m.m_c);
    for (&(s, dm), _) in m.ribbon.iter().zip(0..) {
        l += point(D::from(s), zero, dm);
    }
    l += point(z[2], z[6], m.m_e[0]) + point(z[3], z[7], m.m_e[1]);
    l - db * db * (0.5 * m.k_b) - alpha * alpha * (0.5 * m.k_t)
}

fn climber(mass: f64, start: f64, from: f64, to: f64, speed: f64, tr: f64) -> Climber {
    Climber {
        mass_kg: mass,
        legs: vec![Leg {
            start,
            from,
            to,
            cruise_speed: speed,
            time_ratio: tr,
        }],
    }
}

#[test]
fn rigid_equations_are_lagranges_equations_of_the_energies() {
    let earth = Earth {
        rotation_rate_rad_s: SOLAR_DAY_RATE_RAD_S,
        ..Earth::default()
    };
    let ribbon = Ribbon::rigid(earth, RibbonParams::default()).unwrap();
    let base = BaseParams {
        anchor_stiffness_n_m: 3.0e4,
        anchor_damping_n_s_m: 2.0e5,
        torsional_stiffness_n_m_rad: 1.0e9,
        ..BaseParams::default()
    };
    // Two climbers, one ascending in its ramp, one descending at cruise.
    let climbers = vec![
        climber(800.0, 0.0, 0.05, 0.9, 0.0107, 0.3),
        climber(500.0, 0.0, 0.95, 0.1, 0.009, 0.1),
    ];
    let mut model = RigidModel::new(ribbon.clone(), base, climbers, None);
    let g = GaussLegendre::new(24);
    let l0 = ribbon.unstretched_length_m;
    let mut rib = Vec::new();
    let h = l0 / 256.0;
    for p in 0..256 {
        for (x, w) in g.nodes().iter().zip(g.weights()) {
            let s = (p as f64 + 0.5) * h + 0.5 * h * x;
            rib.push((s, ribbon.lineal_density_kg_m(s) * 0.5 * h * w));
        }
    }
    let masses = Masses {
        mu: earth.gravitational_parameter_m3_s2,
        r: earth.radius_m,
        omega: earth.rotation_rate_rad_s,
        m_b: base.mass_kg,
        m_c: model.counterweight_mass_kg(),
        l0,
        m_e: [800.0, 500.0],
        k_b: base.anchor_stiffness_n_m,
        k_t: base.torsional_stiffness_n_m_rad,
        ribbon: rib,
    };
    let om = masses.omega;
    let (hb, c_b) = (model.h, base.anchor_damping_n_s_m);
    let mut seed: u64 = 12345;
    let mut rand = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    let mut worst = 0.0f64;
    for trial in 0..8 {
        let tau = 2.0 + 30.0 * (0.5 + 0.5 * rand()); // climbers in ramps and cruise
                                                     // Large states (α to 0.3 rad, base speeds to 70 m/s) so that every term counts.
        let y = [0.3 * rand(), 0.05 * rand(), 2.0e4 * rand(), 1.0e5 * rand()];
        let mut ydot = [0.0; 4];
        model.rhs(tau, &y, &mut ydot).unwrap();
        let mut thrust = [0.0; 2];
        model.thrust_n(tau, &y, &mut thrust);
        let k1 = model.climber_kinematics(0, tau);
        let k2 = model.climber_kinematics(1, tau);
        // SI state, rates and accelerations.
        let z = SVector::<f64, NV>::from([
            y[0],
            y[2] * hb,
            k1[0] * l0,
            k2[0] * l0,
            y[1] * om,
            y[3] * hb * om,
            k1[1] * l0 * om,
            k2[1] * l0 * om,
        ]);
        let acc = [
            ydot[1] * om * om,
            ydot[3] * hb * om * om,
            k1[2] * l0 * om * om,
            k2[2] * l0 * om * om,
        ];
        let (_, grad, hess) = num_dual::hessian(|v| lagrangian(&masses, v.as_slice()), &z);
        let residual = |i: usize, q: f64| {
            let mut terms = Vec::new();
            for j in 0..4 {
                terms.push(hess[(4 + i, 4 + j)] * acc[j]);
                terms.push(hess[(4 + i, j)] * z[4 + j]);
            }
            terms.push(-grad[i]);
            terms.push(-q);
            let sum: f64 = terms.iter().sum();
            let scale: f64 = terms.iter().map(|t| t.abs()).sum();
            (sum, scale, hess[(4 + i, 4 + i)] * acc[i])
        };
        // α: Q_α = 0 (no wind); d_b: Q_db = −c_b ḋ_b (the anchor damper).
        let (ra, sa, ia) = residual(0, 0.0);
        let (rb, sb, ib) = residual(1, -c_b * z[5]);
        assert!(
            (ra / sa).abs() < 1e-12,
            "trial {trial}: α residual {ra:e} of {sa:e}"
        );
        assert!(
            (rb / sb).abs() < 1e-12,
            "trial {trial}: d_b residual {rb:e} of {sb:e}"
        );
        // And small against the inertial terms themselves, not only the sum of magnitudes.
        assert!(
            (ra / ia).abs() < 1e-6,
            "trial {trial}: α residual {ra:e}, inertia {ia:e}"
        );
        assert!(
            (rb / ib).abs() < 1e-6,
            "trial {trial}: d_b residual {rb:e}, inertia {ib:e}"
        );
        worst = worst.max((ra / sa).abs()).max((rb / sb).abs());
        // The d_e equations give the thrust: Q_de = F_T (Eq. 3.6).
        for (e, f) in thrust.iter().enumerate() {
            let (re, se, _) = residual(2 + e, 0.0);
            assert!(((re - f) / se).abs() < 1e-12, "thrust {e}: {re} vs {f}");
        }
    }
    eprintln!("worst relative Lagrange residual {worst:e}");
}
