//! `stability` (the rigid model's closed forms) and `plan`: the climbing procedures of
//! §4.3.2–4.3.3 on every model, timed by the model's own libration mode and checked (and,
//! where Eqs. 4.32–4.36 leave more than [`GOAL`], corrected) on its own simulation.
use super::run::simulate;
use super::{emit, Failure, ScenarioArgs};
use space_elevator::check;
use space_elevator::design::Ribbon;
use space_elevator::launch::MAX_LIBRATION_AMPLITUDE_RAD;
use space_elevator::rigid::closed_form::phasing;
use space_elevator::rigid::RigidModel;
use space_elevator::run::RunSummary;
use space_elevator::scenario::Scenario;
use space_elevator::scenario::{ClimberSpec, LegSpec};
use std::path::PathBuf;

const DAY_S: f64 = 86_400.0;
/// Most climbers `plan phase` writes (each one a [[climbers]] entry of the scenario).
const MAX_PHASED_CLIMBERS: usize = 1000;
/// What a plan aims at: the residual its own simulation leaves, as a fraction of α_res
/// (`cancel`) or of one climber's residual (`phase`). Above it the plan is corrected.
const GOAL: f64 = 0.01;
/// Most simulations a correction runs (besides the first check).
const MAX_CORRECTION_RUNS: usize = 8;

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
    // The bounds of a scenario's climbers[].mass_kg.
    super::check_flag(check::within(
        "--climber-kg",
        m_e,
        space_elevator::scenario::MIN_CLIMBER_MASS_KG,
        space_elevator::scenario::MAX_CLIMBER_MASS_KG,
        "kg",
    ))?;
    let model = bare_model(&scenario)?;
    let st = model.stability(m_e);
    let w = model.libration_frequency();
    // §4.1 is the rigid ribbon's analysis; a scenario of another model also gets that model's
    // own libration frequency, so that the two are not confused.
    let own = if scenario.model == space_elevator::scenario::ModelKind::Rigid {
        None
    } else {
        Some(own_frequency(&scenario)?)
    };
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
        "model": scenario.model.name(),
        "model_libration_frequency": own.as_ref().map(|o| o.0),
        "model_libration_frequency_source": own.as_ref().map(|o| o.1.clone()),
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
    if let Some((w_own, source)) = &own {
        out.push_str(&format!(
            "  this scenario's model ({}): libration frequency ω = {} per Ω (period {} days), {source}; \
             the figures above are the rigid ribbon's of the same design\n",
            scenario.model.name(),
            fixed(*w_own, 5),
            fixed(2.0 * std::f64::consts::PI / (w_own * model.omega) / 86_400.0, 3)
        ));
    }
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
    /// Accepted for compatibility: every plan is checked by its own simulation (and
    /// corrected on it where Eqs. 4.32–4.36 leave more than 1 %), which prints the residual.
    #[arg(long)]
    pub simulate: bool,
}

/// The model's own libration frequency (per τ) and where it came from: its lowest mode
/// about the scenario's state with the climbers parked ([`Model::libration_mode`]), else
/// the model's [`Model::libration_frequency`].
///
/// [`Model::libration_mode`]: space_elevator::model::Model::libration_mode
/// [`Model::libration_frequency`]: space_elevator::model::Model::libration_frequency
fn own_frequency(s: &Scenario) -> Result<(f64, String), Failure> {
    let mut model = space_elevator::model::build(s)?;
    Ok(match model.libration_mode() {
        Some(m) => (m.frequency, m.source),
        None => model.libration_frequency(),
    })
}

/// A plan's scenario loaded back through the scenario checks and built: what `--write`
/// would write is a scenario `run` accepts.
fn validated(s: &Scenario) -> Result<Scenario, Failure> {
    let text = s.to_toml();
    let back = Scenario::from_toml(&text, "(the plan)", &[]).map_err(|e| {
        Failure::input(anyhow::anyhow!(
            "the planned scenario is not valid, nothing written: {e}"
        ))
    })?;
    space_elevator::model::build(&back).map_err(|e| {
        Failure::input(anyhow::anyhow!(
            "the planned scenario is not valid, nothing written: {e}"
        ))
    })?;
    Ok(back)
}

