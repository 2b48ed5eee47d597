//! The SUNDIALS version string that src/cli/mod.rs prints in `--version`, read from Debian's
//! header (the library's own build script reads it from its bindings).
fn main() {
    let version = std::fs::read_to_string("/usr/include/sundials/sundials_config.h")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("#define SUNDIALS_VERSION "))
                .and_then(|l| l.split('"').nth(1).map(str::to_string))
        })
        .unwrap_or_else(|| "unknown".into());
    println!("cargo:rustc-env=SPACE_ELEVATOR_SUNDIALS_VERSION={version}");
    println!("cargo:rerun-if-changed=build.rs");
}
