//! Binds the part of Debian's SUNDIALS that sundials-sys 0.6 leaves out (ARKODE's ERKStep and ARKStep),
//! re-using sundials-sys's core types, and exposes the SUNDIALS version string as the env
//! variable `SPACE_ELEVATOR_SUNDIALS_VERSION`.
//!
//! Nothing is vendored or built from source: the headers are Debian's `libsundials-dev`
//! (`SUNDIALS_INCLUDE_DIR`, set in `.cargo/config.toml`), and the library is the shared
//! `libsundials_arkode.so` that sundials-sys links with its `arkode` feature.
use std::collections::BTreeSet;
use std::env;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Core SUNDIALS types that sundials-sys already binds; the generated file imports them
/// (`raw_line`) instead of redefining them, so both bindings share one `N_Vector`.
const CORE_TYPES: &[&str] = &[
    "N_Vector",
    "_generic_N_Vector.*",
    "N_Vector_ID",
    "N_VectorContent",
    "N_Vector_Ops",
    "SUNContext",
    "_SUNContext",
    "realtype",
    "sunrealtype",
    "sunindextype",
    "booleantype",
    "sunbooleantype",
    "SUNMatrix",
    "_generic_SUNMatrix.*",
    "SUNLinearSolver",
    "_generic_SUNLinearSolver.*",
    "SUNNonlinearSolver",
    "_generic_SUNNonlinearSolver.*",
    "SUNOutputFormat",
    "FILE",
    "_IO_.*",
    "__off.*",
    "_IO_lock_t",
    "SUNProfiler",
    "_SUNProfiler",
    "SUNLogger",
    "_SUNLogger",
    "SUNAdaptController",
];

/// Folders of `SUNDIALS_INCLUDE_DIR` that hold SUNDIALS's headers (the rest of the include
/// dir, such as the C library's headers, does not change the bindings we depend on).
const SUNDIALS_HEADER_DIRS: &[&str] = &[
    "arkode",
    "cvode",
    "cvodes",
    "ida",
    "idas",
    "nvector",
    "sundials",
    "sunlinsol",
    "sunmatrix",
    "sunmemory",
    "sunnonlinsol",
];

/// Asks Cargo to rerun this script when a SUNDIALS header that bindgen reads changes (a
/// Debian upgrade of libsundials-dev, say), not only when wrapper.h or build.rs does.
#[derive(Debug)]
struct SundialsHeaders {
    include_dir: PathBuf,
    /// Headers already reported (bindgen reports a header each time it is included).
    seen: Mutex<BTreeSet<String>>,
}

impl bindgen::callbacks::ParseCallbacks for SundialsHeaders {
    fn include_file(&self, filename: &str) {
        let path = Path::new(filename);
        let in_sundials = path
            .strip_prefix(&self.include_dir)
            .ok()
            .and_then(|rel| rel.components().next())
            .and_then(|first| first.as_os_str().to_str())
            .is_some_and(|first| SUNDIALS_HEADER_DIRS.contains(&first));
        let first_time = || {
            self.seen
                .lock()
                .is_ok_and(|mut s| s.insert(filename.into()))
        };
        if in_sundials && first_time() {
            println!("cargo:rerun-if-changed={filename}");
        }
    }
}

fn main() {
    println!("cargo:rerun-if-changed=wrapper.h");
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=SUNDIALS_INCLUDE_DIR");

    let include_dir = env::var("SUNDIALS_INCLUDE_DIR").unwrap_or_else(|_| "/usr/include".into());
    let header = Path::new(&include_dir).join("arkode/arkode_erkstep.h");
    if !header.exists() {
        panic!(
            "\n\nSUNDIALS headers not found: {} is missing.\n\
             Install Debian's SUNDIALS and libclang (for bindgen):\n\
             \n    sudo apt-get install libsundials-dev libclang-dev\n\n\
             or run `bash scripts/setup.sh`, which installs them.\n",
            header.display()
        );
    }

    let mut builder = bindgen::Builder::default()
        .header("wrapper.h")
        .clang_arg(format!("-I{include_dir}"))
        .parse_callbacks(Box::new(SundialsHeaders {
            include_dir: PathBuf::from(&include_dir),
            seen: Mutex::default(),
        }))
        .allowlist_function("ERKStep.*")
        .allowlist_function("ARKStep.*")
        .allowlist_function("ARKodeButcherTable_.*")
        .allowlist_type("ARKODE_.*")
        .allowlist_var("ARK_.*")
        .allowlist_var("ARKODE_.*")
        .allowlist_var("SUNDIALS_VERSION.*")
        .prepend_enum_name(false)
        .layout_tests(false)
        .raw_line("#[allow(unused_imports)]")
        .raw_line("use sundials_sys::*;");
    for ty in CORE_TYPES {
        builder = builder.blocklist_type(ty);
    }
    let bindings = builder
        .generate()
        .expect("bindgen could not parse Debian's ARKODE headers (is libclang-dev installed?)");

    let out = PathBuf::from(env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    let path = out.join("arkode_bindings.rs");
    bindings
        .write_to_file(&path)
        .expect("could not write the ARKODE bindings");

    // The version string, read from the bindings just generated (the CLI prints it).
    let text = std::fs::read_to_string(&path).expect("bindings were just written");
    let version = text
        .lines()
        .find(|l| l.contains("pub const SUNDIALS_VERSION:"))
        .and_then(|l| l.split("b\"").nth(1))
        .and_then(|l| l.split('\\').next())
        .unwrap_or("unknown")
        .to_string();
    println!("cargo:rustc-env=SPACE_ELEVATOR_SUNDIALS_VERSION={version}");
}
