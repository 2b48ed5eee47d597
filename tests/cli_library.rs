//! The command line as a library module (`space_elevator::cli`, feature `cli`), the route the
//! Python package takes: parsing without exiting, output captured, failures with the binary's
//! exit codes and messages.

mod common;
use common::bin;

use space_elevator::cli::{self, Cli};

/// Runs `args` through the library, returning the captured stdout or the failure's exit code
/// and message (as the binary prints it after `error: `).
fn library(args: &[&str]) -> Result<String, (u8, String)> {
    let argv = std::iter::once("space-elevator").chain(args.iter().copied());
    let parsed = Cli::try_from_argv(argv).expect("arguments parse");
    let (result, out) = cli::capture(|| cli::run(parsed));
    result
        .map(|()| out)
        .map_err(|f| (f.exit_code(), cli::describe(&f.error)))
}

#[test]
fn captured_output_is_the_binarys_stdout() {
    for args in [
        &["design", "scenarios/thesis-baseline.toml"][..],
        &["design", "--json", "--set", "ribbon.length_m=1.2e8"][..],
    ] {
        let out = bin().args(args).assert().success();
        let stdout = String::from_utf8(out.get_output().stdout.clone()).expect("UTF-8");
        assert!(!stdout.is_empty());
        assert_eq!(library(args).expect("design succeeds"), stdout, "{args:?}");
    }
}

#[test]
fn failures_keep_the_binarys_exit_code_and_message() {
    let args = ["design", "--set", "ribbon.length_m=-1"];
    let (code, message) = library(&args).expect_err("a negative length is refused");
    assert_eq!(code, 2);
    assert!(message.contains("ribbon.length_m"), "{message}");
    let out = bin().args(args).assert().code(2);
    let stderr = String::from_utf8(out.get_output().stderr.clone()).expect("UTF-8");
    assert_eq!(stderr.trim_end(), format!("error: {message}"));
}

#[test]
fn parsing_errors_and_help_are_returned_not_exited() {
    let err = Cli::try_from_argv(["space-elevator", "design", "--no-such-flag"])
        .expect_err("an unknown flag is refused");
    assert!(err.to_string().contains("--no-such-flag"), "{err}");
    let help = Cli::try_from_argv(["space-elevator", "--version"]).expect_err("--version exits");
    assert!(help.to_string().contains("SUNDIALS"), "{help}");
}
