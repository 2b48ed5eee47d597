//! Part files of a sharded study: written with the study's design on their first line, read
//! back value by value, and merged into the file one unsharded run writes.

use super::*;

/// The first line of a part file:
/// `# space-elevator sweep part: grid FP, cases TOTAL, shard k/N, design JSON`
/// ([`Design::to_json`]).
pub(super) const PART_TAG: &str = "# space-elevator sweep part: grid ";

/// A CSV of rows (case index, parameter values, summary values), rows in the order given;
/// with `part` = (fingerprint, design, shard) the first line records them (and the design's
/// case count), so that a merge regenerates each case's parameter values.
pub fn to_csv(header: &[String], rows: &[Row], part: Option<(&str, &Design, Shard)>) -> Vec<u8> {
    let mut out = Vec::new();
    if let Some((fp, design, shard)) = part {
        out.extend_from_slice(
            format!(
                "{PART_TAG}{fp}, cases {}, shard {}/{}, design {}\n",
                design.len(),
                shard.index,
                shard.count,
                design.to_json()
            )
            .as_bytes(),
        );
    }
    let mut w = csv::Writer::from_writer(out);
    w.write_record(header).expect("in-memory CSV");
    for (i, values, row) in rows {
        let mut rec = vec![i.to_string()];
        rec.extend(values.iter().cloned());
        rec.extend(row.iter().map(|v| format!("{v:e}")));
        w.write_record(&rec).expect("in-memory CSV");
    }
    w.into_inner().expect("in-memory CSV")
}

/// Largest part file `sweep merge` reads (bytes): 256 MiB, far above the 100,000 rows of
/// the largest study (a few hundred bytes each); `/dev/zero` or a mistyped path to a data
/// file is refused instead of filling memory.
pub const MAX_PART_BYTES: u64 = 256 << 20;

/// Bytes of a part file's first line read before the rest ([`check_part_head`]).
pub const PART_HEAD_BYTES: usize = 4096;

/// Whether the first [`PART_HEAD_BYTES`] of a file can start a part file (its first line is
/// the part tag), so that a file that is not one (`/dev/zero`, a data file) is refused before
/// the rest of it is read.
pub fn check_part_head(name: &str, head: &[u8]) -> Result<(), SweepError> {
    // The first line records the study's design and may be longer than the head.
    if head.starts_with(PART_TAG.as_bytes()) {
        return Ok(());
    }
    Err(bad(format!(
        "{name}: not a sweep part file (its first line should be \"{PART_TAG}…\", written by \
         `space-elevator sweep --shard k/N`)"
    )))
}

/// One part file read for a merge.
pub(super) struct Part {
    pub(super) fingerprint: String,
    pub(super) total: usize,
    /// The design's JSON as the first line records it.
    pub(super) design: String,
    pub(super) header: csv::StringRecord,
    pub(super) rows: Vec<(usize, csv::StringRecord)>,
}

/// Where the summary columns of a part's header start: the parameters come between `case`
/// and the [`DEFAULT_COLUMNS`], which every header has in order.
pub(super) fn summary_start(header: &csv::StringRecord) -> Option<usize> {
    let names: Vec<&str> = header.iter().collect();
    (1..names.len()).find(|&j| {
        names.len() >= j + DEFAULT_COLUMNS.len()
            && names[j..j + DEFAULT_COLUMNS.len()] == DEFAULT_COLUMNS
    })
}

/// A summary value as [`to_csv`] writes it (`{:e}`: `1.0665e4`, `NaN`, `inf`): the text must
/// be exactly what the number it reads as is written as, so that a value cut short
/// (`1.066`), padded or of another format is refused, not merged as another number.
pub(super) fn summary_value(text: &str) -> Option<f64> {
    let v: f64 = text.parse().ok()?;
    (format!("{v:e}") == text).then_some(v)
}

/// A case index as [`to_csv`] writes it: decimal digits, no sign, no leading zero.
pub(super) fn case_index(text: &str) -> Option<usize> {
    let i: usize = text.parse().ok()?;
    (i.to_string() == text).then_some(i)
}

/// Reads one part file, every value by its column: the case index, each parameter value (an
/// override literal of its key) and each summary value (a number as `sweep` writes it). Refused
/// with the file, line and column named: a last line without its newline (a part cut short),
/// a row of another width, a header that is not a part's.
/// The first line of a part: the study's fingerprint, its case count, the shard and the
/// study's design.
struct Tag {
    fingerprint: String,
    total: usize,
    shard: Shard,
    design: Design,
}

