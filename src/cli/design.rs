//! `space-elevator design`: the properties of Chapter 2.
use super::{emit, Failure, ScenarioArgs};
use space_elevator::check::{show, show_fixed};
use space_elevator::design::DesignReport;
use space_elevator::scenario::Override;

/// `design` arguments.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct DesignArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    #[command(flatten)]
    pub flags: DesignFlags,
    /// Print SI values as JSON instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// Design flags (SI scenario keys in convenient units); a flag overrides the scenario file,
/// and --set overrides both.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct DesignFlags {
    /// L, stretched ribbon length (km) [ribbon.length_m; default 100,000 km].
    #[arg(long, allow_hyphen_values = true, value_name = "KM")]
    pub length_km: Option<f64>,
    /// σ0, nominal stress (GPa) [ribbon.stress_pa; default 35 GPa].
    #[arg(long, allow_hyphen_values = true, value_name = "GPA")]
    pub stress_gpa: Option<f64>,
    /// γ, bulk density (kg/m³) [ribbon.density_kg_m3; default 1300].
    #[arg(long, allow_hyphen_values = true, value_name = "KG_M3")]
    pub density_kg_m3: Option<f64>,
    /// E, modulus of elasticity (GPa) [ribbon.modulus_pa; default 1000 GPa].
    #[arg(long, allow_hyphen_values = true, value_name = "GPA")]
    pub modulus_gpa: Option<f64>,
    /// A_m, maximum cross-section (mm²) [ribbon.max_area_m2; default 10 mm²].
    #[arg(long, allow_hyphen_values = true, value_name = "MM2")]
    pub max_area_mm2: Option<f64>,
    /// m_e, a climber mass to check against the limit (kg) [operations.climber_mass_kg].
    #[arg(long, allow_hyphen_values = true, value_name = "KG")]
    pub climber_kg: Option<f64>,
    /// ν, allowed stress increase due to a climber, fraction of σ0 in (0, 1]
    /// [operations.max_stress_increase_fraction; default 0.1].
    #[arg(long, allow_hyphen_values = true, value_name = "FRACTION")]
    pub nu: Option<f64>,
    /// C_e, electricity cost (USD/MJ) [operations.electricity_usd_per_mj; default 0.012].
    #[arg(long, allow_hyphen_values = true, value_name = "USD_PER_MJ")]
    pub electricity_usd_per_mj: Option<f64>,
    /// η, overall efficiency in (0, 1] [operations.efficiency; default 0.3].
    #[arg(long, allow_hyphen_values = true, value_name = "FRACTION")]
    pub efficiency: Option<f64>,
    /// M̄p, payload over climber mass in (0, 1] [operations.payload_fraction; default 0.65].
    #[arg(long, allow_hyphen_values = true, value_name = "FRACTION")]
    pub payload_fraction: Option<f64>,
}

impl DesignFlags {
    /// The flags as scenario overrides in SI; a flag whose value in SI is beyond the range of
    /// a number (`--stress-gpa 1e300`) is an input error naming the flag.
    pub fn overrides(&self) -> Result<Vec<Override>, Failure> {
        let conversions = [
            ("--length-km", "ribbon.length_m", self.length_km, 1e3),
            ("--stress-gpa", "ribbon.stress_pa", self.stress_gpa, 1e9),
            (
                "--density-kg-m3",
                "ribbon.density_kg_m3",
                self.density_kg_m3,
                1.0,
            ),
            ("--modulus-gpa", "ribbon.modulus_pa", self.modulus_gpa, 1e9),
            (
                "--max-area-mm2",
                "ribbon.max_area_m2",
                self.max_area_mm2,
                1e-6,
            ),
            (
                "--climber-kg",
                "operations.climber_mass_kg",
                self.climber_kg,
                1.0,
            ),
            (
                "--nu",
                "operations.max_stress_increase_fraction",
                self.nu,
                1.0,
            ),
            (
                "--electricity-usd-per-mj",
                "operations.electricity_usd_per_mj",
                self.electricity_usd_per_mj,
                1.0,
            ),
            (
                "--efficiency",
                "operations.efficiency",
                self.efficiency,
                1.0,
            ),
            (
                "--payload-fraction",
                "operations.payload_fraction",
                self.payload_fraction,
                1.0,
            ),
        ];
        let mut out = Vec::new();
        for (flag, key, v, factor) in conversions {
            let Some(v) = v else { continue };
            let si = v * factor;
            if v.is_finite() && !si.is_finite() {
                return Err(Failure::input(anyhow::anyhow!(
                    "{flag} {} is beyond the range of a number once converted to SI ({key} \
                     = {} × {}: its magnitude at most {})",
                    show(v),
                    show(v),
                    show(factor),
                    show(f64::MAX)
                )));
            }
            out.push(Override::number(key, si));
        }
        Ok(out)
    }
}

pub fn run(args: DesignArgs) -> Result<(), Failure> {
    let scenario = args.scenario.load(args.flags.overrides()?)?;
    let report = DesignReport::new(scenario.earth, scenario.ribbon, scenario.operations)
        .map_err(Failure::input)?;
    if args.json {
        let json = serde_json::to_string_pretty(&report).map_err(Failure::run)?;
        emit(&format!("{json}\n"))
    } else {
        emit(&table(&report))
    }
}

