//! The root functions a run adds to its model's: releases, the model's state events, the
//! extrema of α and of the model's own quantities, and the bounds of its range of validity.

use super::*;

/// State-triggered release events, found by rootfinding.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RootSpec {
    /// α = 0: the ribbon is vertical.
    Vertical,
    /// The climber reaches an altitude (m).
    Altitude { climber: usize, altitude_m: f64 },
}

/// Root-function index → release index (state-triggered releases, in scenario order).
pub(super) fn release_roots(releases: &[ReleaseSpec]) -> Vec<(usize, RootSpec)> {
    releases
        .iter()
        .enumerate()
        .filter_map(|(i, r)| match r.trigger {
            ReleaseTrigger::Vertical => Some((i, RootSpec::Vertical)),
            ReleaseTrigger::Altitude => Some((
                i,
                RootSpec::Altitude {
                    climber: r.climber,
                    altitude_m: r.altitude_m.unwrap_or(0.0),
                },
            )),
            ReleaseTrigger::Time => None,
        })
        .collect()
}

/// A model with the root functions of its releases, then the model's own (state events),
/// then the libration rate α' (its roots are the extrema of α, found on the integrator's
/// solution: [`Extrema`](crate::model::Extrema)): the system the integrators see, in its ODE form and (where the
/// model has one) its residual form. The model's root count is read once, here.
pub(super) struct WithRoots<'a> {
    pub(super) model: &'a mut dyn Model,
    /// Parameters in place of the model's own (models rebuilt from the scenario:
    /// [`super::rebuilt::Rebuilt`]).
    pub(super) parameters: Option<&'a mut dyn crate::solver::Parameters>,
    pub(super) roots: Vec<RootSpec>,
    /// Number of the model's own root functions, read when the run started.
    pub(super) events: usize,
    /// Number of the model's quantities whose extrema are root functions ([`Extrema`](crate::model::Extrema)).
    pub(super) extrema: usize,
    /// Number of the bounds of the model's range of validity ([`Model::validity_margins`]),
    /// read when the run started: stopping roots, last.
    pub(super) validity: usize,
    pub(super) radius_m: f64,
    /// The structure of the model's residual form's iteration matrix.
    pub(super) dae_structure: JacobianStructure,
}

/// Number of root functions a run adds after the model's own for the libration: α', whose
/// roots are the extrema of α (the model's [`Extrema`](crate::model::Extrema) rates follow it).
pub(super) const EXTREMUM_ROOTS: usize = 1;

impl<'a> WithRoots<'a> {
    pub(super) fn new(model: &'a mut dyn Model, roots: Vec<RootSpec>) -> Self {
        let dae_structure = model
            .residual_form()
            .map_or(JacobianStructure::Dense, |d| d.jacobian_structure());
        Self {
            radius_m: model.earth().radius_m,
            events: model.event_roots().map_or(0, |e| e.event_root_count()),
            extrema: model.extrema().map_or(0, |e| e.extremum_keys().len()),
            validity: model.validity_count(),
            model,
            parameters: None,
            roots,
            dae_structure,
        }
    }

    /// The model's residual form (IDA only runs models that have one: [`check_method_fits`]).
    pub(super) fn dae(&mut self) -> Result<&mut dyn DaeSystem, ModelError> {
        let name = self.model.name();
        self.model.residual_form().ok_or_else(|| {
            ModelError::fatal(format!("the {name} model has no residual form for IDA"))
        })
    }

    pub(super) fn count(&self) -> usize {
        self.roots.len() + self.events + EXTREMUM_ROOTS + self.extrema + self.validity
    }

    /// The root layout: releases, the model's state events, then the extremum roots.
    pub(super) fn layout(&self) -> RootLayout {
        RootLayout {
            releases: self.roots.len(),
            events: self.events,
            extrema: self.extrema,
            validity: self.validity,
        }
    }

