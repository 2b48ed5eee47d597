//! Hostile scenario values through the real binary (issue 9, C3/C10): each is refused up front
//! with exit 2, naming the key and its documented range, numbers printed readably, before any
//! memory is allocated or any integration starts.

mod common;
use common::bin;

/// Runs `args` and returns stderr, asserting exit 2 and that stderr contains every `needles`
/// and no run of ten digits (a number printed with all its digits, e.g. 1e300 in full).
fn refused(args: &[&str], needles: &[&str]) -> String {
    let out = bin().args(args).assert().code(2);
    let err = String::from_utf8_lossy(&out.get_output().stderr).into_owned();
    for n in needles {
        assert!(err.contains(n), "{args:?}: stderr lacks {n:?}: {err}");
    }
    let digits = err
        .split(|c: char| !c.is_ascii_digit())
        .map(str::len)
        .max()
        .unwrap_or(0);
    // At most the 17 significant digits of a round-trip f64 (values are shown as given,
    // `check::show`), never the hundreds of a number printed in full.
    assert!(digits <= 17, "{args:?}: a number printed in full: {err}");
    err
}

#[test]
fn max_order_is_checked_per_method() {
    refused(
        &["run", "--set", "run.max_order=0"],
        &["run.max_order", "[1, 5]", "bdf"],
    );
    refused(
        &[
            "run",
            "--set",
            "run.method=adams",
            "--set",
            "run.max_order=13",
        ],
        &["run.max_order", "[1, 12]", "adams"],
    );
    refused(
        &[
            "run",
            "--set",
            "run.method=erk-dp",
            "--set",
            "run.max_order=4",
        ],
        &["run.max_order", "bdf", "adams"],
    );
    refused(
        &[
            "run",
            "--set",
            "run.method=adams",
            "--set",
            "run.stability_limit_detection=true",
        ],
        &["run.stability_limit_detection", "bdf"],
    );
}

#[test]
fn speeds_and_winds_beyond_physical_limits_are_refused() {
    refused(
        &[
            "run",
            "scenarios/thesis-fig4-2.toml",
            "--set",
            "climbers[0].speed_km_h=1e300",
        ],
        &["climbers[0].speed_km_h", "36000 km/h", "1e300"],
    );
    refused(
        &[
            "run",
            "scenarios/thesis-fig4-2.toml",
            "--set",
            "climbers[0].mass_kg=1e300",
        ],
        &["climbers[0].mass_kg", "[1, 1000000] (kg)", "1e300"],
    );
    // Too slow, or all ramp: no finite leg times in model units.
    refused(
        &[
            "run",
            "scenarios/thesis-fig4-2.toml",
            "--set",
            "climbers[0].speed_km_h=5e-324",
        ],
        &["climbers[0].speed_km_h", "not a finite time"],
    );
    refused(
        &[
            "run",
            "scenarios/thesis-fig4-2.toml",
            "--set",
            "climbers[0].speed_km_h=36000",
            "--set",
            "climbers[0].time_ratio=1.7976931348623157e308",
        ],
        &["climbers[0].time_ratio", "1.7976931348623157e308"],
    );
    refused(
        &[
            "run",
            "scenarios/thesis-fig4-6.toml",
            "--set",
            "aerodynamics.wind_eastward_m_s=1e300",
        ],
        &[
            "aerodynamics.wind_eastward_m_s",
            "[-200, 200]",
            "m/s",
            "1e300",
        ],
    );
    refused(
        &[
            "run",
            "scenarios/thesis-fig4-6.toml",
            "--set",
            "aerodynamics.wind_eastward_m_s=-250",
        ],
        &["aerodynamics.wind_eastward_m_s", "-250"],
    );
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("table.toml");
    std::fs::write(
        &path,
        "[aerodynamics]\nwind_table = [[0.0, -30.0], [1.0e5, -1.0e300]]\n",
    )
    .unwrap();
    refused(
        &["run", path.to_str().unwrap()],
        &["aerodynamics.wind_table[1][1]", "[-200, 200]", "-1e300"],
    );
}

#[test]
fn numbers_beyond_f64_and_non_finite_numbers_name_the_key() {
    refused(
        &["run", "--set", "run.rtol=1e400"],
        &["run.rtol", "1e400 is out of the range of a 64-bit float"],
    );
    refused(
        &["design", "--set", "ribbon.length_m=-1e400"],
        &["ribbon.length_m", "out of the range of a 64-bit float"],
    );
    refused(
        &["run", "--set", "run.output_interval_s=inf"],
        &["run.output_interval_s", "not a finite number"],
    );
    refused(
        &["run", "--set", "base.mass_kg=nan"],
        &["base.mass_kg", "not a finite number"],
    );
    // serde's type errors print the float as written, not in 300 digits.
    refused(
        &["run", "--set", "run.max_steps=1e300"],
        &["run.max_steps", "a whole number ≥ 1", "found 1e300"],
    );
}

