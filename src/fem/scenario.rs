//! The `[finite_element]` section: mesh, out-of-plane motion and damping of the
//! finite-element ribbon (`model = "finite-element"`), and its range checks.

use crate::check::{self, KeyError};
use crate::scenario::ModelKind;
use serde::{Deserialize, Serialize};

/// Fewest and most elements of a mesh.
pub const MIN_ELEMENTS: usize = 10;
pub const MAX_ELEMENTS: usize = 20_000;
/// Largest ratio of the longest to the shortest element of a graded mesh.
pub const MAX_GRADING_RATIO: f64 = 1000.0;

/// How the elements are spaced along the ribbon.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum MeshKind {
    /// Equal unstretched lengths.
    #[default]
    Uniform,
    /// Refined towards the base and the geosynchronous altitude: element length inversely
    /// proportional to 1 + (ratio − 1) max(e^{−s/w}, e^{−|s − s_G|/w}).
    Graded,
}

/// The finite-element ribbon's settings (scenario table `[finite_element]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FiniteElementParams {
    /// Number of elements, 10 to 20,000.
    pub elements: usize,
    pub mesh: MeshKind,
    /// Graded mesh: longest over shortest element, in [1, 1000].
    pub grading_ratio: f64,
    /// Graded mesh: e-folding length w of the refinement at the base and at GEO (m along the
    /// unstretched ribbon), in (0, L].
    pub refinement_length_m: f64,
    /// Nodes move in 3-D (the third coordinate along Earth's axis); in the equatorial plane
    /// otherwise.
    pub out_of_plane: bool,
    /// ζ, Kelvin–Voigt damping as the damping ratio of the first longitudinal mode, [0, 1)
    /// (the elastic model's meaning).
    pub damping_ratio: f64,
    /// Or the Kelvin–Voigt time constant η of σ = E(ε + η ε̇) directly (s), ≥ 0.
    pub kelvin_voigt_time_s: Option<f64>,
    /// Stress at which the ribbon breaks (Pa), ≥ ribbon.stress_pa: the summary's margin and
    /// the run's rupture events. None: no rupture check.
    pub rupture_stress_pa: Option<f64>,
    /// Write the tension of every `tension_stride`-th element at every output time (≥ 1).
    pub tension_stride: usize,
    /// Number of ribbon-shape snapshots plotted (0 to 20), evenly spaced over the run.
    pub snapshots: usize,
    /// Absolute tolerance of the radial (e_v) node positions and velocities (over L0 and
    /// L0 Ω), > 0; the lateral and out-of-plane ones are `run.atol_modal`. The axial modes
    /// ring at high frequency each time a climber crosses a node (its load moves from one
    /// hat function to the next): a radial tolerance above that ringing lets BDF step over it.
    pub radial_atol: f64,
    /// Uniform mesh only: the knot spacing ℓ (m along the unstretched ribbon) of the
    /// climbers' cubic B-spline kernel, rounded to a whole number m of elements (at least 1,
    /// at most [`MAX_KERNEL_SPACING`] and a quarter of the elements); unset:
    /// [`DEFAULT_KERNEL_LENGTH_M`]. A fixed ℓ keeps the climber's load as smooth on a fine
    /// mesh as on a coarse one, so the steps a day stop growing with the element count
    /// (docs/finite-element.md); a length below one element gives the one-element kernel.
    pub climber_kernel_length_m: Option<f64>,
}

/// Largest climber-kernel knot spacing, in elements.
pub const MAX_KERNEL_SPACING: usize = 16;

/// The climber kernel's knot spacing when `climber_kernel_length_m` is unset (m): about one
/// element of the 1,000-element Fig. 4.2 ribbon (96.6 km), so meshes up to 1,000 elements
/// keep the one-element kernel.
pub const DEFAULT_KERNEL_LENGTH_M: f64 = 1.0e5;

impl FiniteElementParams {
    /// The climber kernel's knot spacing in elements for an unstretched length `l0_m` (m).
    pub fn kernel_spacing(&self, l0_m: f64) -> usize {
        if self.mesh != MeshKind::Uniform {
            return 1;
        }
        let l = self
            .climber_kernel_length_m
            .unwrap_or(DEFAULT_KERNEL_LENGTH_M);
        let h = l0_m / self.elements as f64;
        ((l / h).round() as usize)
            .clamp(1, MAX_KERNEL_SPACING)
            .min((self.elements / 4).max(1))
    }
}

impl Default for FiniteElementParams {
    fn default() -> Self {
        Self {
            elements: 200,
            mesh: MeshKind::Uniform,
            grading_ratio: 10.0,
            refinement_length_m: 2.0e6,
            out_of_plane: false,
            damping_ratio: 0.0,
            kelvin_voigt_time_s: None,
            rupture_stress_pa: None,
            tension_stride: 1,
            snapshots: 6,
            radial_atol: 1e-6,
            climber_kernel_length_m: None,
        }
    }
}

/// A key of the section: `finite_element.k`.
fn key(k: &str) -> String {
    format!("finite_element.{k}")
}

