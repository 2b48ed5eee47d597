//! `stability` and `plan`: the rigid model's closed forms and climbing procedures.
use super::run::simulate;
use super::{emit, Failure, ScenarioArgs};
use space_elevator::check;
use space_elevator::design::Ribbon;
use space_elevator::launch::MAX_LIBRATION_AMPLITUDE_RAD;
use space_elevator::rigid::closed_form::{cancellation, phasing};
use space_elevator::rigid::RigidModel;
use space_elevator::scenario::Scenario;
use space_elevator::scenario::{ClimberSpec, LegSpec};
use std::path::PathBuf;

const DAY_S: f64 = 86_400.0;
/// Most climbers `plan phase` writes (each one a [[climbers]] entry of the scenario).
const MAX_PHASED_CLIMBERS: usize = 1000;

/// The scenario's design and base as a climber-free rigid model.
fn bare_model(scenario: &Scenario) -> Result<RigidModel, Failure> {
    let ribbon = Ribbon::rigid(scenario.earth, scenario.ribbon).map_err(Failure::input)?;
    Ok(RigidModel::new(ribbon, scenario.base, vec![], None))
}

#[derive(Debug, Clone, Default, clap::Args)]
pub struct StabilityArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Climber mass for M̄e and Eq. (4.10) (kg); default: the scenario's first climber, else 800.
    #[arg(long, value_name = "KG")]
    pub climber_kg: Option<f64>,
    #[arg(long)]
    pub json: bool,
}

pub fn stability(args: StabilityArgs) -> Result<(), Failure> {
    let scenario = args.scenario.load(Vec::new())?;
    let m_e = args
        .climber_kg
        .or(scenario.climbers.first().map(|c| c.mass_kg))
        .unwrap_or(800.0);
    if !(m_e.is_finite() && m_e > 0.0) {
        return Err(Failure::input(anyhow::anyhow!(
            "--climber-kg must be > 0 (kg), found {}",
            check::show(m_e)
        )));
    }
    let model = bare_model(&scenario)?;
    let st = model.stability(m_e);
    let w = model.libration_frequency();
    // C over the thesis's range of lengths, 75,000–120,000 km.
    let c_by_length: Vec<[f64; 2]> = (0..=9)
        .map(|k| {
            let length = 7.5e7 + 5.0e6 * k as f64;
            let mut s = scenario.clone();
            s.ribbon.length_m = length;
            bare_model(&s).map(|m| [length, m.stability(m_e).c])
        })
        .collect::<Result<_, _>>()?;
    let value = serde_json::json!({
        "libration_frequency_w": w,
        "libration_period_days": model.libration_period_days(),
        "climber_mass_kg": m_e,
        "mass_ratio_bar": model.mass_ratio_bar(m_e),
        "coefficients": { "a": st.a, "b": st.b, "c": st.c, "d": st.d },
        "eigenvalues_per_tau": st.eigenvalues,
        "c_by_length_m": c_by_length,
        "counterweight_mass_kg": model.counterweight_mass_kg(),
        "ribbon_mass_kg": model.ribbon_mass_kg(),
        "rotation_rate_rad_s": model.omega,
    });
    if args.json {
        return emit(&format!(
            "{}\n",
            serde_json::to_string_pretty(&value).map_err(Failure::run)?
        ));
    }
    let fixed = check::show_fixed;
    let signed = |v: f64| {
        let s = fixed(v, 5);
        if s.starts_with('-') {
            s
        } else {
            format!("+{s}")
        }
    };
    let mut out = format!(
        "Rigid ribbon (Ch. 4), L0 = {} km, Ω = {} rad/s\n",
        fixed(model.l0 / 1e3, 0),
        check::show(model.omega)
    );
    out.push_str(&format!(
        "  W (Eq. 4.16)                {}   libration period {} days\n",
        fixed(w, 5),
        fixed(model.libration_period_days(), 3)
    ));
    out.push_str(&format!(
        "  M̄e (Eq. 4.20), m_e = {} kg  {}\n",
        check::show(m_e),
        fixed(model.mass_ratio_bar(m_e), 5)
    ));
    out.push_str(&format!(
        "  Eq. (4.10): A = {}, B = {}, C = {}, D = {:.4e}\n",
        fixed(st.a, 4),
        fixed(st.b, 4),
        fixed(st.c, 5),
        st.d
    ));
    out.push_str("  eigenvalues (per τ):");
    for e in &st.eigenvalues {
        out.push_str(&format!("  {}{}i", signed(e[0]), signed(e[1])));
    }
    out.push_str("\n  C against ribbon length:");
    for [l, c] in &c_by_length {
        out.push_str(&format!("  {} km: {}", fixed(l / 1e3, 0), fixed(*c, 5)));
    }
    out.push('\n');
    emit(&out)
}

