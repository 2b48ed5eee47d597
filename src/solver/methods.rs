//! Integrator names and their policy as one table: a row per name (the name scenarios and
//! flags spell, the SUNDIALS integrator that runs it, the solver [`Method`], whether it is
//! explicit, what it needs of a model). [`MethodName`]'s `all`, `name`, `integrator`, `parse`,
//! `list`, `fits`, `needs`, `method` and `is_explicit` are read off the table; a new
//! integrator is a row here and its binding in src/native/sundials/.

use super::{DirkTable, ErkTable, ImexTable, Method};
use serde::{Deserialize, Serialize};
use std::sync::OnceLock;

/// Integrator names accepted in scenarios (`run.method`) and on the command line (`--method`,
/// `bench --methods`): `auto`, `bdf`, `adams`, `erk-dp`, `erk-default`, every ARKODE DIRK
/// table by ARKODE's own name (e.g. `ARKODE_ESDIRK547L2SA2_7_4_5`) and the three IMEX pairs
/// (`ARKODE_ARK324L2SA_4_2_3`, `ARKODE_ARK436L2SA_6_3_4`, `ARKODE_ARK548L2SA_8_4_5`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(try_from = "String", into = "String")]
pub enum MethodName {
    /// Chosen per model, size and tolerance from the measured work–precision
    /// ([`MethodName::resolve`], docs/benchmarks.md).
    #[default]
    Auto,
    /// CVODE BDF.
    Bdf,
    /// CVODE Adams–Moulton.
    Adams,
    /// SUNDIALS IDA (variable-order BDF) on the model's residual form F(τ, y, y') = 0
    /// (needs one: the elastic model).
    Ida,
    /// ARKODE ERK, Dormand–Prince 5(4) (MATLAB's ode45).
    ErkDp,
    /// ARKODE ERK, its default table.
    ErkDefault,
    /// ARKODE ARKStep, a diagonally implicit table.
    Dirk(DirkTable),
    /// ARKODE ARKStep, an IMEX pair (needs the model's explicit/implicit split).
    Imex(ImexTable),
}

/// What a method needs of a model beyond its right-hand side.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Needs {
    /// Nothing: it fits every model.
    Nothing,
    /// The model's explicit/implicit split (IMEX).
    Split,
    /// The model's residual form F(τ, y, y') = 0 (IDA).
    ResidualForm,
}

/// One row of the table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MethodRow {
    pub method: MethodName,
    /// The name as scenarios and flags spell it.
    pub name: &'static str,
    /// The SUNDIALS integrator (and its mode) that runs it, for summaries.
    pub integrator: &'static str,
    /// The solver's method (`auto` as BDF; IDA as BDF, whose ODE options its run takes).
    pub solver: Method,
    /// Explicit (ERK)?
    pub explicit: bool,
    /// What it needs of a model.
    pub needs: Needs,
    /// Why a model without it refuses the method, for the refusal's message.
    pub needs_text: &'static str,
}

const FITS_ALL: &str = "fits every model";

const fn row(
    method: MethodName,
    name: &'static str,
    integrator: &'static str,
    solver: Method,
    explicit: bool,
) -> MethodRow {
    MethodRow {
        method,
        name,
        integrator,
        solver,
        explicit,
        needs: Needs::Nothing,
        needs_text: FITS_ALL,
    }
}

/// ARKODE's names of the IMEX pairs as the method names spell them.
fn imex_name(t: ImexTable) -> &'static str {
    match t {
        ImexTable::Ark324 => "ARKODE_ARK324L2SA_4_2_3",
        ImexTable::Ark436 => "ARKODE_ARK436L2SA_6_3_4",
        ImexTable::Ark548 => "ARKODE_ARK548L2SA_8_4_5",
    }
}

/// The table, in the order the names are listed.
pub fn table() -> &'static [MethodRow] {
    static TABLE: OnceLock<Vec<MethodRow>> = OnceLock::new();
    TABLE.get_or_init(|| {
        use MethodName as M;
        let mut v = vec![
            row(M::Auto, "auto", "chosen per run", Method::Bdf, false),
            row(M::Bdf, "bdf", "CVODE BDF", Method::Bdf, false),
            row(M::Adams, "adams", "CVODE Adams", Method::Adams, false),
            MethodRow {
                needs: Needs::ResidualForm,
                needs_text: "is IDA and needs the model's residual form F(τ, y, y') = 0",
                ..row(M::Ida, "ida", "IDA", Method::Bdf, false)
            },
            row(
                M::ErkDp,
                "erk-dp",
                "ARKODE ERKStep",
                Method::Erk(ErkTable::DormandPrince),
                true,
            ),
            row(
                M::ErkDefault,
                "erk-default",
                "ARKODE ERKStep",
                Method::Erk(ErkTable::ArkodeDefault),
                true,
            ),
        ];
        v.extend(DirkTable::ALL.iter().map(|&t| {
            row(
                M::Dirk(t),
                t.name(),
                "ARKODE ARKStep, implicit",
                Method::Dirk(t),
                false,
            )
        }));
        v.extend(ImexTable::ALL.iter().map(|&t| MethodRow {
            needs: Needs::Split,
            needs_text: "is an IMEX method and needs the model's explicit/implicit split",
            ..row(
                M::Imex(t),
                imex_name(t),
                "ARKODE ARKStep, IMEX",
                Method::Imex(t),
                false,
            )
        }));
        v
    })
}

