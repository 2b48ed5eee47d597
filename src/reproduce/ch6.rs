//! Ch. 6: orbits of released payloads (Figs. 6.1–6.5).

use super::{bare_rigid, scenario, Check, Item, ReproduceError, BASELINE};
use crate::earth::Earth;
use crate::launch::{
    cheap_circular_range, circularise, libration_impulse_m_s, lowest_release_altitude_m,
    parabolic_release_altitude_m, static_release, vertical_release_with_libration,
};
use crate::output::{Chart, Figure, Series};
use crate::rigid::{BaseParams, RigidModel};
use crate::scenario::Scenario;

fn launch_setup(item: &str) -> Result<(Scenario, RigidModel), ReproduceError> {
    let s = scenario(item, BASELINE, &[])?;
    let model = bare_rigid(
        item,
        &s,
        BaseParams {
            fixed: true,
            ..s.base
        },
    )?;
    Ok((s, model))
}

pub(super) fn fig6_1_2() -> Result<Item, ReproduceError> {
    let id = "fig6-1";
    let mut it = Item::new(
        id,
        "ch6",
        "Figs. 6.1–6.2: free orbits of payloads released from the static ribbon",
        "space-elevator launch scenarios/thesis-baseline.toml",
    );
    let (s, _) = launch_setup(id)?;
    let earth = s.earth;
    let r = earth.radius_m;
    let parabolic = parabolic_release_altitude_m(&earth);
    let lowest = lowest_release_altitude_m(&earth, 100e3);
    let f = "Fig. 6.1";
    it.q(
        f,
        "parabolic release altitude",
        "km",
        "7.345 R ≈ 46,850 km",
        Some(46_850.0),
        parabolic / 1e3,
        Check::Relative(1e-3),
        "R = 6,378.137 km; the thesis's R is not given",
    );
    it.q(
        f,
        "parabolic release altitude over R",
        "",
        "7.345",
        Some(7.345),
        parabolic / r,
        Check::Relative(1e-3),
        "",
    );
    it.q(
        f,
        "lowest release, perigee 100 km",
        "km",
        "23,500 km",
        Some(23_500.0),
        lowest / 1e3,
        Check::Relative(5e-3),
        "",
    );
    let top = parabolic.min(s.ribbon.length_m) * 0.995;
    let alts: Vec<f64> = (0..=200)
        .map(|k| lowest + (top - lowest) * k as f64 / 200.0)
        .collect();
    let orbits: Vec<_> = alts.iter().map(|&d| static_release(&earth, d)).collect();
    let amax = 40.0;
    it.plot(
        "fig6-1",
        Figure::new(
            "Fig. 6.1: orbit parameters against release altitude",
            vec![
                Chart::new(
                    "(a) semi-major axis / R (clipped at 40)",
                    "d0 / R",
                    "a / R",
                    vec![Series::line(
                        "a / R",
                        alts.iter()
                            .zip(&orbits)
                            .map(|(d, o)| (d / r, (o.semi_major_axis_m / r).min(amax)))
                            .collect(),
                    )],
                ),
                Chart::new(
                    "(b) eccentricity",
                    "d0 / R",
                    "e",
                    vec![Series::line(
                        "e",
                        alts.iter()
                            .zip(&orbits)
                            .map(|(d, o)| (d / r, o.eccentricity.min(1.0)))
                            .collect(),
                    )],
                ),
            ],
        ),
    );
    let free: Vec<(f64, f64, f64)> = alts
        .iter()
        .zip(&orbits)
        .filter(|(_, o)| o.apogee_altitude_m.is_finite())
        .map(|(d, o)| {
            (
                d / 1e3,
                o.perigee_altitude_m / 1e3,
                o.apogee_altitude_m / 1e3,
            )
        })
        .collect();
    it.plot(
        "fig6-2",
        Figure::new(
            "Fig. 6.2: free Earth orbits from the space elevator",
            vec![Chart::new(
                "perigee and apogee altitudes against release altitude (log scale)",
                "release altitude (km)",
                "altitude (km)",
                vec![
                    Series::line("perigee", free.iter().map(|x| (x.0, x.1)).collect()),
                    Series::line("apogee", free.iter().map(|x| (x.0, x.2)).collect()),
                ],
            )
            .log(false, true)],
        ),
    );
    Ok(it)
}

pub(super) fn fig6_3_4() -> Result<Item, ReproduceError> {
    let id = "fig6-3";
    let mut it = Item::new(
        id,
        "ch6",
        "Figs. 6.3–6.4: impulse to circularise, and the release altitude",
        "space-elevator launch scenarios/thesis-baseline.toml",
    );
    let (s, _) = launch_setup(id)?;
    let earth = s.earth;
    let length = s.ribbon.length_m;
    let (low, high) = cheap_circular_range(&earth, 100.0, length);
    let f = "Fig. 6.3";
    it.q(
        f,
        "circular orbits for < 100 m/s, lower",
        "km",
        "30,300 km",
        Some(30_300.0),
        (low - earth.radius_m) / 1e3,
        Check::Relative(0.01),
        &format!(
            "the thesis's figures are altitudes (radius {:.0} km)",
            low / 1e3
        ),
    );
    it.q(
        f,
        "circular orbits for < 100 m/s, upper",
        "km",
        "43,500 km",
        Some(43_500.0),
        (high - earth.radius_m) / 1e3,
        Check::Relative(0.01),
        &format!("altitude; radius {:.0} km", high / 1e3),
    );
    let leo = circularise(&earth, earth.radius_m + 300e3, length);
    it.q(
        f,
        "impulse to a 300 km circular orbit, opposite apsis",
        "km/s",
        "> 3 km/s",
        Some(3.0),
        leo.delta_v_opposite_apsis_m_s / 1e3,
        Check::None,
        &format!(
            "by the opposite-apsis impulse; {:.2} km/s circularising at release (Fig. 6.4)",
            leo.delta_v_at_release_m_s / 1e3
        ),
    );
    circularisation_plots(&mut it, &earth, length);
    Ok(it)
}

