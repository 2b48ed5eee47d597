//! `space-elevator selftest`: the linked SUNDIALS against its own example outputs.
use super::{emit, Failure};
use space_elevator::solver::goldens::*;
use space_elevator::solver::SolverError;
use space_elevator::sundials::SUNDIALS_VERSION;

struct Check {
    problem: &'static str,
    method: &'static str,
    ok: bool,
    detail: String,
}

fn roberts() -> Result<Check, SolverError> {
    let sol = run_roberts()?;
    let mut ok = sol.t.len() == ROBERTS_OUTPUT.len();
    for (y, (_, g)) in sol.y.iter().zip(ROBERTS_OUTPUT.iter()) {
        ok &= (0..3).all(|c| agrees_to_printed_digits(y[c], g[c], 7));
    }
    ok &= sol.events.len() == 2
        && sol
            .events
            .iter()
            .zip(ROBERTS_ROOTS)
            .all(|(e, (t, _, f))| agrees_to_printed_digits(e.t, t, 5) && e.fired == f);
    let s = &sol.stats;
    let counts = (s.steps, s.rhs_evals, s.jac_evals);
    ok &= counts == ROBERTS_COUNTS;
    Ok(Check {
        problem: "cvRoberts_dns",
        method: "CVODE BDF, dense, user Jacobian, 2 roots",
        ok,
        detail: format!(
            "steps/RHS/Jacobians {}/{}/{} (golden {}/{}/{})",
            counts.0, counts.1, counts.2, ROBERTS_COUNTS.0, ROBERTS_COUNTS.1, ROBERTS_COUNTS.2
        ),
    })
}

fn analytic() -> Result<Check, SolverError> {
    let sol = run_analytic_nonlin()?;
    let mut ok = sol
        .y
        .iter()
        .zip(ANALYTIC_NONLIN_OUTPUT)
        .all(|(y, (_, u))| (y[0] - u).abs() <= 5e-7);
    let s = &sol.stats;
    let counts = (s.steps, s.step_attempts, s.rhs_evals, s.err_test_fails);
    ok &= counts == ANALYTIC_NONLIN_COUNTS;
    Ok(Check {
        problem: "ark_analytic_nonlin",
        method: "ARKODE ERKStep, default table",
        ok,
        detail: format!(
            "steps/RHS {}/{} (golden {}/{})",
            counts.0, counts.2, ANALYTIC_NONLIN_COUNTS.0, ANALYTIC_NONLIN_COUNTS.2
        ),
    })
}

fn adv_diff() -> Result<Check, SolverError> {
    let (u0, sol) = run_adv_diff()?;
    let mut ok = agrees_to_printed_digits(max_norm(&u0), ADV_DIFF_INITIAL_MAX, 7);
    ok &= sol
        .y
        .iter()
        .zip(ADV_DIFF_OUTPUT)
        .all(|(y, (m, _))| agrees_to_printed_digits(max_norm(y), m, 7));
    let golden_steps = ADV_DIFF_OUTPUT[9].1;
    ok &= sol.stats.steps == golden_steps;
    Ok(Check {
        problem: "cvAdvDiff_bnd",
        method: "CVODE BDF, band, user Jacobian",
        ok,
        detail: format!("steps {} (golden {golden_steps})", sol.stats.steps),
    })
}

fn ark_robertson() -> Result<Check, SolverError> {
    let sol = run_ark_robertson()?;
    let mut ok = sol.t.len() == ARK_ROBERTSON_C_BUILD_OUTPUT.len();
    for (y, (_, g)) in sol.y.iter().zip(ARK_ROBERTSON_C_BUILD_OUTPUT.iter()) {
        ok &= (0..3).all(|c| agrees_to_printed_digits(y[c], g[c], 6));
    }
    let counts = ark_robertson_counts(&sol.stats);
    ok &= counts == ARK_ROBERTSON_C_BUILD_COUNTS;
    let (steps, golden) = (counts[0].1, ARK_ROBERTSON_C_BUILD_COUNTS[0].1);
    let (nfi, golden_nfi) = (counts[5].1, ARK_ROBERTSON_C_BUILD_COUNTS[5].1);
    Ok(Check {
        problem: "ark_robertson",
        method: "ARKStep DIRK (SDIRK 5(3)4), dense, user Jacobian",
        ok,
        detail: format!(
            "steps/implicit RHS {steps}/{nfi} (golden of the C example on this library \
             {golden}/{golden_nfi})"
        ),
    })
}