impl MethodName {
    /// The method's row of the table.
    pub fn row(self) -> &'static MethodRow {
        table()
            .iter()
            .find(|r| r.method == self)
            .expect("every MethodName has a row in the table")
    }

    /// Every name, in the order they are listed.
    pub fn all() -> Vec<MethodName> {
        table().iter().map(|r| r.method).collect()
    }

    /// The name as scenarios and flags spell it.
    pub fn name(self) -> &'static str {
        self.row().name
    }

    /// The SUNDIALS integrator (and its mode) that runs the method, for summaries.
    pub fn integrator(self) -> &'static str {
        self.row().integrator
    }

    pub fn parse(name: &str) -> Option<Self> {
        table().iter().find(|r| r.name == name).map(|r| r.method)
    }

    /// The accepted names, for error messages: the single names, then the DIRK tables and
    /// the IMEX pairs as groups.
    pub fn list() -> String {
        let group = |r: &MethodRow| -> u8 {
            match r.method {
                MethodName::Dirk(_) => 1,
                MethodName::Imex(_) => 2,
                _ => 0,
            }
        };
        let join = |g: u8| {
            table()
                .iter()
                .filter(|r| group(r) == g)
                .map(|r| r.name)
                .collect::<Vec<_>>()
                .join(", ")
        };
        format!(
            "{}, one of ARKODE's DIRK tables ({}) or IMEX pairs ({})",
            join(0),
            join(1),
            join(2)
        )
    }

    /// Whether the method fits a model: IMEX needs an explicit/implicit split, IDA a
    /// residual form.
    pub fn fits(self, has_split: bool, has_residual_form: bool) -> bool {
        match self.row().needs {
            Needs::Split => has_split,
            Needs::ResidualForm => has_residual_form,
            Needs::Nothing => true,
        }
    }

    /// What a method that does not fit a model needs, for the refusal's message.
    pub fn needs(self) -> &'static str {
        self.row().needs_text
    }

    /// `auto`'s choice for a model with (or without) a split, `dim` states, the run's rtol
    /// and its BDF-only settings (max_order, stability-limit detection keep BDF). The rule and
    /// its measurements are in docs/benchmarks.md ("`auto`: the rule"): BDF for the rigid
    /// model, small elastic models and rtol below 1e-7; the L-stable ESDIRK 4(3)
    /// ARKODE_ESDIRK436L2SA_6_3_4 for the stiff elastic ribbons (≥ 40 states) from rtol 1e-7.
    /// It steps over the axial modes BDF follows: the undamped Fig. 5.5 transit at rtol 1e-6
    /// takes 773 steps against BDF's 38,558 at N = 5, M = 50 and 1,633 against 204,732 at
    /// N = 20, the same amplitude after arrival to 1e-4. Over the 3-day window (E × 1, × 100,
    /// × 1000) at rtol 1e-4 and 1e-6 it is within 1.0–1.7× of the fastest method at least as
    /// accurate in α and the modal coordinates, where the ESDIRK 5(4) and BDF were 1.0–7.6×.
    pub fn resolve(self, has_split: bool, dim: usize, rtol: f64, bdf_settings: bool) -> Self {
        if self != Self::Auto {
            return self;
        }
        if bdf_settings || !has_split || dim < 40 || rtol < ELASTIC_ESDIRK_RTOL {
            Self::Bdf
        } else {
            Self::Dirk(DirkTable::Esdirk436L2sa634)
        }
    }

    /// The solver's method (`auto` as BDF: resolve it against the model first). IDA is no
    /// ODE method: its run goes to `solve_dae` ([`crate::run`]), with the ODE options of
    /// CVODE's BDF (IDA is a BDF code: the same tolerances, orders and step limits).
    pub fn method(self) -> Method {
        self.row().solver
    }

    /// Whether the method is explicit (ERK).
    pub fn is_explicit(self) -> bool {
        self.row().explicit
    }
}

/// The rtol from which `auto` takes the ESDIRK 4(3) on the stiff elastic ribbons.
pub const ELASTIC_ESDIRK_RTOL: f64 = 1e-7;

impl std::str::FromStr for MethodName {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::parse(s).ok_or_else(|| format!("unknown method {s:?}; expected {}", Self::list()))
    }
}

impl TryFrom<String> for MethodName {
    type Error = String;
    fn try_from(s: String) -> Result<Self, String> {
        s.parse()
    }
}

impl From<MethodName> for String {
    fn from(m: MethodName) -> String {
        m.name().to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_name_parses_back_to_its_method_and_rows_are_unique() {
        let all = MethodName::all();
        assert_eq!(all.len(), 6 + DirkTable::ALL.len() + ImexTable::ALL.len());
        for m in &all {
            assert_eq!(MethodName::parse(m.name()), Some(*m));
        }
        let mut names: Vec<_> = all.iter().map(|m| m.name()).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), all.len());
    }

    #[test]
    fn the_list_names_the_single_methods_then_the_groups() {
        let list = MethodName::list();
        assert!(list.starts_with(
            "auto, bdf, adams, ida, erk-dp, erk-default, one of ARKODE's DIRK tables ("
        ));
        assert!(list.ends_with(
            ") or IMEX pairs (ARKODE_ARK324L2SA_4_2_3, ARKODE_ARK436L2SA_6_3_4, ARKODE_ARK548L2SA_8_4_5)"
        ));
    }
}
