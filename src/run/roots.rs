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
                    let g = ((p[0] * p[0] + p[1] * p[1]).sqrt() - self.radius_m - altitude_m) / 1e3;
                    // The distance from Earth's centre is rounded to about 1 nm (an ulp of
                    // 6,400 km): a slow climber (low in its first ramp) stays at exactly the
                    // root's altitude for longer than SUNDIALS's root tolerance, whose check
                    // after the root then fails ("Root found at and very near t"). An exact
                    // zero counts as just above: the root is where the altitude is first
                    // reached (within that rounding) and no value is ever exactly zero.
                    if g == 0.0 {
                        f64::MIN_POSITIVE
                    } else {
                        g
                    }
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
        Ok(())
    }
}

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