fn ida_roberts() -> Result<Check, SolverError> {
    let sol = run_ida_roberts(IDA_ROBERTS_OUTPUT.len())?;
    let mut ok = sol.t.len() == IDA_ROBERTS_OUTPUT.len();
    for (y, (_, g, ..)) in sol.y.iter().zip(IDA_ROBERTS_OUTPUT.iter()) {
        ok &= (0..3).all(|c| agrees_to_printed_digits(y[c], g[c], 5));
    }
    ok &= sol.events.len() == 2
        && sol
            .events
            .iter()
            .zip(IDA_ROBERTS_ROOTS)
            .all(|(e, (t, _, f))| agrees_to_printed_digits(e.t, t, 5) && e.fired == f);
    let counts = ida_roberts_counts(&sol.stats);
    ok &= counts == IDA_ROBERTS_COUNTS;
    let (steps, golden) = (counts[0].1, IDA_ROBERTS_COUNTS[0].1);
    let (nre, golden_nre) = (counts[3].1, IDA_ROBERTS_COUNTS[3].1);
    Ok(Check {
        problem: "idaRoberts_dns",
        method: "IDA, dense, user Jacobian, 2 roots",
        ok,
        detail: format!("steps/residuals {steps}/{nre} (golden {golden}/{golden_nre})"),
    })
}

fn kin_laplace() -> Result<Check, SolverError> {
    let (u, stats) = run_kin_laplace()?;
    let printed = kin_laplace_printed(&u);
    let mut ok = printed
        .iter()
        .flatten()
        .zip(KIN_LAPLACE_OUTPUT.iter().flatten())
        .all(|(v, g)| prints_fixed(*v, *g, 5));
    ok &= prints_as(stats.final_fnorm, KIN_LAPLACE_FNORM, 5);
    let counts = kin_laplace_counts(&stats);
    ok &= counts == KIN_LAPLACE_COUNTS;
    let (nni, golden) = (counts[0].1, KIN_LAPLACE_COUNTS[0].1);
    let (nfeb, golden_nfeb) = (counts[5].1, KIN_LAPLACE_COUNTS[5].1);
    Ok(Check {
        problem: "kinLaplace_bnd",
        method: "KINSOL Newton, line search, band, DQ Jacobian",
        ok,
        detail: format!("iterations/DQ residuals {nni}/{nfeb} (golden {golden}/{golden_nfeb})"),
    })
}

fn kin_fertron() -> Result<Check, SolverError> {
    let (mut ok, mut nni, mut golden) = (true, 0, 0);
    for (which, exact, globalization, x, counts) in KIN_FERTRON_OUTPUT {
        let (u, s) = run_kin_fertron(which, exact, globalization)?;
        ok &= (0..2).all(|c| prints_as(u[c], x[c], 6));
        let got = [
            s.iterations,
            s.residual_evals,
            s.jacobian_evals,
            s.residual_evals_jacobian,
        ];
        ok &= got == counts;
        nni += s.iterations;
        golden += counts[0];
    }
    Ok(Check {
        problem: "kinFerTron_dns",
        method: "KINSOL, 8 solves, dense, DQ Jacobian, constraints",
        ok,
        detail: format!("iterations {nni} in all (golden {golden})"),
    })
}