    /// The release roots, then the model's own (state events; they never stop an IDA run:
    /// [`Roots::root_stops`] is the ODE form's), then α'; the same for both forms.
    pub(super) fn values(&mut self, tau: f64, y: &[f64], g: &mut [f64]) -> Result<(), ModelError> {
        for (k, r) in self.roots.iter().enumerate() {
            g[k] = match *r {
                RootSpec::Vertical => self.model.libration(y)[0],
                RootSpec::Altitude {
                    climber,
                    altitude_m,
                } => {
                    let p = self.model.payload_state(climber, tau, y).position_m;
                    // km, so that the root function is of order one.
                    // The distance from Earth's centre is rounded to about 1 nm (an ulp of
                    // 6,400 km): a slow climber (low in its first ramp) stays at exactly the
                    // root's altitude for a while, a zero that `floor_roots` below moves off.
                    ((p[0] * p[0] + p[1] * p[1]).sqrt() - self.radius_m - altitude_m) / 1e3
                }
            };
        }
        let (nr, ne) = (self.roots.len(), self.events);
        if ne > 0 {
            let name = self.model.name();
            let events = self.model.event_roots().ok_or_else(|| {
                ModelError::fatal(format!(
                    "the {name} model no longer has the {ne} state-event root functions it had \
                     when the run started"
                ))
            })?;
            let now = events.event_root_count();
            if now != ne {
                return Err(ModelError::fatal(format!(
                    "the {name} model's event_root_count() is {now}, but it was {ne} when the \
                     run started (sizes must not change during a run)"
                )));
            }
            events.event_root_values(tau, y, &mut g[nr..nr + ne])?;
        }
        g[nr + ne] = self.model.libration(y)[1];
        let (nx, first) = (self.extrema, nr + ne + EXTREMUM_ROOTS);
        if nx > 0 {
            let name = self.model.name();
            let extrema = self.model.extrema().ok_or_else(|| {
                ModelError::fatal(format!(
                    "the {name} model no longer has the extrema it had when the run started"
                ))
            })?;
            let now = extrema.extremum_keys().len();
            if now != nx {
                return Err(ModelError::fatal(format!(
                    "the {name} model has {now} extremum quantities, but it had {nx} when the \
                     run started"
                )));
            }
            extrema.extremum_rates(tau, y, &mut g[first..first + nx]);
        }
        let (nv, first) = (self.validity, first + nx);
        if nv > 0 {
            let now = self.model.validity_count();
            if now != nv {
                return Err(ModelError::fatal(format!(
                    "the {} model's validity_count() is {now}, but it was {nv} when the run \
                     started (sizes must not change during a run)",
                    self.model.name()
                )));
            }
            self.model.validity_margins(y, &mut g[first..first + nv]);
        }
        floor_roots(tau, g)
    }
}

/// No root function is ever exactly zero, nor smaller in magnitude than [`ROOT_FLOOR`]: a value
/// below it counts as ±`ROOT_FLOOR` (an exact zero as +), and a NaN is an error. A run's root
/// functions rest on zero in several ways — α' and every rate of a ribbon that starts at rest,
/// a slack element's stress rate, the altitude of a slow climber rounded to an ulp of Earth's
/// radius — and SUNDIALS's check after a root treats a zero at the root's time specially: a
/// zero there and at a nearby time fails the run ("Root found at and very near t"), and a zero
/// there with another function zero at the nearby time reports a root at the same time again,
/// forever (the undamped 20-element ribbon under an ESDIRK at rtol 1e-8 returned 360,000
/// roots at t = 0 and grew to 16 GB). SUNDIALS 6.4 also tests a sign change by the product of
/// two values (its issue 57), which underflows to zero for tiny values (1e-308 × 1e-20): a
/// change seen in one test and not the next returned roots with no function named, again at
/// one time. With the floor, no product of two values underflows (1e-300 at least) and a root
/// is where a function first changes sign, which is what every root of a run means. The floor
/// keeps every sign, so it moves no root (the search brackets a sign change to SUNDIALS's time
/// tolerance, whatever the values). A NaN would keep that search from ever ending (SUNDIALS's
/// issue 258).
fn floor_roots(tau: f64, g: &mut [f64]) -> Result<(), ModelError> {
    for (k, v) in g.iter_mut().enumerate() {
        if v.is_nan() {
            return Err(ModelError::fatal(format!(
                "root function {k} is not a number at τ = {}",
                crate::check::show(tau)
            )));
        }
        if v.abs() < ROOT_FLOOR {
            *v = if *v < 0.0 { -ROOT_FLOOR } else { ROOT_FLOOR };
        }
    }
    Ok(())
}