impl FiniteElementParams {
    /// Range checks of the section for a scenario of model `model`, ribbon length `length_m`
    /// (m), nominal stress `stress_pa` and modulus `modulus_pa` (the ribbon's, already
    /// checked): (key, message).
    pub fn validate(
        &self,
        model: ModelKind,
        length_m: f64,
        stress_pa: f64,
        modulus_pa: f64,
    ) -> Result<(), KeyError> {
        if model != ModelKind::FiniteElement {
            if self.out_of_plane {
                return Err((
                    key("out_of_plane"),
                    format!(
                        "= true needs model = \"finite-element\": the {} model has no third coordinate",
                        model.name()
                    ),
                ));
            }
            return Ok(());
        }
        self.check_mesh(length_m)?;
        self.check_damping()?;
        if let Some(r) = self.rupture_stress_pa {
            if !(r.is_finite() && r >= stress_pa) {
                return Err((
                    key("rupture_stress_pa"),
                    format!(
                        "must be finite and ≥ ribbon.stress_pa = {} Pa (the design stress σ0), found {} Pa",
                        check::show(stress_pa),
                        check::show(r)
                    ),
                ));
            }
        }
        if self.tension_stride == 0 || self.tension_stride > self.elements {
            return Err((
                key("tension_stride"),
                format!(
                    "must be in [1, {}] (elements, at most finite_element.elements), found {}",
                    self.elements, self.tension_stride
                ),
            ));
        }
        self.check_kernel(length_m, stress_pa, modulus_pa)?;
        check::tolerance(
            &key("radial_atol"),
            self.radial_atol,
            1e-2,
            "dimensionless, over L0",
        )?;
        if self.snapshots > 20 {
            return Err((
                key("snapshots"),
                format!("must be in [0, 20] (shapes), found {}", self.snapshots),
            ));
        }
        Ok(())
    }

    /// The mesh's checks: the element count, the grading of a graded mesh (ratio, refinement
    /// length within the ribbon length `length_m`, m), and no grading keys on a uniform one.
    fn check_mesh(&self, length_m: f64) -> Result<(), KeyError> {
        if !(MIN_ELEMENTS..=MAX_ELEMENTS).contains(&self.elements) {
            return Err((
                key("elements"),
                format!(
                    "must be in [{MIN_ELEMENTS}, {MAX_ELEMENTS}] (elements), found {}",
                    self.elements
                ),
            ));
        }
        check::within(
            &key("grading_ratio"),
            self.grading_ratio,
            1.0,
            MAX_GRADING_RATIO,
            "longest over shortest element, dimensionless",
        )?;
        check::positive(&key("refinement_length_m"), self.refinement_length_m, "m")?;
        if self.refinement_length_m > length_m {
            return Err((
                key("refinement_length_m"),
                format!(
                    "must be in (0, {}] m (the ribbon length), found {}",
                    check::show(length_m),
                    check::show(self.refinement_length_m)
                ),
            ));
        }
        if self.mesh == MeshKind::Uniform {
            let d = Self::default();
            for (k, given) in [
                ("grading_ratio", self.grading_ratio != d.grading_ratio),
                (
                    "refinement_length_m",
                    self.refinement_length_m != d.refinement_length_m,
                ),
            ] {
                if given {
                    return Err((
                        key(k),
                        "applies to mesh = \"graded\" only; a uniform mesh would ignore it: \
                     remove it or set finite_element.mesh = \"graded\""
                            .into(),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The Kelvin–Voigt damping's checks: a damping ratio in [0, 1), or a time constant,
    /// not both.
    fn check_damping(&self) -> Result<(), KeyError> {
        if !(self.damping_ratio.is_finite() && (0.0..1.0).contains(&self.damping_ratio)) {
            return Err((
                key("damping_ratio"),
                format!(
                    "must be in [0, 1) (fraction of critical, first longitudinal mode), found {}",
                    check::show(self.damping_ratio)
                ),
            ));
        }
        if let Some(t) = self.kelvin_voigt_time_s {
            check::within(
                &key("kelvin_voigt_time_s"),
                t,
                0.0,
                crate::scenario::MAX_KELVIN_VOIGT_TIME_S,
                "s",
            )?;
            if self.damping_ratio > 0.0 {
                return Err((
                    key("kelvin_voigt_time_s"),
                    "give damping_ratio or kelvin_voigt_time_s, not both".into(),
                ));
            }
        }
        Ok(())
    }

    /// The climber kernel's check: a uniform mesh, and a knot spacing of at most
    /// [`MAX_KERNEL_SPACING`] and a quarter of the elements on the mesh of the ribbon
    /// (length `length_m`, m, nominal stress `stress_pa` and modulus `modulus_pa`).
    fn check_kernel(&self, length_m: f64, stress_pa: f64, modulus_pa: f64) -> Result<(), KeyError> {
        if let Some(l) = self.climber_kernel_length_m {
            let k = key("climber_kernel_length_m");
            check::positive(&k, l, "m")?;
            if self.mesh != MeshKind::Uniform {
                return Err((
                    k,
                    "applies to mesh = \"uniform\" only (a graded mesh keeps its C¹ kernel)".into(),
                ));
            }
            // The element length of the model's mesh: the unstretched length over the
            // element count (the same rounding as `kernel_spacing`).
            let h = length_m / (1.0 + stress_pa / modulus_pa) / self.elements as f64;
            let m = (l / h).round();
            let most = MAX_KERNEL_SPACING.min(self.elements / 4);
            if m > most as f64 {
                return Err((
                    k,
                    format!(
                        "must round to at most {most} elements of {} m (at most \
                     {MAX_KERNEL_SPACING} and a quarter of the elements), found {} m = {} \
                     elements",
                        check::show_sig(h, 6),
                        check::show(l),
                        check::show_sig(m, 6)
                    ),
                ));
            }
        }
        Ok(())
    }
}