/// Reads and checks a part's first line; returns it and where the line ends.
fn read_tag(name: &str, bytes: &[u8]) -> Result<(Tag, usize), SweepError> {
    if bytes.len() as u64 > MAX_PART_BYTES {
        return Err(bad(format!(
            "{name}: larger than the limit of {} MiB for a sweep part file",
            MAX_PART_BYTES >> 20
        )));
    }
    let not_part = || {
        bad(format!(
            "{name}: not a sweep part file (its first line should be \"{PART_TAG}…\", written by \
             `space-elevator sweep --shard k/N`)"
        ))
    };
    // The first line is checked before the rest is read as text.
    let first_end = bytes
        .iter()
        .position(|&b| b == b'\n')
        .ok_or_else(not_part)?;
    let first = std::str::from_utf8(&bytes[..first_end]).map_err(|_| not_part())?;
    let rest = first.strip_prefix(PART_TAG).ok_or_else(not_part)?;
    let fields: Vec<&str> = rest.splitn(4, ", ").collect();
    let (fingerprint, total, shard, design_text) = match fields.as_slice() {
        [fp, cases, shard, design]
            if fp.len() == 16 && fp.bytes().all(|b| b.is_ascii_hexdigit()) =>
        {
            let total = cases
                .strip_prefix("cases ")
                .and_then(case_index)
                .ok_or_else(not_part)?;
            let shard = shard
                .strip_prefix("shard ")
                .and_then(|s| Shard::parse(s).ok())
                .ok_or_else(not_part)?;
            let design = design.strip_prefix("design ").ok_or_else(|| {
                bad(format!(
                    "{name}, line 1: the part does not record its study's design (written by an \
                     older space-elevator?): write the part again with `sweep --shard`"
                ))
            })?;
            (fp.to_string(), total, shard, design)
        }
        _ => return Err(not_part()),
    };
    if !(1..=MAX_CASES).contains(&total) {
        return Err(bad(format!(
            "{name}, line 1: a study has 1 to {MAX_CASES} cases, found {total}"
        )));
    }
    let design = Design::from_json(design_text).ok_or_else(|| {
        bad(format!(
            "{name}, line 1: the study's design is not one `sweep` writes (the part was edited \
             or cut?): write the part again with `sweep --shard`"
        ))
    })?;
    if design.len() != total {
        return Err(bad(format!(
            "{name}, line 1: the part's study has {} cases by its design, but the line says \
             cases {total}",
            design.len()
        )));
    }
    Ok((
        Tag {
            fingerprint,
            total,
            shard,
            design,
        },
        first_end,
    ))
}

/// Checks a part's header (line 2) against its study's design; returns where the summary
/// columns start.
fn check_header(
    name: &str,
    header: &csv::StringRecord,
    design: &Design,
) -> Result<usize, SweepError> {
    let start = match summary_start(header) {
        Some(j) if header.get(0) == Some("case") => j,
        _ => {
            return Err(bad(format!(
                "{name}, line 2: not a sweep part's header: it should be case, the parameter \
                 keys, then {}…",
                DEFAULT_COLUMNS[..3].join(", ")
            )))
        }
    };
    let keys = design.keys();
    if start != keys.len() + 1 || header.iter().skip(1).take(keys.len()).ne(keys.iter()) {
        return Err(bad(format!(
            "{name}, line 2: the header's parameter columns are not the study's parameters \
             ({})",
            keys.join(", ")
        )));
    }
    let mut seen = std::collections::BTreeSet::new();
    if let Some(dup) = header.iter().find(|c| !seen.insert(*c)) {
        return Err(bad(format!(
            "{name}, line 2: the header names the column {dup} twice"
        )));
    }
    Ok(start)
}

/// Checks one row of a part (file line `line`): its case index is a case of the study and
/// of the part's shard, its parameter values are exactly that case's, and every summary
/// value is a number as `sweep` writes it. Returns the case index.
fn check_row(
    name: &str,
    line: usize,
    (header, start): (&csv::StringRecord, usize),
    tag: &Tag,
    r: &csv::StringRecord,
) -> Result<usize, SweepError> {
    let (total, shard, design) = (tag.total, tag.shard, &tag.design);
    let at = |col: usize, what: &str| {
        bad(format!(
            "{name}, line {line}, column {} ({}): {what}, found {:?}",
            col + 1,
            &header[col],
            &r[col]
        ))
    };
    let i = case_index(&r[0]).ok_or_else(|| at(0, "expected a case index (0, 1, 2, …)"))?;
    if i >= total {
        return Err(at(
            0,
            &format!(
                "expected a case of the study's {total} (0 to {})",
                total - 1
            ),
        ));
    }
    if !shard.has(i) {
        return Err(at(
            0,
            &format!(
                "expected a case of shard {}/{} (i ≡ {} mod {})",
                shard.index, shard.count, shard.index, shard.count
            ),
        ));
    }
    // The case's parameter values regenerated from the study: exactly these, as written.
    let values = design.cases_at(&[i]).pop().expect("one case");
    for (j, v) in (1..start).zip(&values) {
        if &r[j] != v {
            return Err(at(
                j,
                &format!("expected case {i}'s value of the study, {v:?}"),
            ));
        }
    }
    for j in start..r.len() {
        if summary_value(&r[j]).is_none() {
            return Err(at(
                j,
                "expected a number as sweep writes it (e.g. 1.0665e4, NaN)",
            ));
        }
    }
    Ok(i)
}