/// The smallest magnitude of a run's root function: see [`floor_roots`].
const ROOT_FLOOR: f64 = 1e-150;

/// Where each kind of root function sits among a run's root functions.
#[derive(Debug, Clone, Copy)]
pub(super) struct RootLayout {
    pub(super) releases: usize,
    pub(super) events: usize,
    pub(super) extrema: usize,
    pub(super) validity: usize,
}

impl RootLayout {
    /// Index of the first validity root (they are last).
    pub(super) fn first_validity(&self) -> usize {
        self.releases + self.events + EXTREMUM_ROOTS + self.extrema
    }
}

/// The extrema a run's rootfinding found: (τ, α) at every root of α', and the largest
/// magnitude of each of the model's [`Extrema`](crate::model::Extrema) quantities (over its roots, the output rows
/// and the scheduled events), by summary key.
#[derive(Debug, Clone, Default)]
pub struct Peaks {
    pub alpha: Vec<(f64, f64)>,
    pub maxima: Vec<(&'static str, f64)>,
}

/// The extrema of a segmented run ([`Peaks`]), and the root events that only found extrema
/// removed from `seg.events` (the releases and state events stay, as before).
pub(super) fn peaks(model: &mut dyn Model, seg: &mut Segmented, layout: RootLayout) -> Peaks {
    let first = layout.releases + layout.events;
    let mut out = Peaks::default();
    for ev in &seg.events {
        if ev.fired.get(first).is_some_and(|f| *f != 0) {
            out.alpha.push((ev.t, model.libration(&ev.y)[0]));
        }
    }
    if let Some(extrema) = model.extrema().filter(|_| layout.extrema > 0) {
        let keys = extrema.extremum_keys();
        // A `min_…` key keeps the least value, every other the largest magnitude.
        let least = |k: &str| k.starts_with("min_");
        let mut max: Vec<f64> = keys
            .iter()
            .map(|k| if least(k) { f64::INFINITY } else { 0.0 })
            .collect();
        let mut q = vec![0.0; keys.len()];
        let states = seg.states.iter().map(|(t, y)| (*t, y));
        let marks = seg.marks.iter().map(|(_, t, y)| (*t, y));
        let roots = seg
            .events
            .iter()
            .filter(|e| e.fired[first + EXTREMUM_ROOTS..].iter().any(|f| *f != 0))
            .map(|e| (e.t, &e.y));
        for (tau, y) in states.chain(marks).chain(roots) {
            extrema.extremum_values(tau, y, &mut q);
            for ((m, v), k) in max.iter_mut().zip(&q).zip(keys) {
                *m = if least(k) { m.min(*v) } else { m.max(v.abs()) };
            }
        }
        extrema.record_maxima(&max);
        out.maxima = keys.iter().copied().zip(max).collect();
    }
    seg.events
        .retain(|e| e.fired.iter().take(first).any(|f| *f != 0));
    out
}

/// max |α| over the instants τ for which `keep(τ)` holds: at the extrema of α that the
/// rootfinding found on the solution (`peaks`), at every output row (the run's ends among
/// them) and at every scheduled event, so that it does not depend on the output interval.
/// None where no instant is kept.
pub(super) fn max_abs_alpha(
    model: &dyn Model,
    seg: &Segmented,
    peaks: &[(f64, f64)],
    keep: impl Fn(f64) -> bool,
) -> Option<f64> {
    let rows = seg.states.iter().map(|(t, y)| (*t, model.libration(y)[0]));
    let marks = seg
        .marks
        .iter()
        .map(|(_, t, y)| (*t, model.libration(y)[0]));
    rows.chain(marks)
        .chain(peaks.iter().copied())
        .filter(|(t, _)| keep(*t))
        .map(|(_, a)| a.abs())
        .reduce(f64::max)
}

impl DaeSystem for WithRoots<'_> {
    fn dim(&self) -> usize {
        self.model.dim()
    }
    fn residual(&mut self, t: f64, y: &[f64], yp: &[f64], r: &mut [f64]) -> Result<(), ModelError> {
        self.dae()?.residual(t, y, yp, r)
    }
    fn analytic_jacobian(&mut self) -> Option<&mut dyn DaeJacobian> {
        self.model
            .residual_form()
            .and_then(|d| d.analytic_jacobian())
    }
    fn jacobian_structure(&self) -> JacobianStructure {
        self.dae_structure
    }
    fn roots(&mut self) -> Option<&mut dyn DaeRoots> {
        Some(self)
    }
}