/// What a plan's own simulation left after its last arrival.
#[derive(Debug, Clone, Copy)]
struct Check {
    /// Amplitude of the libration mode (rad).
    amplitude: f64,
    /// The residual as a plane vector A (cos Ψ, sin Ψ), Ψ = ψ + ω τ_f its phase referred to
    /// τ = 0 (α = A cos(ωτ − Ψ)), so that plans arriving at different times compare.
    vector: [f64; 2],
    eq4_23: f64,
    max_in_transit: f64,
}

fn check(s: &Scenario) -> Result<Check, Failure> {
    let r = simulate(s, false)?;
    from_summary(&r.summary, s.earth.rotation_rate_rad_s)
}

fn from_summary(sm: &RunSummary, omega: f64) -> Result<Check, Failure> {
    let (Some(a), Some(tf)) = (sm.residual_libration_rad, sm.last_arrival_days) else {
        return Err(Failure::run(anyhow::anyhow!(
            "the plan's simulation ended before its last arrival: no residual to check (raise run.duration_s)"
        )));
    };
    let psi = sm.residual_phase_rad.unwrap_or(0.0) + sm.libration_frequency * tf * DAY_S * omega;
    Ok(Check {
        amplitude: a,
        vector: [a * psi.cos(), a * psi.sin()],
        eq4_23: sm.residual_eq4_23_rad.unwrap_or(f64::NAN),
        max_in_transit: sm.max_abs_libration_in_transit_rad,
    })
}

fn check_line(c: &Check, of: f64, what: &str) -> String {
    let met = if c.amplitude <= GOAL * of {
        "met"
    } else {
        "missed"
    };
    format!(
        "  simulated: residual libration {:.4e} rad after the last arrival = {:.3} % of {what} (goal ≤ {} %: {met}; Eq. 4.23 from α, α' there: {:.4e} rad), max |α| in transit {:.4e} rad\n",
        c.amplitude,
        100.0 * c.amplitude / of,
        100.0 * GOAL,
        c.eq4_23,
        c.max_in_transit
    )
}

impl PlanOutput {
    /// Refuses a --write path that cannot be written (or is the scenario read) before the
    /// plan is computed (exit 2).
    fn check(&self) -> Result<(), Failure> {
        match &self.write {
            Some(path) => super::check_output_file("--write", path),
            None => Ok(()),
        }
    }
}

/// Writes the plan (validated: loaded back and built) if asked, and prints its text.
fn finish_plan(mut text: String, scenario: &Scenario, output: &PlanOutput) -> Result<(), Failure> {
    validated(scenario)?;
    if let Some(path) = &output.write {
        let header = "# Written by `space-elevator plan`; run it with `space-elevator run`.\n";
        super::write_output(path, format!("{header}{}", scenario.to_toml()).as_bytes())?;
        text.push_str(&format!("  wrote {}\n", path.display()));
    }
    emit(&text)
}

/// The cancellation plan of §4.3.2 as a scenario: release at α = +α_res, α' = 0 and one
/// climber at constant speed (as Eqs. 4.30–4.34 assume).
fn cancel_scenario(
    base: &Scenario,
    alpha_res: f64,
    (from, to, n): (f64, f64, u32),
    speed_km_h: f64,
    mass: f64,
    l: f64,
) -> Scenario {
    let mut s = base.clone();
    let transit_s = (to - from).abs() * l / (speed_km_h / 3.6);
    s.initial.alpha_rad = alpha_res;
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
        "Plan (§4.3.2): cancel α_res = {alpha_res} rad with one climber {from} → {to}, n = {n}"
    ));
    s
}

/// Eqs. (4.32), (4.34) with the libration frequency `w`: cruise speed (km/h) and mass (kg).
fn cancel_closed_form(
    model: &RigidModel,
    w: f64,
    alpha_res: f64,
    from: f64,
    to: f64,
    n: u32,
) -> (f64, f64) {
    use std::f64::consts::PI;
    let dist = to - from;
    let speed = w * dist.abs() / (2.0 * PI * n as f64);
    let inertia = model.counterweight_mass_kg() + model.rho_m * model.l0 * model.i_hat[2];
    let mass = PI * inertia * w * n as f64 * alpha_res / (dist * dist);
    (speed * model.l0 * model.omega * 3.6, mass)
}