#[test]
fn tolerances_outside_what_sundials_can_meet_are_refused() {
    refused(
        &["run", "--set", "run.rtol=1e-20"],
        &[
            "run.rtol",
            "[1e-14, 0.1]",
            "1e-20",
            "SUNDIALS cannot meet it",
        ],
    );
    refused(
        &["run", "--set", "run.rtol=0.5"],
        &["run.rtol", "[1e-14, 0.1]", "no digit"],
    );
    refused(
        &["run", "--set", "run.atol_base_m=0"],
        &["run.atol_base_m", "[1e-16, 10000] (m)", "found 0"],
    );
    // A tolerance beyond the quantity's own scale would switch error control off unnoticed.
    refused(
        &["run", "--set", "run.atol_elastic_m=1e300"],
        &["run.atol_elastic_m", "[1e-15, 100000] (m)", "1e300"],
    );
    refused(
        &[
            "run",
            "scenarios/fem-fig4-2.toml",
            "--set",
            "finite_element.radial_atol=1e300",
        ],
        &["finite_element.radial_atol", "(0, 0.01]", "1e300"],
    );
    refused(
        &["run", "--set", "run.atol_modal=-inf"],
        &["run.atol_modal", "not a finite number"],
    ); // The climber kernel's knot spacing: positive, uniform meshes only, at most 16 elements.
    for (value, extra, want) in [
        ("-5", None, "finite_element.climber_kernel_length_m"),
        ("nan", None, "not a finite number"),
        ("1e300", None, "at most 16 elements"),
        (
            "1e5",
            Some("finite_element.mesh=graded"),
            "mesh = \"uniform\" only",
        ),
    ] {
        let set = format!("finite_element.climber_kernel_length_m={value}");
        let mut args = vec!["run", "scenarios/fem-fig4-2.toml", "--set", set.as_str()];
        if let Some(e) = extra {
            args.extend(["--set", e]);
        }
        refused(&args, &["finite_element.climber_kernel_length_m", want]);
    }
}

#[test]
fn scenario_files_are_read_up_to_a_limit() {
    refused(&["design", "/dev/zero"], &["/dev/zero", "16 MiB"]);
    // Pipes still work: the scenario on standard input.
    bin()
        .args(["design", "/dev/stdin"])
        .write_stdin("[ribbon]\nlength_m = 1.2e8\n")
        .assert()
        .success();
}

#[test]
fn inputs_that_would_exhaust_memory_are_refused_up_front() {
    // The bubble command built L0/H quadrature nodes: 12.8 GB at H = 1 mm.
    refused(
        &[
            "bubble",
            "scenarios/thesis-fig4-6.toml",
            "--set",
            "aerodynamics.scale_height_m=1e-3",
        ],
        &["aerodynamics.scale_height_m", "[100, 1000000] (m)", "0.001"],
    );
    refused(
        &[
            "run",
            "scenarios/thesis-fig4-6.toml",
            "--set",
            "aerodynamics.scale_height_m=500",
        ],
        &["aerodynamics.top_altitude_m", "100 scale heights"],
    );
    for set in ["run.duration_s=1e12", "run.output_interval_s=1e-3"] {
        refused(
            &[
                "run",
                "scenarios/thesis-fig4-2.toml",
                "--set",
                "run.duration_s=1e6",
                "--set",
                set,
            ],
            &["run.duration_s", "run.output_interval_s", "1000000 rows"],
        );
    }
}

#[test]
fn a_name_key_given_a_number_lists_the_names_it_takes() {
    // toml's own words for this are "invalid type: unit variant, expected string only".
    for (set, names) in [
        ("run.linear_solver=1e300", "`auto` or `sundials`"),
        ("run.jacobian=true", "`analytic` or `difference-quotient`"),
        ("elastic.basis=5", "`monomial` or `legendre`"),
        ("run.jacobian={}", "`analytic` or `difference-quotient`"),
        ("run.linear_solver={a = 1, b = 2}", "`auto` or `sundials`"),
    ] {
        let key = set.split('=').next().unwrap();
        let err = refused(&["run", "--set", set], &[key, "quoted name", names]);
        assert!(
            !err.contains("unit variant") && !err.contains("element"),
            "{set}: {err}"
        );
    }
}