#[derive(Debug, Clone, clap::Subcommand)]
pub enum PlanKind {
    /// §4.3.2: cancel a residual libration with one climber (Eqs. 4.32, 4.34).
    Cancel {
        #[command(flatten)]
        scenario: ScenarioArgs,
        /// α_res to cancel (rad), in (0, 0.1]: the small-angle range of Eqs. (4.32)–(4.34).
        #[arg(long, allow_hyphen_values = true)]
        alpha_res_rad: f64,
        /// Start, fraction of the ribbon.
        #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
        from: f64,
        /// End, fraction of the ribbon.
        #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
        to: f64,
        /// n = 1, 2, 3… (transit of n libration periods).
        #[arg(long, default_value_t = 1)]
        n: u32,
        #[command(flatten)]
        output: PlanOutput,
    },
    /// §4.3.3: phase p identical climbers so that they leave no libration (Eq. 4.36). The
    /// scenario's first climber is the template.
    Phase {
        #[command(flatten)]
        scenario: ScenarioArgs,
        /// p, the number of climbers, 1 to 1000.
        #[arg(long)]
        climbers: usize,
        /// n = 0, 1, 2…
        #[arg(long, default_value_t = 0)]
        n: u32,
        #[command(flatten)]
        output: PlanOutput,
    },
}

#[derive(Debug, Clone, Default, clap::Args)]
pub struct PlanOutput {
    /// Write the plan as a runnable scenario (TOML).
    #[arg(long, value_name = "FILE")]
    pub write: Option<PathBuf>,
    /// Simulate the plan and print the residual libration it leaves.
    #[arg(long)]
    pub simulate: bool,
}

fn finish_plan(mut text: String, scenario: &Scenario, output: &PlanOutput) -> Result<(), Failure> {
    if let Some(path) = &output.write {
        let header = "# Written by `space-elevator plan`; run it with `space-elevator run`.\n";
        super::write_output(path, format!("{header}{}", scenario.to_toml()).as_bytes())?;
        text.push_str(&format!("  wrote {}\n", path.display()));
    }
    if output.simulate {
        let r = simulate(scenario, false)?;
        let s = &r.summary;
        text.push_str(&format!(
            "  simulated: residual libration {:.4e} rad after the last arrival (Eq. 4.23), max |α| in transit {:.4e} rad\n",
            s.residual_libration_rad.unwrap_or(f64::NAN),
            s.max_abs_libration_in_transit_rad
        ));
    }
    emit(&text)
}

