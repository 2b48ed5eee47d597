//! Ch. 2: the design figures (self-balanced length, taper, masses, climber limit, energy and
//! cost) and Figs. 2.1, 2.3 and 2.4.

use super::{fail, scenario, Check, Item, ReproduceError, BASELINE};
use crate::design::{DesignReport, Ribbon};
use crate::output::{Chart, Figure, Series};
use crate::scenario::Scenario;

pub(super) fn ch2() -> Result<Item, ReproduceError> {
    let id = "ch2-design";
    let mut it = Item::new(
        id,
        "ch2",
        "Ch. 2 design: self-balanced length, taper, masses, climber limit, energy and cost",
        "space-elevator design scenarios/thesis-baseline.toml",
    );
    let s = scenario(id, BASELINE, &[])?;
    let r =
        DesignReport::new(s.earth, s.ribbon, s.operations).map_err(|e| fail(id)(e.to_string()))?;
    design_quantities(&mut it, &r);
    fig2_1(&mut it, &s);
    fig2_3(&mut it, id, &s, &r)?;
    fig2_4(&mut it, &s);
    Ok(it)
}

/// The design's numbers against the thesis's (Eqs. 2.3–2.35).
fn design_quantities(it: &mut Item, r: &DesignReport) {
    let f = "Ch. 2";
    it.q(
        f,
        "self-balanced L, Eq. (2.3)",
        "km",
        "144,206 km",
        Some(144_206.0),
        r.self_balanced_length_m / 1e3,
        Check::Relative(1e-4),
        "R and μ are not given in the thesis; R = 6,378 km gives 144,202 km",
    );
    it.q(
        f,
        "(L + R)/R_G",
        "",
        "3.565",
        Some(3.565),
        r.self_balanced_radius_over_geosynchronous,
        Check::Relative(5e-4),
        "",
    );
    it.q(
        f,
        "characteristic height h̄, Eq. (2.14)",
        "km",
        "2,750 km",
        Some(2750.0),
        r.characteristic_height_m / 1e3,
        Check::Relative(2e-3),
        "",
    );
    it.q(
        f,
        "nominal strain ε0",
        "",
        "0.035",
        Some(0.035),
        r.nominal_strain,
        Check::Relative(0.01),
        "",
    );
    it.q(f, "taper ratio, Eq. (2.22)", "", "≈ 6", Some(6.0), r.taper_ratio, Check::None,
        "the thesis's \"exp(0.776 R/h̄) ≈ 6\" drops the (1 + ε0) of its own Eq. (2.22); Pearson's form below gives its 6");
    it.q(
        f,
        "taper ratio, Pearson's form (no 1 + ε0)",
        "",
        "≈ 6",
        Some(6.0),
        r.taper_ratio_pearson,
        Check::Relative(0.01),
        "",
    );
    it.q(
        f,
        "ribbon mass, Eq. (2.25)",
        "t",
        "≈ 990 t",
        Some(990.0),
        r.ribbon_mass_kg / 1e3,
        Check::Relative(5e-3),
        "",
    );
    it.q(f, "counterweight mass, Eq. (2.27)", "t", "≈ 330 t", Some(330.0), r.counterweight_mass_kg / 1e3, Check::Relative(5e-3),
        "Eq. (2.26) reads `R + s + ε0` where the radius is R + s(1 + ε0): the static equilibrium of ribbon and counterweight with the base tension holds to 1e-11 only with the latter (test `static_equilibrium_with_base_tension` in src/design.rs)");
    it.q(
        f,
        "m_e,max per unit ν, Eq. (2.29)",
        "t",
        "5.9 t",
        Some(5.9),
        r.max_climber_mass_per_nu_kg / 1e3,
        Check::None,
        "5.9ν t follows from Pearson's taper; see the next row",
    );
    it.q(
        f,
        "m_e,max per unit ν with Pearson's taper",
        "t",
        "5.9 t",
        Some(5.9),
        r.max_climber_mass_per_nu_kg / 1e3 * r.taper_ratio / r.taper_ratio_pearson,
        Check::Relative(0.01),
        "m_e,max × (Eq. 2.22 taper)/(Pearson's taper)",
    );
    it.q(
        f,
        "work to GEO, Eq. (2.32)",
        "MJ/kg",
        "48.5 MJ/kg",
        Some(48.5),
        r.work_to_geo_j_per_kg / 1e6,
        Check::Relative(2e-3),
        "",
    );
    it.q(
        f,
        "energy gain to GEO, Eq. (2.34)",
        "MJ/kg",
        "57.7 MJ/kg",
        Some(57.7),
        r.energy_gain_to_geo_j_per_kg / 1e6,
        Check::Relative(2e-3),
        "",
    );
    it.q(
        f,
        "energy cost to GEO, Eq. (2.35)",
        "USD/kg",
        "≈ 3 USD/kg",
        Some(3.0),
        r.cost_to_geo_usd_per_kg,
        Check::Relative(0.01),
        "Eq. (2.35) hard-codes 48.5 MJ/kg; the tool uses the work it computes",
    );
}