/// Newton's method (a difference Jacobian, then Broyden's updates) on the simulated residual
/// vector r(x) = 0 in x = (speed km/h, mass kg), from x0 with r0; every trial is a scenario
/// `make(x)` run through its model. Returns the best (x, check) and the runs made.
fn correct_cancel(
    make: &dyn Fn([f64; 2]) -> Scenario,
    x0: [f64; 2],
    c0: Check,
    goal: f64,
    mass_limit: f64,
) -> Result<([f64; 2], Check, usize), Failure> {
    let mut runs = 0;
    let (mut x, mut c) = (x0, c0);
    let mut best = (x0, c0);
    // Difference Jacobian: columns dr/dspeed, dr/dmass.
    let h = [1e-3 * x[0], 1e-2 * x[1]];
    let mut j = [[0.0; 2]; 2];
    for k in 0..2 {
        let mut xp = x;
        xp[k] += h[k];
        let cp = check(&make(xp))?;
        runs += 1;
        for i in 0..2 {
            j[i][k] = (cp.vector[i] - c.vector[i]) / h[k];
        }
    }
    while runs < MAX_CORRECTION_RUNS && best.1.amplitude > goal {
        let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        if !(det.is_finite() && det != 0.0) {
            break;
        }
        let r = c.vector;
        let dx = [
            -(j[1][1] * r[0] - j[0][1] * r[1]) / det,
            -(-j[1][0] * r[0] + j[0][0] * r[1]) / det,
        ];
        let mut xn = [x[0] + dx[0], x[1] + dx[1]];
        // Stay positive and within a factor of two of the closed form.
        for k in 0..2 {
            xn[k] = xn[k].clamp(0.5 * x0[k], 2.0 * x0[k]);
        }
        if xn[1] > mass_limit {
            xn[1] = mass_limit;
        }
        let step = [xn[0] - x[0], xn[1] - x[1]];
        if step[0].abs() < 1e-12 * x[0] && step[1].abs() < 1e-12 * x[1] {
            break;
        }
        let cn = check(&make(xn))?;
        runs += 1;
        // Broyden: J += (Δr − J Δx) Δxᵀ / |Δx|², Δx in units relative to x0.
        let dr = [cn.vector[0] - c.vector[0], cn.vector[1] - c.vector[1]];
        let s = [step[0] / x0[0], step[1] / x0[1]];
        let s2 = s[0] * s[0] + s[1] * s[1];
        if s2 > 0.0 {
            for i in 0..2 {
                let jdx = j[i][0] * step[0] + j[i][1] * step[1];
                for k in 0..2 {
                    j[i][k] += (dr[i] - jdx) * s[k] / x0[k] / s2;
                }
            }
        }
        x = xn;
        c = cn;
        if c.amplitude < best.1.amplitude {
            best = (x, c);
        }
    }
    Ok((best.0, best.1, runs))
}

/// Smallest libration amplitude `plan cancel` takes (rad).
const MIN_CANCEL_AMPLITUDE_RAD: f64 = 1e-9;

/// The flags of `plan cancel` in their ranges (exit 2 naming the flag otherwise).
fn check_cancel_flags(alpha_res_rad: f64, from: f64, to: f64, n: u32) -> Result<(), Failure> {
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
    // One range, in one message: [1e-9, max] (a smaller amplitude needs a climber of less
    // than a gram: 1e-320 rad gave m_e = 0.00 kg).
    if !(MIN_CANCEL_AMPLITUDE_RAD..=MAX_LIBRATION_AMPLITUDE_RAD).contains(&alpha_res_rad) {
        return Err(Failure::input(anyhow::anyhow!(
            "--alpha-res-rad must be in [{}, {}] (rad, a libration amplitude to cancel: \
             Eqs. 4.32–4.34 are small-angle), found {}",
            check::show(MIN_CANCEL_AMPLITUDE_RAD),
            check::show(MAX_LIBRATION_AMPLITUDE_RAD),
            check::show(alpha_res_rad)
        )));
    }
    Ok(())
}