fn table(r: &DesignReport) -> String {
    let km = |m: f64| m / 1e3;
    let e = &r.earth;
    let mut out = String::new();
    out.push_str("Space-elevator design (thesis Ch. 2)\n");
    out.push_str(&format!(
        "  Earth: μ = {} m³/s², R = {} km, Ω = {} rad/s\n",
        show(e.gravitational_parameter_m3_s2),
        show(km(e.radius_m)),
        show(e.rotation_rate_rad_s)
    ));
    out.push_str(&format!(
        "  Ribbon: L = {} km, σ0 = {} GPa, γ = {} kg/m³, E = {} GPa, A_m = {} mm²\n\n",
        show(km(r.stretched_length_m)),
        show(r.ribbon.stress_pa / 1e9),
        show(r.ribbon.density_kg_m3),
        show(r.ribbon.modulus_pa / 1e9),
        show(r.ribbon.max_area_m2 * 1e6)
    ));
    let mut line = |label: &str, value: String, eq: &str| {
        out.push_str(&format!("  {label:<50} {value:>18}   {eq}\n").replace("   \n", "\n"));
    };
    shape_lines(r, &mut line);
    mass_lines(r, &mut line);
    energy_lines(r, &mut line);
    out
}

/// The table's lines on the ribbon's lengths and taper (Eqs. 2.3–2.22).
fn shape_lines(r: &DesignReport, line: &mut impl FnMut(&str, String, &str)) {
    let km = |m: f64| m / 1e3;
    line(
        "geosynchronous radius R_G",
        format!("{} km", show_fixed(km(r.geosynchronous_radius_m), 1)),
        "Eq. (2.4)",
    );
    line(
        "self-balanced length L",
        format!("{} km", show_fixed(km(r.self_balanced_length_m), 1)),
        "Eq. (2.3)",
    );
    line(
        "  (L + R)/R_G",
        show_fixed(r.self_balanced_radius_over_geosynchronous, 4),
        "",
    );
    line(
        "nominal strain ε0 = σ0/E",
        show_fixed(r.nominal_strain, 4),
        "Eq. (2.5)",
    );
    line(
        "unstretched length L0",
        format!("{} km", show_fixed(km(r.unstretched_length_m), 1)),
        "Eq. (2.7)",
    );
    line(
        "characteristic height h̄",
        format!("{} km", show_fixed(km(r.characteristic_height_m), 1)),
        "Eq. (2.14)",
    );
    line(
        "taper ratio A_m/A0 (with 1+ε0)",
        show_fixed(r.taper_ratio, 4),
        "Eq. (2.22)",
    );
    line(
        "taper ratio, Pearson's form (no 1+ε0)",
        show_fixed(r.taper_ratio_pearson, 4),
        "",
    );
}

/// The table's lines on the masses and the climber limit (Eqs. 2.25–2.29).
fn mass_lines(r: &DesignReport, line: &mut impl FnMut(&str, String, &str)) {
    let t = |kg: f64| kg / 1e3;
    line(
        "base cross-section A0",
        format!("{} mm²", show_fixed(r.base_area_m2 * 1e6, 4)),
        "",
    );
    line(
        "ribbon mass m_t",
        format!("{} t", show_fixed(t(r.ribbon_mass_kg), 1)),
        "Eq. (2.25)",
    );
    line(
        "counterweight mass m_c",
        format!("{} t", show_fixed(t(r.counterweight_mass_kg), 1)),
        "Eq. (2.27)",
    );
    line(
        "total mass",
        format!("{} t", show_fixed(t(r.total_mass_kg), 1)),
        "",
    );
    line(
        &format!(
            "max climber mass (ν = {})",
            show(r.operations.max_stress_increase_fraction)
        ),
        format!("{} kg", show_fixed(r.max_climber_mass_kg, 1)),
        "Eq. (2.29)",
    );
    line(
        "  per unit ν",
        format!("{} t", show_fixed(t(r.max_climber_mass_per_nu_kg), 3)),
        "",
    );
    if let (Some(m), Some(f)) = (
        r.operations.climber_mass_kg,
        r.climber_stress_increase_fraction,
    ) {
        let verdict = if f <= r.operations.max_stress_increase_fraction {
            "within ν"
        } else {
            "EXCEEDS ν"
        };
        line(
            &format!("stress increase by a {} kg climber at the base", show(m)),
            format!("{} % ({verdict})", show_fixed(100.0 * f, 2)),
            "Eq. (2.28)",
        );
    }
}

/// The table's lines on the energy and cost of a climb to GEO (Eqs. 2.32–2.35).
fn energy_lines(r: &DesignReport, line: &mut impl FnMut(&str, String, &str)) {
    let mj = |j: f64| j / 1e6;
    line(
        "work to GEO per kg",
        format!("{} MJ/kg", show_fixed(mj(r.work_to_geo_j_per_kg), 2)),
        "Eq. (2.32)",
    );
    line(
        "energy gain to GEO per kg",
        format!("{} MJ/kg", show_fixed(mj(r.energy_gain_to_geo_j_per_kg), 2)),
        "Eq. (2.34)",
    );
    line(
        "  of which from the Earth's spin",
        format!(
            "{} MJ/kg",
            show_fixed(mj(r.energy_from_earth_spin_j_per_kg), 2)
        ),
        "",
    );
    line(
        "energy cost to GEO",
        format!("{} USD/kg", show_fixed(r.cost_to_geo_usd_per_kg, 2)),
        "Eq. (2.35)",
    );
}
