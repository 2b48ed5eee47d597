//! `space-elevator`: the command line, [`space_elevator::cli::main`] (the library's `cli`
//! feature, on by default).

fn main() -> std::process::ExitCode {
    space_elevator::cli::main()
}