/// Fig. 2.1: loads per unit mass against radius.
fn fig2_1(it: &mut Item, s: &Scenario) {
    let earth = s.earth;
    let (r0, r1) = (earth.radius_m, earth.radius_m + s.ribbon.length_m);
    let radii: Vec<f64> = (0..=400)
        .map(|k| r0 + (r1 - r0) * k as f64 / 400.0)
        .collect();
    let om2 = earth.rotation_rate_rad_s.powi(2);
    let mu = earth.gravitational_parameter_m3_s2;
    let pts = |f: &dyn Fn(f64) -> f64| radii.iter().map(|&r| (r / 1e6, f(r))).collect::<Vec<_>>();
    it.plot(
        "fig2-1",
        Figure::new(
            "Fig. 2.1: loads per unit mass against radial position",
            vec![Chart::new(
                "centripetal Ω²r, gravitational −μ/r² and net load (outward positive)",
                "r (1000 km)",
                "load (m/s²)",
                vec![
                    Series::line("centripetal", pts(&|r| om2 * r)),
                    Series::line("gravitational", pts(&|r| -mu / (r * r))),
                    Series::line("net (outward)", pts(&|r| -earth.net_load_per_mass(r))),
                ],
            )],
        ),
    );
}

/// Fig. 2.3: cross-section along the ribbon.
fn fig2_3(it: &mut Item, id: &str, s: &Scenario, r: &DesignReport) -> Result<(), ReproduceError> {
    let ribbon = Ribbon::new(s.earth, s.ribbon).map_err(|e| fail(id)(e.to_string()))?;
    let l0 = ribbon.unstretched_length_m;
    let area: Vec<(f64, f64)> = (0..=400)
        .map(|k| {
            let sv = l0 * k as f64 / 400.0;
            (ribbon.radius_at(sv) / 1e6, ribbon.area_m2(sv) * 1e6)
        })
        .collect();
    it.plot(
        "fig2-3",
        Figure::new(
            &format!(
                "Fig. 2.3: cross-sectional area against radial position, h̄ = {:.0} km",
                r.characteristic_height_m / 1e3
            ),
            vec![Chart::new(
                "A(r), Eq. (2.19); maximum A_m at R_G",
                "r (1000 km)",
                "A (mm²)",
                vec![Series::line("A(r)", area)],
            )],
        ),
    );
    Ok(())
}

/// Fig. 2.4: masses per unit A_m against stretched length.
fn fig2_4(it: &mut Item, s: &Scenario) {
    let mut rib = Vec::new();
    let mut cw = Vec::new();
    let mut tot = Vec::new();
    for k in 0..=36 {
        let length = 5.0e7 + 2.5e6 * k as f64;
        let mut p = s.ribbon;
        p.length_m = length;
        if let Ok(rb) = Ribbon::new(s.earth, p) {
            let per = 1e3 * p.max_area_m2 * 1e6; // kg → t per mm² of A_m
            let (m, c) = (rb.ribbon_mass_kg() / per, rb.counterweight_mass_kg() / per);
            rib.push((length / 1e6, m));
            cw.push((length / 1e6, c));
            tot.push((length / 1e6, m + c));
        }
    }
    it.plot(
        "fig2-4",
        Figure::new(
            "Fig. 2.4: ribbon, counterweight and total mass per unit A_m against stretched length",
            vec![Chart::new(
                &format!(
                    "σ0 = {} GPa, γ = {} kg/m³, E = {} GPa",
                    s.ribbon.stress_pa / 1e9,
                    s.ribbon.density_kg_m3,
                    s.ribbon.modulus_pa / 1e9
                ),
                "L (1000 km)",
                "mass per A_m (t/mm²)",
                vec![
                    Series::line("ribbon", rib),
                    Series::line("counterweight", cw),
                    Series::line("total", tot),
                ],
            )],
        ),
    );
}
