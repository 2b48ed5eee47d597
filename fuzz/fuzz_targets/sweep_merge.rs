//! Arbitrary bytes into `sweep merge`'s parser: the input is split at each line `--part` into
//! part files, merged as `space-elevator sweep merge` merges them. Every input must be merged
//! or refused with an error; a panic, an abort, running out of memory or a merge whose rows
//! are not one per case in sweep's own number format is a finding (libFuzzer saves the input
//! under fuzz/artifacts/sweep_merge/).

#![no_main]

use libfuzzer_sys::fuzz_target;
use space_elevator::sweep::merge;

fuzz_target!(|data: &[u8]| {
    let mut parts = Vec::new();
    let mut rest = data;
    const SEP: &[u8] = b"\n--part\n";
    while let Some(i) = rest.windows(SEP.len()).position(|w| w == SEP) {
        parts.push((format!("part-{}", parts.len()), rest[..i + 1].to_vec()));
        rest = &rest[i + SEP.len()..];
    }
    parts.push((format!("part-{}", parts.len()), rest.to_vec()));
    match merge(&parts) {
        Ok(out) => {
            let text = std::str::from_utf8(&out).expect("a merge is text");
            let mut rdr = csv::ReaderBuilder::new().from_reader(text.as_bytes());
            let width = rdr.headers().expect("a merge has a header").len();
            for (i, r) in rdr.records().enumerate() {
                let r = r.expect("merged rows read back");
                assert_eq!(r.len(), width, "row {i}");
                assert_eq!(&r[0], i.to_string(), "one row per case, in order");
            }
        }
        Err(e) => {
            let _ = e.to_string();
        }
    }
});
