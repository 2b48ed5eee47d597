//! `space-elevator modes`: the modal analysis of the scenario's model, its own report (the
//! elastic ribbon's of thesis §5.5.2–5.5.3, the finite-element ribbon's about its static
//! equilibrium).
use super::design::DesignFlags;
use super::{emit, Failure, ScenarioArgs};
use space_elevator::model::registry::{self, ModesRequest, ReportError};

#[derive(Debug, Clone, Default, clap::Args)]
pub struct ModesArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    #[command(flatten)]
    pub flags: DesignFlags,
    /// N, longitudinal modes (default: the scenario's [elastic] value).
    #[arg(long)]
    pub longitudinal_modes: Option<usize>,
    /// M, lateral modes.
    #[arg(long)]
    pub lateral_modes: Option<usize>,
    /// Longitudinal basis: legendre or monomial.
    #[arg(long, value_enum)]
    pub basis: Option<BasisArg>,
    /// Also the convergence tables (N = 5…40, M = 10…160) and the thesis's Table 5.2 (monomials).
    #[arg(long)]
    pub convergence: bool,
    /// Finite-element model: modes per problem (in plane, with Coriolis, out of plane), 1 to 100
    /// [default 10].
    #[arg(long)]
    pub count: Option<usize>,
    /// Finite-element model: also write the mode shapes as long-format CSV to this file
    /// (problem, mode, node, altitude_m, component, shape).
    #[arg(long, value_name = "FILE")]
    pub shapes_csv: Option<std::path::PathBuf>,
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum BasisArg {
    Legendre,
    Monomial,
}

impl BasisArg {
    /// The scenario's name of the basis (`elastic.basis`).
    fn name(self) -> &'static str {
        match self {
            BasisArg::Legendre => "legendre",
            BasisArg::Monomial => "monomial",
        }
    }
}

/// The scenario's model's own report (its registry entry's `modes_report`).
pub fn run(args: ModesArgs) -> Result<(), Failure> {
    let s = args.scenario.load(args.flags.overrides()?)?;
    if let Some(path) = &args.shapes_csv {
        super::check_output_file("--shapes-csv", path)?;
    }
    let request = ModesRequest {
        longitudinal_modes: args.longitudinal_modes,
        lateral_modes: args.lateral_modes,
        basis: args.basis.map(|b| b.name().to_string()),
        convergence: args.convergence,
        count: args.count,
        shapes_csv: args.shapes_csv.is_some(),
        json: args.json,
    };
    let report = registry::entry(s.model)
        .modes_report(&s, &request, &mut |w| super::note(w))
        .map_err(|e| match e {
            ReportError::Input(e) => Failure::input(anyhow::Error::from_boxed(e)),
            ReportError::Run(e) => Failure::run(anyhow::Error::from_boxed(e)),
        })?;
    if let (Some(path), Some(csv)) = (&args.shapes_csv, &report.shapes_csv) {
        space_elevator::output::write_atomic(path, csv).map_err(|e| {
            let usage = e.kind() == std::io::ErrorKind::InvalidInput;
            let e = anyhow::Error::new(e)
                .context(format!("cannot write --shapes-csv {}", path.display()));
            if usage {
                Failure::input(e)
            } else {
                Failure::run(e)
            }
        })?;
    }
    emit(&report.text)
}