fn cvs_roberts_fsa() -> Result<Check, SolverError> {
    let cases = roberts_fsa_cases();
    let (mut bad, mut steps) = (0, Vec::new());
    for (method, rows, counts, times, c_build) in cases {
        let runs = (1..=rows.len())
            .map(|k| run_roberts_fsa(method, k))
            .collect::<Result<Vec<_>, _>>()?;
        bad += roberts_fsa_mismatches(rows, counts, times, c_build, &runs).len();
        steps.push(runs.last().map_or(0, |s| s.stats.steps));
    }
    Ok(Check {
        problem: "cvsRoberts_FSA_dns",
        method: "CVODES BDF + 3 sensitivities, simultaneous, stg1",
        ok: bad == 0,
        detail: format!(
            "steps {}/{} (golden {}/{}), {bad} printed numbers differ",
            steps[0], steps[1], ROBERTS_FSA_SIM_COUNTS[0].1, ROBERTS_FSA_STG1_COUNTS[0].1
        ),
    })
}

fn idas_roberts_fsa() -> Result<Check, SolverError> {
    let cases = idas_fsa_cases();
    let (mut bad, mut steps) = (0, Vec::new());
    for (method, ic, rows, counts, times) in cases {
        let runs = (1..=rows.len())
            .map(|k| run_idas_fsa(method, k))
            .collect::<Result<Vec<_>, _>>()?;
        bad += idas_fsa_mismatches(ic, rows, counts, times, &runs).len();
        steps.push(runs.last().map_or(0, |s| s.stats.steps));
    }
    Ok(Check {
        problem: "idasRoberts_FSA_dns",
        method: "IDAS + 3 sensitivities, consistent IC, stg, sim",
        ok: bad == 0,
        detail: format!(
            "steps {}/{} (golden {}/{}), {bad} printed numbers differ",
            steps[0], steps[1], IDAS_FSA_STG_COUNTS[0].1, IDAS_FSA_SIM_COUNTS[0].1
        ),
    })
}

fn cvs_roberts_asa() -> Result<Check, SolverError> {
    let sol = run_roberts_asa()?;
    let bad = roberts_asa_mismatches(&sol).len();
    let steps: Vec<String> = std::iter::once(&sol.forward.stats)
        .chain(sol.backward.iter().map(|b| &b.stats))
        .map(|s| s.steps.to_string())
        .collect();
    let golden: Vec<String> = std::iter::once(ROBERTS_ASA_FORWARD_COUNTS[0].1)
        .chain(ROBERTS_ASA_BACKWARD.iter().map(|b| b.counts[0].1))
        .map(|s| s.to_string())
        .collect();
    Ok(Check {
        problem: "cvsRoberts_ASAi_dns",
        method: "CVODES BDF, checkpoints, 2 backward runs",
        ok: bad == 0,
        detail: format!(
            "steps {} (golden {}), {bad} printed numbers differ",
            steps.join("/"),
            golden.join("/")
        ),
    })
}

pub fn run() -> Result<(), Failure> {
    let mut text = format!(
        "SUNDIALS {SUNDIALS_VERSION} (Debian libsundials-dev), against its example outputs:\n"
    );
    let mut all_ok = true;
    for check in [
        roberts,
        cvs_roberts_fsa,
        cvs_roberts_asa,
        analytic,
        adv_diff,
        ark_robertson,
        ida_roberts,
        idas_roberts_fsa,
        kin_laplace,
        kin_fertron,
    ] {
        let c = check().map_err(Failure::run)?;
        all_ok &= c.ok;
        text.push_str(&format!(
            "  {:<20} {:<50} {:<4} {}\n",
            c.problem,
            c.method,
            if c.ok { "ok" } else { "FAIL" },
            c.detail
        ));
    }
    emit(&text)?;
    if all_ok {
        Ok(())
    } else {
        Err(Failure::run(anyhow::anyhow!(
            "the linked SUNDIALS does not reproduce its own example outputs"
        )))
    }
}
