//! The binary links Debian's shared SUNDIALS (libsundials-dev 6.4.1), never a vendored build.
use std::process::Command;

#[test]
fn binary_links_debians_shared_cvodes_idas_and_arkode() {
    let exe = env!("CARGO_BIN_EXE_space-elevator");
    let out = match Command::new("ldd").arg(exe).output() {
        Ok(o) => o,
        Err(e) => panic!("ldd is needed for this check: {e}"),
    };
    let text = String::from_utf8_lossy(&out.stdout);
    for lib in [
        "libsundials_cvodes.so.6",
        "libsundials_idas.so.5",
        "libsundials_arkode.so.5",
        "libsundials_kinsol.so.6",
    ] {
        let line = text
            .lines()
            .find(|l| l.contains(lib))
            .unwrap_or_else(|| panic!("{lib} not linked:\n{text}"));
        // Resolved from the system library folders, not from target/ (a vendored build).
        assert!(
            line.contains("=> /usr/lib/") || line.contains("=> /lib/"),
            "{lib} does not come from Debian's folders: {line}"
        );
        assert!(!line.contains("target/"), "{line}");
    }
    // CVODES holds CVODE and IDAS holds IDA under the same symbols: one of each pair.
    for lib in ["libsundials_cvode.so", "libsundials_ida.so"] {
        assert!(
            !text.contains(lib),
            "{lib} linked beside its sensitivity twin:\n{text}"
        );
    }
}
