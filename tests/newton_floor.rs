//! Issue 21 item 1: `run.implicit_linear` — one Newton iteration per implicit stage on a
//! Jacobian evaluated at every step's matrix setup (ARKStepSetLinear), against ARKODE's default
//! Newton on the same elastic window. Counts and errors only (no timing).

mod common;
use space_elevator::bench::{errors, trajectory, Trajectory};

fn window(extra: &[&str]) -> Trajectory {
    let mut o = vec!["run.duration_s=2.6e5"];
    o.extend_from_slice(extra);
    trajectory(&common::load_scenario(
        "scenarios/bench/elastic-n5-m50.toml",
        &o,
    ))
    .unwrap()
}

#[test]
fn one_newton_iteration_per_stage_on_a_current_jacobian() {
    let reference = window(&["run.rtol=1e-10", "run.method=\"bdf\""]);
    let ark = "run.method=\"ARKODE_ARK548L2SA_DIRK_8_4_5\"";
    let default = window(&["run.rtol=1e-6", ark]);
    let linear = window(&["run.rtol=1e-6", ark, "run.implicit_linear=true"]);
    let (s, d) = (&linear.stats, &default.stats);
    // ARK548L2SA's DIRK has seven implicit stages: exactly one iteration each, every attempt.
    assert_eq!(s.nonlin_iters, 7 * s.step_attempts, "{s:?}");
    assert!(
        d.nonlin_iters > 7 * d.step_attempts,
        "default Newton iterates more: {d:?}"
    );
    // A setup, with its own Jacobian, at every step (fixed-step bounds [1, 1]).
    assert_eq!(s.jac_evals, s.lin_setups, "{s:?}");
    assert!(s.lin_setups >= s.steps, "{s:?}");
    assert!(
        d.jac_evals < d.steps / 10,
        "default Newton keeps its Jacobian: {d:?}"
    );
    // Accuracy: the single iteration leaves what the embedded estimate sees. Measured at this
    // rtol: α 1.7e-10 against default Newton's 0.8–0.9e-10, the modal coordinates 1.5e-9
    // against 1.7–4.6e-10 (default Newton's modal error moves by 3× with rounding-level
    // changes of the right-hand side); both well inside what rtol 1e-6 asks of α ~ 1e-4 rad.
    let (la, lq) = errors(&linear, &reference);
    let (da, dq) = errors(&default, &reference);
    eprintln!("α: linear {la:e}, default {da:e}; modal: linear {lq:e}, default {dq:e}");
    assert!(la < 4.0 * da, "α {la:e} vs default {da:e}");
    assert!(lq < 20.0 * dq, "modal {lq:e} vs default {dq:e}");
    assert!(la < 5e-10 && lq < 5e-9, "α {la:e}, modal {lq:e}");
}

#[test]
fn implicit_linear_is_refused_where_it_does_not_apply() {
    common::bin()
        .args([
            "run",
            "scenarios/bench/elastic-n5-m50.toml",
            "--set",
            "run.method=\"bdf\"",
            "--set",
            "run.implicit_linear=true",
            "--set",
            "run.duration_s=60",
            "--out",
        ])
        .arg(std::env::temp_dir().join("se-implicit-linear-refused"))
        .assert()
        .code(2)
        .stderr(predicates::str::contains("run.implicit_linear"));
}