pub(super) fn read_part(name: &str, bytes: &[u8]) -> Result<Part, SweepError> {
    let (tag, first_end) = read_tag(name, bytes)?;
    let body = std::str::from_utf8(&bytes[first_end + 1..])
        .map_err(|_| bad(format!("{name}: not a sweep part file (not UTF-8 text)")))?;
    if !body.ends_with('\n') {
        return Err(bad(format!(
            "{name}: the last line has no newline: the file was cut short (an interrupted copy \
             or write?); write the part again with `sweep --shard`"
        )));
    }
    // Line numbers of the file (the tag line is line 1).
    let line_of = |pos: Option<&csv::Position>| pos.map_or(0, |p| p.line() + 1);
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_reader(body.as_bytes());
    let mut records = rdr.records();
    let header = match records.next() {
        Some(Ok(h)) => h,
        Some(Err(e)) => return Err(bad(format!("{name}, line 2 (the header): {e}"))),
        None => return Err(bad(format!("{name}: no header line after line 1"))),
    };
    let start = check_header(name, &header, &tag.design)?;
    let mut rows = Vec::new();
    for r in records {
        let r = r.map_err(|e| {
            let what = match e.kind() {
                csv::ErrorKind::UnequalLengths { len, .. } => format!(
                    "{len} field(s), but the header has {} columns",
                    header.len()
                ),
                other => format!("{other:?}"),
            };
            bad(format!("{name}, line {}: {what}", line_of(e.position())))
        })?;
        let i = check_row(
            name,
            line_of(r.position()) as usize,
            (&header, start),
            &tag,
            &r,
        )?;
        rows.push((i, r));
    }
    Ok(Part {
        fingerprint: tag.fingerprint,
        total: tag.total,
        design: tag.design.to_json(),
        header,
        rows,
    })
}

/// Merges part files (name, bytes) into the CSV one unsharded run writes: every case of the
/// study exactly once, all parts from one study (same fingerprint, case count and header).
pub fn merge(parts: &[(String, Vec<u8>)]) -> Result<Vec<u8>, SweepError> {
    if parts.is_empty() {
        return Err(bad("sweep merge: give the part files to merge".into()));
    }
    let read: Vec<Part> = parts
        .iter()
        .map(|(n, b)| read_part(n, b))
        .collect::<Result<_, _>>()?;
    let (name0, p0) = (&parts[0].0, &read[0]);
    for ((name, _), p) in parts.iter().zip(&read).skip(1) {
        if p.fingerprint != p0.fingerprint
            || p.total != p0.total
            || p.header != p0.header
            || p.design != p0.design
        {
            return Err(bad(format!(
                "sweep merge: {name} is from another study than {name0} (grid {} with {} cases, \
                 against grid {} with {} cases): merge the parts of one sweep only",
                p.fingerprint, p.total, p0.fingerprint, p0.total
            )));
        }
    }
    let mut by_case: BTreeMap<usize, (&str, &csv::StringRecord)> = BTreeMap::new();
    for ((name, _), p) in parts.iter().zip(&read) {
        for (i, r) in &p.rows {
            if *i >= p0.total {
                return Err(bad(format!(
                    "sweep merge: {name} has case {i}, beyond the study's {} cases",
                    p0.total
                )));
            }
            if let Some((other, _)) = by_case.insert(*i, (name, r)) {
                return Err(bad(format!(
                    "sweep merge: case {i} is present twice ({other} and {name}): each case must \
                     be in exactly one part"
                )));
            }
        }
    }
    let missing: Vec<usize> = (0..p0.total).filter(|i| !by_case.contains_key(i)).collect();
    if !missing.is_empty() {
        let shown: Vec<String> = missing.iter().take(20).map(|i| i.to_string()).collect();
        return Err(bad(format!(
            "sweep merge: {} of {} case(s) missing ({}{}): merge every shard's part",
            missing.len(),
            p0.total,
            shown.join(", "),
            if missing.len() > 20 { ", …" } else { "" }
        )));
    }
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(&p0.header).expect("in-memory CSV");
    for (_, r) in by_case.values() {
        w.write_record(*r).expect("in-memory CSV");
    }
    Ok(w.into_inner().expect("in-memory CSV"))
}
