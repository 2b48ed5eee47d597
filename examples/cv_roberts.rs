//! SUNDIALS's `cvRoberts_dns` problem through the safe layer, printed in the layout of
//! Debian's `cvRoberts_dns.out` (compare with
//! `/usr/share/doc/libsundials-dev/examples/cvode/serial/cvRoberts_dns.out`: the output and
//! root lines agree character for character; the statistics are a subset).
//! CI runs it under valgrind to show the layer frees everything it allocates.
use space_elevator::solver::goldens::run_roberts;

fn main() {
    let sol = match run_roberts() {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    };
    println!(" \n3-species kinetics problem\n");
    let mut events = sol.events.iter().peekable();
    for (t, y) in sol.t.iter().zip(&sol.y) {
        while let Some(ev) = events.next_if(|ev| ev.t <= *t) {
            print_state(ev.t, &ev.y);
            println!("    rootsfound[] = {:3} {:3}", ev.fired[0], ev.fired[1]);
        }
        print_state(*t, y);
    }
    let s = &sol.stats;
    println!("\nFinal Statistics:");
    println!("Steps                        = {}", s.steps);
    println!("Error test fails             = {}", s.err_test_fails);
    println!("RHS fn evals                 = {}", s.rhs_evals);
    println!("NLS iters                    = {}", s.nonlin_iters);
    println!("NLS fails                    = {}", s.nonlin_conv_fails);
    println!("LS setups                    = {}", s.lin_setups);
    println!("Jac fn evals                 = {}", s.jac_evals);
    println!("Root fn evals                = {}", s.root_evals);
}

/// One line as `cvRoberts_dns.c` prints it: `At t = %0.4e      y =%14.6e  %14.6e  %14.6e`.
fn print_state(t: f64, y: &[f64]) {
    println!(
        "At t = {}      y ={:>14}  {:>14}  {:>14}",
        c_exp(t, 4),
        c_exp(y[0], 6),
        c_exp(y[1], 6),
        c_exp(y[2], 6)
    );
}

/// C's `%.{digits}e`: Rust's `{:e}` with a signed exponent of at least two digits.
fn c_exp(x: f64, digits: usize) -> String {
    let s = format!("{x:.digits$e}");
    match s.split_once('e') {
        Some((mantissa, exp)) => {
            let (sign, digits) = exp.strip_prefix('-').map_or(("+", exp), |d| ("-", d));
            format!("{mantissa}e{sign}{digits:0>2}")
        }
        None => s,
    }
}
