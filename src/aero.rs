//! Aerodynamic loads on the ribbon in the lower atmosphere (thesis §3.4): relative air velocity
//! (Eqs. 3.25–3.26), lift and drag (3.27)–(3.33), exponential atmosphere (3.34)–(3.35), and
//! their generalized forces on the rigid ribbon (Table 3.1) by Gauss–Legendre quadrature over
//! altitude, with nodes built once per design.
//!
//! Force direction. Eqs. (3.32)–(3.33) put the resultant C_D q |cos φ| at the angle 2φ from
//! the ribbon's normal n, on the far side of the relative wind (drag along v_rel, lift turned
//! away from n), and hold as printed only when n faces the flow (|φ| ≤ π/2); the code uses
//! their direction-independent form. A flat plate's pressure force is normal to the plate. Both are offered
//! ([`AeroForceModel`]); at the small incidence of every thesis case (φ of the order of α) they
//! differ by O(φ) in the along-ribbon component only, which enters Q_α and Q_db at second
//! order. The default is the thesis's.

use crate::ad::Real;
use crate::check;
use crate::quadrature::GaussLegendre;
use serde::{Deserialize, Serialize};

/// How the distributed force on a ribbon element is directed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum AeroForceModel {
    /// Eqs. (3.32)–(3.33) as printed: C_D q |cos φ| (sin 2φ i + cos 2φ j) b_eff ds.
    #[default]
    Thesis,
    /// Cross-flow (flat-plate normal force): C_D ½ρ v_n |v_n| n b_eff ds, v_n = v_rel·n.
    CrossFlow,
    /// The drag of Eq. (3.28) alone, along the relative wind: C_D ½ρ v_n² v̂_rel b_eff ds
    /// (the load of the thesis's wind-bubble analysis, Eq. 5.49).
    DragOnly,
}

impl AeroForceModel {
    /// The force on a ribbon element of exposed area `da` (m²) in air of density `rho`
    /// (kg/m³) whose velocity relative to the element has normal and tangential components
    /// `vn`, `vt` (m/s): (normal, tangential) components (N). The one force law of the crate,
    /// for the rigid ribbon (Table 3.1) and the elastic one alike; generic for AD.
    ///
    /// Eqs. (3.32)–(3.33) hold with n turned towards the flow (|φ| ≤ π/2): as printed, with
    /// n fixed, a wind on the −n side (cos φ < 0) would push the ribbon into the wind. With
    /// c = v_n/|v| and s = v_t/|v| the resultant C_D q |c| (2|c| v̂ − sgn(c) n) is that
    /// direction-independent form: normal ½ C_D ρ v_n (v_n² − v_t²)/|v|, tangential
    /// C_D ρ v_n² v_t/|v|.
    pub fn element_force<D: Real>(
        self,
        rho: D,
        drag_coefficient: f64,
        da: D,
        vn: D,
        vt: D,
    ) -> (D, D) {
        let v = (vn * vn + vt * vt).sqrt();
        match self {
            Self::Thesis => {
                let k = rho * drag_coefficient * da / v;
                (vn * (vn * vn - vt * vt) * k * 0.5, vn * vn * vt * k)
            }
            Self::CrossFlow => (
                rho * 0.5 * drag_coefficient * vn * vn.abs() * da,
                D::from(0.0),
            ),
            Self::DragOnly => {
                let k = rho * 0.5 * drag_coefficient * vn * vn * da / v;
                (vn * k, vt * k)
            }
        }
    }
}

/// Aerodynamic parameters (scenario table `[aerodynamics]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AeroParams {
    /// b_eff, width of ribbon exposed to the wind (m); the thesis's worst case is 5 cm.
    pub effective_width_m: f64,
    /// C_D of a thin flat plate (Hoerner), 1.18.
    pub drag_coefficient: f64,
    /// ρ0 of Eq. (3.34) (kg/m³), 1.3 (best fit over 0–100 km).
    pub sea_level_density_kg_m3: f64,
    /// H of Eq. (3.34) (m), 7074; in [100, 1e6] ([`SCALE_HEIGHT_RANGE_M`]).
    pub scale_height_m: f64,
    /// h_atm, top of the modelled atmosphere (m), 100 km; at most the ribbon length and
    /// [`MAX_ATMOSPHERE_SCALE_HEIGHTS`] scale heights.
    pub top_altitude_m: f64,
    /// Constant wind, positive eastward (m/s); the thesis's Fig. 4.6 is −30 (westward).
    /// |wind| ≤ [`MAX_WIND_M_S`], here and in `wind_table`.
    pub wind_eastward_m_s: Option<f64>,
    /// Wind as a piecewise-linear table of `[t_s, eastward_m_s]` rows, times increasing
    /// (held constant beyond its ends). Exclusive with `wind_eastward_m_s`.
    pub wind_table: Option<Vec<[f64; 2]>>,
    pub force_model: AeroForceModel,
}

