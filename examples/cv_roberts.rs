//! SUNDIALS's `cvRoberts_dns` problem through the safe layer, printed in the layout of
//! Debian's `cvRoberts_dns.out` (compare with
//! `/usr/share/doc/libsundials-dev/examples/cvode/serial/cvRoberts_dns.out`).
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
            println!(
                "At t = {:.4e}      y = {:14.6e}  {:14.6e}  {:14.6e}",
                ev.t, ev.y[0], ev.y[1], ev.y[2]
            );
            println!("    rootsfound[] = {:3} {:3}", ev.fired[0], ev.fired[1]);
        }
        println!(
            "At t = {:.4e}      y = {:14.6e}  {:14.6e}  {:14.6e}",
            t, y[0], y[1], y[2]
        );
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