impl DaeRoots for WithRoots<'_> {
    fn dae_root_count(&self) -> usize {
        self.count()
    }
    fn dae_root_values(
        &mut self,
        tau: f64,
        y: &[f64],
        _yp: &[f64],
        g: &mut [f64],
    ) -> Result<(), ModelError> {
        self.values(tau, y, g)
    }
}

// Every capability of the model passes through: the wrapper only adds root functions.
impl OdeSystem for WithRoots<'_> {
    fn dim(&self) -> usize {
        self.model.dim()
    }
    fn rhs(&mut self, t: f64, y: &[f64], ydot: &mut [f64]) -> Result<(), ModelError> {
        self.model.rhs(t, y, ydot)
    }
    fn jacobian_structure(&self) -> JacobianStructure {
        self.model.jacobian_structure()
    }
    fn analytic_jacobian(&mut self) -> Option<&mut dyn Jacobian> {
        self.model.analytic_jacobian()
    }
    fn split(&mut self) -> Option<&mut dyn SplitRhs> {
        self.model.split()
    }
    fn newton_solver(&mut self) -> Option<&mut dyn NewtonSolver> {
        self.model.newton_solver()
    }
    fn roots(&mut self) -> Option<&mut dyn Roots> {
        Some(self)
    }
    fn parameters(&mut self) -> Option<&mut dyn crate::solver::Parameters> {
        match &mut self.parameters {
            Some(p) => Some(&mut **p),
            None => self.model.parameters(),
        }
    }
}

impl Roots for WithRoots<'_> {
    fn root_count(&self) -> usize {
        self.count()
    }
    fn root_stops(&mut self, k: usize) -> bool {
        let (nr, ne) = (self.roots.len(), self.events);
        if k >= self.layout().first_validity() {
            // A bound of the range of validity crossed: the run stops there.
            return true;
        }
        (nr..nr + ne).contains(&k)
            && self
                .model
                .event_roots()
                .is_some_and(|e| e.event_root_stops(k - nr))
    }
    fn root_values(&mut self, tau: f64, y: &[f64], g: &mut [f64]) -> Result<(), ModelError> {
        self.values(tau, y, g)
    }
}

#[cfg(test)]
mod tests {
    use super::{floor_roots, ROOT_FLOOR};

    #[test]
    fn root_values_keep_their_sign_above_the_floor_and_a_nan_is_an_error() {
        let mut g = [
            0.0,
            -0.0,
            1e-300,
            -1e-300,
            f64::MIN_POSITIVE,
            1e-20,
            -3.5,
            5e-324,
        ];
        floor_roots(1.0, &mut g).unwrap();
        assert_eq!(
            g,
            [
                ROOT_FLOOR,
                ROOT_FLOOR,
                ROOT_FLOOR,
                -ROOT_FLOOR,
                ROOT_FLOOR,
                1e-20,
                -3.5,
                ROOT_FLOOR
            ]
        );
        // No product of two floored values underflows to zero (SUNDIALS's sign test).
        assert!(g.iter().all(|a| g.iter().all(|b| a * b != 0.0)));
        let e = floor_roots(2.0, &mut [1.0, f64::NAN]).unwrap_err();
        assert!(
            format!("{e}").contains("root function 1 is not a number"),
            "{e}"
        );
    }
}