fn plan_cancel(
    scenario: ScenarioArgs,
    alpha_res_rad: f64,
    (from, to, n): (f64, f64, u32),
    output: PlanOutput,
) -> Result<(), Failure> {
    let s = scenario.load(Vec::new())?;
    output.check()?;
    check_cancel_flags(alpha_res_rad, from, to, n)?;
    let rigid = bare_model(&s)?;
    let l = rigid.l0;
    let legs = (from, to, n);
    let limit = rigid
        .ribbon
        .max_climber_mass_kg(s.operations.max_stress_increase_fraction);
    let over = |mass: f64, n: u32| {
        format!(
            "m_e = {mass:.2} kg is above m_e,max = {limit:.1} kg (Eq. 2.29): m_e ∝ n α_res/(to − from)², so {}",
            if n > 1 {
                "a smaller n (n = 1 is the lightest) or a longer climb lowers it"
            } else {
                "a longer climb lowers it (n = 1 is already the lightest)"
            }
        )
    };
    // The model's own frequency with the climber parked at `to` (mass and speed do not move
    // it): Eqs. (4.32), (4.34) with W of Eq. (4.16) place the climber, then with it.
    let (speed0, mass0) = cancel_closed_form(
        &rigid,
        rigid.libration_frequency(),
        alpha_res_rad,
        from,
        to,
        n,
    );
    let refuse = |mass: f64| {
        Failure::input(anyhow::anyhow!(
            "{}; the scenario does not accept an overstress (run.accept_overstress = false): set it to true to plan and run it anyway",
            over(mass, n)
        ))
    };
    if mass0 > limit && !s.run.accept_overstress {
        return Err(refuse(mass0));
    }
    let first = validated(&cancel_scenario(&s, alpha_res_rad, legs, speed0, mass0, l))?;
    let (w, source) = own_frequency(&first)?;
    let (speed_km_h, mass) = cancel_closed_form(&rigid, w, alpha_res_rad, from, to, n);
    if mass > limit && !s.run.accept_overstress {
        return Err(refuse(mass));
    }
    let transit_days = |v_km_h: f64| (to - from).abs() * l / (v_km_h / 3.6) / DAY_S;
    let mut text = format!(
        "Cancel α_res = {alpha_res_rad:e} rad with one climber from {from} to {to} (n = {n}):\n  \
         libration frequency ω = {w:.5} per Ω ({:.3} days): {source}\n  \
         cruise speed V_c = {:.6} (Eq. 4.32) = {speed_km_h:.2} km/h\n  \
         climber mass m_e = {mass:.2} kg (Eq. 4.34){}\n  \
         transit {:.3} days = {n} libration period(s)\n  \
         release when α = +α_res (maximum eastward displacement), α' = 0\n",
        2.0 * std::f64::consts::PI / w / rigid.omega / DAY_S,
        speed_km_h / 3.6 / (l * rigid.omega),
        if mass > limit {
            format!(
                ", {}; the input's run.accept_overstress = true is carried into the plan",
                over(mass, n).replacen(&format!("m_e = {mass:.2} kg is "), "", 1)
            )
        } else {
            String::new()
        },
        transit_days(speed_km_h)
    );
    let make = |x: [f64; 2]| cancel_scenario(&s, alpha_res_rad, legs, x[0], x[1], l);
    let mut plan = validated(&make([speed_km_h, mass]))?;
    let c = check(&plan)?;
    text.push_str(&check_line(&c, alpha_res_rad, "α_res"));
    if c.amplitude > GOAL * alpha_res_rad {
        let limit_here = if s.run.accept_overstress {
            f64::INFINITY
        } else {
            limit
        };
        let (x, cc, runs) = correct_cancel(
            &make,
            [speed_km_h, mass],
            c,
            GOAL * alpha_res_rad,
            limit_here,
        )?;
        text.push_str(&format!(
            "  corrected on the model's own simulation (Newton/Broyden steps on the simulated residual in speed and mass, {runs} runs): \
             V_c = {:.2} km/h ({:+.3} %), m_e = {:.2} kg ({:+.3} %), transit {:.3} days\n",
            x[0],
            100.0 * (x[0] / speed_km_h - 1.0),
            x[1],
            100.0 * (x[1] / mass - 1.0),
            transit_days(x[0])
        ));
        text.push_str(&check_line(&cc, alpha_res_rad, "α_res"));
        plan = validated(&make(x))?;
    }
    finish_plan(text, &plan, &output)
}