/// Figs. 6.3–6.4: the impulse and release altitude that reach circular orbits of radius r_c.
fn circularisation_plots(it: &mut Item, earth: &Earth, length: f64) {
    let radii: Vec<f64> = (0..=200)
        .map(|k| (earth.radius_m + 300e3) + (60_000e3 - earth.radius_m - 300e3) * k as f64 / 200.0)
        .collect();
    let circ: Vec<_> = radii
        .iter()
        .map(|&rc| circularise(earth, rc, length))
        .collect();
    it.plot(
        "fig6-3",
        Figure::new(
            "Fig. 6.3: minimum cost and release altitude to reach circular orbits",
            vec![
                Chart::new(
                    "(top) impulse at the opposite apsis",
                    "r_c (km)",
                    "Δv (m/s)",
                    vec![Series::line(
                        "Δv",
                        radii
                            .iter()
                            .zip(&circ)
                            .map(|(x, c)| (x / 1e3, c.delta_v_best_m_s))
                            .collect(),
                    )],
                ),
                Chart::new(
                    "(bottom) release altitude of the original elliptic orbit",
                    "r_c (km)",
                    "release altitude (km)",
                    vec![Series::line(
                        "release altitude",
                        radii
                            .iter()
                            .zip(&circ)
                            .map(|(x, c)| (x / 1e3, c.release_altitude_m / 1e3))
                            .collect(),
                    )],
                ),
            ],
        ),
    );
    it.plot(
        "fig6-4",
        Figure::new(
            "Fig. 6.4: impulse for two ways of circularising",
            vec![Chart::new(
                "at the opposite apsis and at release",
                "r_c (km)",
                "Δv (m/s)",
                vec![
                    Series::line(
                        "opposite apsis",
                        radii
                            .iter()
                            .zip(&circ)
                            .map(|(x, c)| (x / 1e3, c.delta_v_opposite_apsis_m_s))
                            .collect(),
                    ),
                    Series::line(
                        "at release",
                        radii
                            .iter()
                            .zip(&circ)
                            .map(|(x, c)| (x / 1e3, c.delta_v_at_release_m_s))
                            .collect(),
                    ),
                ],
            )],
        ),
    );
}

pub(super) fn fig6_5() -> Result<Item, ReproduceError> {
    let id = "fig6-5";
    let mut it = Item::new(
        id,
        "ch6",
        "Fig. 6.5: vertical release at GEO from a librating ribbon",
        "space-elevator launch scenarios/thesis-baseline.toml",
    );
    let (s, model) = launch_setup(id)?;
    let earth = s.earth;
    let geo = earth.geosynchronous_radius_m() - earth.radius_m;
    let still = static_release(&earth, geo);
    let w = model.libration_frequency();
    it.q(
        "Fig. 6.5",
        "ΩW",
        "rad/s",
        "≈ 1.5e-5 rad/s",
        Some(1.5e-5),
        model.omega * w,
        Check::None,
        &format!("= Ω × {w:.4}"),
    );
    let o = vertical_release_with_libration(&model, 1e-3, geo);
    it.q(
        "Fig. 6.5",
        "Δa at α_res = 1 mrad",
        "km",
        "tens of km",
        None,
        (o.semi_major_axis_m - still.semi_major_axis_m) / 1e3,
        Check::None,
        &format!(
            "Δv of Eq. (6.3) = {:.3} m/s",
            libration_impulse_m_s(&model, 1e-3, geo)
        ),
    );
    it.q(
        "Fig. 6.5",
        "eccentricity at α_res = 1 mrad",
        "",
        "~ 1e-3",
        None,
        o.eccentricity,
        Check::None,
        "5 mrad gives 1.6e-3",
    );
    let alphas: Vec<f64> = (0..=50).map(|k| 5e-3 * k as f64 / 50.0).collect();
    let orbits: Vec<_> = alphas
        .iter()
        .map(|&a| vertical_release_with_libration(&model, a, geo))
        .collect();
    it.plot(
        "fig6-5",
        Figure::new(
            "Fig. 6.5: deviation of the geosynchronous orbit due to residual libration",
            vec![
                Chart::new(
                    "(a) change of semi-major axis",
                    "alpha_res (mrad)",
                    "Δa (km)",
                    vec![Series::line(
                        "Δa",
                        alphas
                            .iter()
                            .zip(&orbits)
                            .map(|(a, o)| {
                                (
                                    a * 1e3,
                                    (o.semi_major_axis_m - still.semi_major_axis_m) / 1e3,
                                )
                            })
                            .collect(),
                    )],
                ),
                Chart::new(
                    "(b) eccentricity",
                    "alpha_res (mrad)",
                    "e",
                    vec![Series::line(
                        "e",
                        alphas
                            .iter()
                            .zip(&orbits)
                            .map(|(a, o)| (a * 1e3, o.eccentricity))
                            .collect(),
                    )],
                ),
            ],
        ),
    );
    Ok(it)
}
