//! Helpers shared by the test crates (the solver-layer tests and the command-line tests).
//! Each test crate uses only some of them.
#![allow(dead_code)]

use space_elevator::solver::SolverError;

/// Asserts that `err` is SUNDIALS's own failure of `function` with `flag_name`, that it kept
/// SUNDIALS's message (containing `message_part`), and returns the time reached.
pub fn assert_sundials_error(
    err: &SolverError,
    function: &str,
    flag_name: &str,
    message_part: &str,
) -> f64 {
    match err {
        SolverError::Sundials {
            function: f,
            flag_name: n,
            t,
            message,
            ..
        } => {
            assert_eq!((*f, n.as_str()), (function, flag_name), "{err}");
            let message = message.as_deref().unwrap_or("");
            assert!(
                message.contains(message_part),
                "SUNDIALS's own message should contain {message_part:?}: {err}"
            );
            *t
        }
        other => panic!("expected {function} to fail with {flag_name}, got {other:?}"),
    }
}

/// The release binary under test (assert_cmd builds it with the test profile's binary).
pub fn bin() -> assert_cmd::Command {
    assert_cmd::Command::cargo_bin("space-elevator").expect("binary built")
}

/// A scenario file with `key=value` overrides.
pub fn load_scenario(path: &str, extra: &[&str]) -> space_elevator::scenario::Scenario {
    let o: Vec<space_elevator::scenario::Override> = extra
        .iter()
        .map(|s| space_elevator::scenario::Override::parse(s).unwrap())
        .collect();
    space_elevator::scenario::Scenario::load(std::path::Path::new(path), &o).unwrap()
}