/// The phasing plan of §4.3.3 as a scenario: copies of `template` departing at `starts` (τ).
fn phase_scenario(
    base: &Scenario,
    template: &ClimberSpec,
    starts: &[f64],
    omega: f64,
    p: usize,
    n: u32,
) -> Scenario {
    let mut s = base.clone();
    s.climbers = starts
        .iter()
        .map(|tau| {
            let mut c = template.clone();
            c.start_s = template.start_s + tau / omega;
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
    if let Some(d) = s.run.duration_s.as_mut() {
        *d += starts.last().copied().unwrap_or(0.0) / omega;
    }
    s.description = Some(format!(
        "Plan (§4.3.3): {p} climbers phased by Eq. (4.36), n = {n}"
    ));
    s
}

fn plan_phase(
    scenario: ScenarioArgs,
    climbers: usize,
    n: u32,
    output: PlanOutput,
) -> Result<(), Failure> {
    let s = scenario.load(Vec::new())?;
    output.check()?;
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
    let omega = s.earth.rotation_rate_rad_s;
    // One climber alone: the model's own frequency with it parked (Eq. 4.36's W), and the
    // residual the phasing is to cancel.
    let single = validated(&phase_scenario(&s, &template, &[0.0], omega, 1, n))?;
    let (w, source) = own_frequency(&single)?;
    let alone = check(&single)?;
    let starts = phasing(w, climbers, n);
    let spacing = starts.get(1).copied().unwrap_or(0.0);
    let make = |d: f64| {
        let st: Vec<f64> = (0..climbers).map(|i| i as f64 * d).collect();
        phase_scenario(&s, &template, &st, omega, climbers, n)
    };
    let mut text = format!(
        "Phase {climbers} climbers (Eq. 4.36, n = {n}): W = {w:.5}, departures every {:.4} days = (pn+1)/(pW) × 2π/Ω\n  \
         libration frequency W = {w:.5} per Ω: {source}\n  \
         one climber alone leaves {:.4e} rad after its arrival\n",
        spacing / omega / DAY_S,
        alone.amplitude
    );
    for (i, t) in starts.iter().enumerate() {
        text.push_str(&format!(
            "  climber {i}: departs at {:.1} s ({:.4} days)\n",
            t / omega,
            t / omega / DAY_S
        ));
    }
    let mut plan = validated(&make(spacing))?;
    let c = check(&plan)?;
    text.push_str(&check_line(&c, alone.amplitude, "one climber's residual"));
    if climbers > 1 && c.amplitude > GOAL * alone.amplitude {
        // Gauss–Newton on |r(Δ)|² in the departure spacing Δ (one parameter: the least
        // residual, not a zero, in general), a difference derivative, then secant updates.
        let (mut d, mut cd) = (spacing, c);
        let mut best = (d, cd);
        let h = 1e-3 * spacing;
        let cp = check(&make(d + h))?;
        let mut runs = 1;
        let mut g = [
            (cp.vector[0] - cd.vector[0]) / h,
            (cp.vector[1] - cd.vector[1]) / h,
        ];
        while runs < MAX_CORRECTION_RUNS && best.1.amplitude > GOAL * alone.amplitude {
            let gg = g[0] * g[0] + g[1] * g[1];
            if gg.is_nan() || gg <= 0.0 {
                break;
            }
            let step = -(g[0] * cd.vector[0] + g[1] * cd.vector[1]) / gg;
            let dn = (d + step).clamp(0.5 * spacing, 2.0 * spacing);
            if (dn - d).abs() < 1e-12 * spacing {
                break;
            }
            let cn = check(&make(dn))?;
            runs += 1;
            g = [
                (cn.vector[0] - cd.vector[0]) / (dn - d),
                (cn.vector[1] - cd.vector[1]) / (dn - d),
            ];
            d = dn;
            cd = cn;
            if cd.amplitude < best.1.amplitude {
                best = (d, cd);
            }
        }
        text.push_str(&format!(
            "  corrected on the model's own simulation (Gauss–Newton steps on the simulated residual in the departure spacing, {runs} runs): \
             departures every {:.4} days ({:+.3} %)\n",
            best.0 / omega / DAY_S,
            100.0 * (best.0 / spacing - 1.0)
        ));
        text.push_str(&check_line(
            &best.1,
            alone.amplitude,
            "one climber's residual",
        ));
        plan = validated(&make(best.0))?;
    }
    finish_plan(text, &plan, &output)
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
        } => plan_cancel(scenario, alpha_res_rad, (from, to, n), output),
        PlanKind::Phase {
            scenario,
            climbers,
            n,
            output,
        } => plan_phase(scenario, climbers, n, output),
    }
}