impl Default for AeroParams {
    fn default() -> Self {
        Self {
            effective_width_m: 0.05,
            drag_coefficient: 1.18,
            sea_level_density_kg_m3: 1.3,
            scale_height_m: 7074.0,
            top_altitude_m: 100.0e3,
            wind_eastward_m_s: None,
            wind_table: None,
            force_model: AeroForceModel::Thesis,
        }
    }
}

/// A range error in `[aerodynamics]`: (key, message).
pub type AeroError = (String, String);

/// Strongest wind accepted (m/s, either direction): above the fastest jet-stream and tornado
/// winds ever measured (~135 m/s).
pub const MAX_WIND_M_S: f64 = 200.0;

/// Range of the scale height H (m): Earth's is ~7 km; below 100 m (or with h_atm above
/// [`MAX_ATMOSPHERE_SCALE_HEIGHTS`] H) the quadrature over the atmosphere, whose node count
/// scales as h_atm/H, would not fit in memory.
pub const SCALE_HEIGHT_RANGE_M: (f64, f64) = (100.0, 1.0e6);

/// h_atm may be at most this many scale heights (the density there is e^−100 ≈ 4e−44 of ρ0).
pub const MAX_ATMOSPHERE_SCALE_HEIGHTS: f64 = 100.0;

/// Upper limits of the loads' coefficients, far above any physical value, so that the forces
/// stay finite: b_eff ≤ 1000 m, C_D ≤ 10, ρ0 ≤ 1000 kg/m³.
pub const MAX_EFFECTIVE_WIDTH_M: f64 = 1.0e3;
pub const MAX_DRAG_COEFFICIENT: f64 = 10.0;
pub const MAX_SEA_LEVEL_DENSITY_KG_M3: f64 = 1.0e3;