pub fn plan(kind: PlanKind) -> Result<(), Failure> {
    match kind {
        PlanKind::Cancel {
            scenario,
            alpha_res_rad,
            from,
            to,
            n,
            output,
        } => {
            let mut s = scenario.load(Vec::new())?;
            if !(0.0..=1.0).contains(&from) || !(0.0..=1.0).contains(&to) || from == to {
                return Err(Failure::input(anyhow::anyhow!(
                    "--from and --to must be distinct fractions of the ribbon in [0, 1], found {} and {}",
                    check::show(from),
                    check::show(to)
                )));
            }
            if n == 0 {
                return Err(Failure::input(anyhow::anyhow!(
                    "--n must be ≥ 1 (libration periods in transit), found 0"
                )));
            }
            // One range, in one message: (0, max] (0 has no libration to cancel).
            if !(alpha_res_rad > 0.0 && alpha_res_rad <= MAX_LIBRATION_AMPLITUDE_RAD) {
                return Err(Failure::input(anyhow::anyhow!(
                    "--alpha-res-rad must be in (0, {}] (rad, a libration amplitude to cancel: \
                     Eqs. 4.32–4.34 are small-angle), found {}",
                    check::show(MAX_LIBRATION_AMPLITUDE_RAD),
                    check::show(alpha_res_rad)
                )));
            }
            let model = bare_model(&s)?;
            let (speed, mass) = cancellation(&model, alpha_res_rad, from, to, n);
            let speed_km_h = speed.abs() * model.l0 * model.omega * 3.6;
            let transit_s = (to - from).abs() / speed.abs() / model.omega;
            // The release condition α = +α_res, α' = 0 as the initial state; constant speed,
            // as Eqs. (4.30)–(4.34) assume.
            s.initial.alpha_rad = alpha_res_rad;
            s.initial.alpha_rate_rad_s = 0.0;
            s.climbers = vec![ClimberSpec {
                mass_kg: mass,
                from_fraction: Some(from),
                to_fraction: Some(to),
                speed_km_h: Some(speed_km_h),
                time_ratio: Some(0.0),
                ..ClimberSpec::default()
            }];
            s.run.duration_s = Some(transit_s + 10.0 * DAY_S);
            s.description = Some(format!(
                "Plan (§4.3.2): cancel α_res = {alpha_res_rad} rad with one climber {from} → {to}, n = {n}"
            ));
            let limit = model
                .ribbon
                .max_climber_mass_kg(s.operations.max_stress_increase_fraction);
            let text = format!(
                "Cancel α_res = {alpha_res_rad:e} rad with one climber from {from} to {to} (n = {n}):\n  \
                 cruise speed V_c = {:.6} (Eq. 4.32) = {speed_km_h:.2} km/h\n  \
                 climber mass m_e = {mass:.2} kg (Eq. 4.34){}\n  \
                 transit {:.3} days = {n} libration period(s)\n  \
                 release when α = +α_res (maximum eastward displacement), α' = 0\n",
                speed.abs(),
                if mass > limit {
                    format!(
                        ", above m_e,max = {limit:.1} kg: m_e ∝ n α_res/(to − from)², so {}",
                        if n > 1 {
                            "a smaller n (n = 1 is the lightest) or a longer climb lowers it"
                        } else {
                            "a longer climb lowers it (n = 1 is already the lightest)"
                        }
                    )
                } else {
                    String::new()
                },
                transit_s / DAY_S
            );
            if mass > limit {
                s.run.accept_overstress = true;
            }
            finish_plan(text, &s, &output)
        }
        PlanKind::Phase {
            scenario,
            climbers,
            n,
            output,
        } => {
            let mut s = scenario.load(Vec::new())?;
            if !(1..=MAX_PHASED_CLIMBERS).contains(&climbers) {
                return Err(Failure::input(anyhow::anyhow!(
                    "--climbers must be in [1, {MAX_PHASED_CLIMBERS}], found {climbers}"
                )));
            }
            let template = s.climbers.first().cloned().ok_or_else(|| {
                Failure::input(anyhow::anyhow!(
                    "the scenario has no [[climbers]] entry to use as the template"
                ))
            })?;
            let model = bare_model(&s)?;
            // The model's own free-libration frequency: W (Eq. 4.16) for the rigid ribbon, the
            // coupled pendulum mode about the parked state for the elastic one (§5.6).
            let w = if s.model == space_elevator::scenario::ModelKind::Elastic {
                space_elevator::model::build(&s)?.libration_frequency().0
            } else {
                model.libration_frequency()
            };
            let starts = phasing(w, climbers, n);
            s.climbers = starts
                .iter()
                .map(|tau| {
                    let mut c = template.clone();
                    c.start_s = template.start_s + tau / model.omega;
                    c.legs = template
                        .legs
                        .iter()
                        .map(|l| LegSpec {
                            start_s: None,
                            ..l.clone()
                        })
                        .collect();
                    c
                })
                .collect();
            let spacing_days = starts.get(1).map_or(0.0, |t| t / model.omega / DAY_S);
            if let Some(d) = s.run.duration_s.as_mut() {
                *d += starts.last().copied().unwrap_or(0.0) / model.omega;
            }
            s.description = Some(format!(
                "Plan (§4.3.3): {climbers} climbers phased by Eq. (4.36), n = {n}"
            ));
            let mut text = format!(
                "Phase {climbers} climbers (Eq. 4.36, n = {n}): W = {w:.5}, departures every {spacing_days:.4} days = (pn+1)/(pW) × 2π/Ω\n"
            );
            for (i, t) in starts.iter().enumerate() {
                text.push_str(&format!(
                    "  climber {i}: departs at {:.1} s ({:.4} days)\n",
                    t / model.omega,
                    t / model.omega / DAY_S
                ));
            }
            finish_plan(text, &s, &output)
        }
    }
}