impl AeroParams {
    /// Range checks of `[aerodynamics]` for a ribbon of length `ribbon_length_m`:
    /// (key, message).
    pub fn validate(&self, ribbon_length_m: f64) -> Result<(), AeroError> {
        let key = |k: &str| format!("aerodynamics.{k}");
        let bounded = |k: &str, v: f64, hi: f64, unit: &str| -> Result<(), AeroError> {
            check::positive(&key(k), v, unit)?;
            check::within(&key(k), v, 0.0, hi, unit)
        };
        bounded(
            "effective_width_m",
            self.effective_width_m,
            MAX_EFFECTIVE_WIDTH_M,
            "m",
        )?;
        bounded(
            "drag_coefficient",
            self.drag_coefficient,
            MAX_DRAG_COEFFICIENT,
            "dimensionless",
        )?;
        bounded(
            "sea_level_density_kg_m3",
            self.sea_level_density_kg_m3,
            MAX_SEA_LEVEL_DENSITY_KG_M3,
            "kg/m³",
        )?;
        let (lo, hi) = SCALE_HEIGHT_RANGE_M;
        check::within(&key("scale_height_m"), self.scale_height_m, lo, hi, "m")?;
        check::positive(&key("top_altitude_m"), self.top_altitude_m, "m")?;
        if self.top_altitude_m > ribbon_length_m {
            return Err((
                key("top_altitude_m"),
                format!(
                    "must not exceed the ribbon length {} m, found {}",
                    check::show(ribbon_length_m),
                    check::show(self.top_altitude_m)
                ),
            ));
        }
        let scale_heights = self.top_altitude_m / self.scale_height_m;
        if scale_heights > MAX_ATMOSPHERE_SCALE_HEIGHTS {
            return Err((
                key("top_altitude_m"),
                format!(
                    "must be at most {} scale heights (aerodynamics.scale_height_m = {} m), found {} m = {} H",
                    check::show(MAX_ATMOSPHERE_SCALE_HEIGHTS),
                    check::show(self.scale_height_m),
                    check::show(self.top_altitude_m),
                    check::show(scale_heights)
                ),
            ));
        }
        let wind = |k: &str, v: f64| {
            check::within(
                &key(k),
                v,
                -MAX_WIND_M_S,
                MAX_WIND_M_S,
                "m/s, positive eastward",
            )
        };
        match (&self.wind_eastward_m_s, &self.wind_table) {
            (Some(_), Some(_)) => {
                return Err((
                    key("wind_table"),
                    "give either wind_eastward_m_s (constant) or wind_table, not both".into(),
                ))
            }
            (Some(w), None) => wind("wind_eastward_m_s", *w)?,
            (None, None) => {
                return Err((
                    key("wind_eastward_m_s"),
                    "an [aerodynamics] table needs wind data: wind_eastward_m_s (m/s, positive \
                     eastward) or wind_table ([t_s, eastward_m_s] rows)"
                        .into(),
                ))
            }
            (None, Some(_)) => {}
        }
        if let Some(table) = &self.wind_table {
            if table.is_empty() {
                return Err((
                    key("wind_table"),
                    "must have at least one [t_s, eastward_m_s] row".into(),
                ));
            }
            for (i, row) in table.iter().enumerate() {
                let t_key = format!("wind_table[{i}][0]");
                if !row[0].is_finite() {
                    return Err((
                        key(&t_key),
                        format!(
                            "must be a finite time (s), found {} (not a finite number)",
                            check::show(row[0])
                        ),
                    ));
                }
                wind(&format!("wind_table[{i}][1]"), row[1])?;
                if i > 0 && row[0] <= table[i - 1][0] {
                    return Err((
                        key(&t_key),
                        format!(
                            "times must increase (s): {} follows {}",
                            check::show(row[0]),
                            check::show(table[i - 1][0])
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Eastward wind speed at time t (s).
    pub fn wind_at(&self, t: f64) -> f64 {
        if let Some(w) = self.wind_eastward_m_s {
            return w;
        }
        let table = match &self.wind_table {
            Some(t) if !t.is_empty() => t,
            _ => return 0.0,
        };
        if t <= table[0][0] {
            return table[0][1];
        }
        for pair in table.windows(2) {
            let ([t0, w0], [t1, w1]) = (pair[0], pair[1]);
            if t <= t1 {
                return w0 + (w1 - w0) * (t - t0) / (t1 - t0);
            }
        }
        table[table.len() - 1][1]
    }
}

/// Quadrature nodes along the lowest `top_altitude_m` of the ribbon, built once per design.
#[derive(Debug, Clone)]
pub struct AeroTable {
    pub params: AeroParams,
    /// s_k (m) along the ribbon.
    s: Vec<f64>,
    /// w_k b_eff (m²): weight times exposed width.
    area: Vec<f64>,
}

/// Geometry the generalized forces need (SI).
#[derive(Debug, Clone, Copy)]
pub struct AeroFrame {
    /// R, where the ribbon's base is (m).
    pub radius_m: f64,
}

impl AeroTable {
    /// Panels of half a scale height, 8 Gauss points each: converged to ~1e-13 (tested).
    pub fn new(params: AeroParams) -> Self {
        Self::with_resolution(params, 0.5, 8)
    }

    fn with_resolution(params: AeroParams, panel_heights: f64, points: usize) -> Self {
        let panels = (params.top_altitude_m / (panel_heights * params.scale_height_m))
            .ceil()
            .max(1.0) as usize;
        let (s, area) = GaussLegendre::new(points)
            .uniform(0.0, params.top_altitude_m, panels)
            .into_iter()
            .map(|(x, w)| (x, w * params.effective_width_m))
            .unzip();
        Self { params, s, area }
    }

    /// Generalized forces on the rigid ribbon, Table 3.1: (Q_α, Q_db) in N·m and N, for
    /// libration α, its rate α̇ (rad/s), base displacement d_b (m) and velocity ḋ_b (m/s), and
    /// the eastward wind (m/s). Generic so that forward-mode AD gives their derivatives.
    pub fn generalized_forces<D: Real>(
        &self,
        frame: &AeroFrame,
        wind: f64,
        alpha: D,
        alpha_rate: D,
        db: D,
        db_rate: D,
    ) -> (D, D) {
        let p = &self.params;
        let (sa, ca) = alpha.sin_cos();
        let mut q_alpha = D::from(0.0);
        let mut q_db = D::from(0.0);
        for (&s, &da) in self.s.iter().zip(&self.area) {
            // Position (vertical, horizontal) and altitude, Eq. (3.35).
            let rv = ca * s + frame.radius_m;
            let rh = db + sa * s;
            let alt = (rv * rv + rh * rh).sqrt() - frame.radius_m;
            let rho = (alt * (-1.0 / p.scale_height_m)).exp() * p.sea_level_density_kg_m3;
            // v_rel = v_atm + v_wind − v_P, Eq. (3.25); v_atm cancels the frame's rotation,
            // leaving the wind minus the element's velocity relative to the Earth,
            // ḋ_b e_h + s α̇ j with j = −sin α e_v + cos α e_h.
            let vv = alpha_rate * sa * s;
            let vh = -(db_rate + alpha_rate * ca * s) + wind;
            let v2 = vv * vv + vh * vh;
            if v2.re() == 0.0 {
                continue;
            }
            // Normal component v_rel·n, n = j (Eq. 3.29), and the tangential one
            // v_t = (v_rel × n)·k = v_v cos α + v_h sin α.
            let vn = vh * ca - vv * sa;
            let vt = vv * ca + vh * sa;
            let (fj, fi) =
                p.force_model
                    .element_force(rho, p.drag_coefficient, D::from(da), vn, vt);
            // Q_α = ∫ s j·dF, Q_db = ∫ e_h·dF (e_h·i = sin α, e_h·j = cos α).
            q_alpha += fj * s;
            q_db += fj * ca + fi * sa;
        }
        (q_alpha, q_db)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(model: AeroForceModel) -> AeroParams {
        AeroParams {
            wind_eastward_m_s: Some(-30.0),
            force_model: model,
            ..AeroParams::default()
        }
    }

    const FRAME: AeroFrame = AeroFrame {
        radius_m: 6_378_137.0,
    };

    #[test]
    fn vertical_ribbon_in_steady_wind_matches_eq_4_39() {
        // α = 0, ribbon at rest: φ = 0, dF_h = C_D q b ds, Q_α = ½ C_D ρ0 b v² ∫ s e^{−s/H} ds.
        for model in [AeroForceModel::Thesis, AeroForceModel::CrossFlow] {
            let p = params(model);
            let t = AeroTable::new(p.clone());
            let (qa, qb) = t.generalized_forces(&FRAME, -30.0, 0.0_f64, 0.0, 0.0, 0.0);
            let (h, top) = (p.scale_height_m, p.top_altitude_m);
            let k =
                0.5 * p.drag_coefficient * p.sea_level_density_kg_m3 * p.effective_width_m * 900.0;
            let exact_qa = -k * (h * h - h * (h + top) * (-top / h).exp());
            let exact_qb = -k * h * (1.0 - (-top / h).exp());
            assert!(
                ((qa - exact_qa) / exact_qa).abs() < 1e-12,
                "{model:?}: {qa} vs {exact_qa}"
            );
            assert!(((qb - exact_qb) / exact_qb).abs() < 1e-12);
        }
    }

    #[test]
    fn quadrature_is_converged_for_a_tilted_moving_ribbon() {
        let p = params(AeroForceModel::Thesis);
        let coarse = AeroTable::new(p.clone());
        let fine = AeroTable::with_resolution(p, 0.125, 16);
        let args = (-30.0, 2e-3_f64, 3e-6, 4.0, 0.01);
        let a = coarse.generalized_forces(&FRAME, args.0, args.1, args.2, args.3, args.4);
        let b = fine.generalized_forces(&FRAME, args.0, args.1, args.2, args.3, args.4);
        assert!(((a.0 - b.0) / b.0).abs() < 1e-12 && ((a.1 - b.1) / b.1).abs() < 1e-12);
    }

    #[test]
    fn the_two_force_models_differ_at_second_order_in_incidence() {
        let thesis = AeroTable::new(params(AeroForceModel::Thesis));
        let cross = AeroTable::new(params(AeroForceModel::CrossFlow));
        for alpha in [1e-3_f64, 1e-2] {
            let a = thesis.generalized_forces(&FRAME, -30.0, alpha, 0.0, 0.0, 0.0);
            let b = cross.generalized_forces(&FRAME, -30.0, alpha, 0.0, 0.0, 0.0);
            let rel = ((a.0 - b.0) / b.0).abs();
            assert!(rel < 3.0 * alpha * alpha, "α = {alpha}: {rel:e}");
        }
    }

    #[test]
    fn wind_tables_interpolate_and_validate() {
        let mut p = AeroParams {
            wind_table: Some(vec![[0.0, 0.0], [100.0, -20.0], [200.0, -20.0]]),
            ..AeroParams::default()
        };
        assert!(p.validate(1e8).is_ok());
        assert_eq!(p.wind_at(-5.0), 0.0);
        assert!((p.wind_at(25.0) + 5.0).abs() < 1e-12);
        assert_eq!(p.wind_at(1e6), -20.0);
        p.wind_table = Some(vec![[0.0, 0.0], [100.0, -20.0], [50.0, 1.0]]);
        let e = p.validate(1e8).unwrap_err();
        assert_eq!(e.0, "aerodynamics.wind_table[2][0]");
        p.wind_table = None;
        assert!(p.validate(1e8).unwrap_err().1.contains("needs wind data"));
    }
}
