//! A study's design: a grid of listed values or a random or Latin-hypercube sample of
//! ranges, case i a pure function of the design and i.

use super::*;

/// How a sample is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sampling {
    /// Independent uniform draws.
    Random,
    /// One draw in each of N equal strata of every range, the strata shuffled per parameter.
    LatinHypercube,
}

/// A sampled parameter: real values uniform in [lo, hi) (`key=lo..hi`), or integers uniform
/// in lo..=hi (`key=lo..=hi`, integer bounds).
#[derive(Debug, Clone, PartialEq)]
pub struct Range {
    pub key: String,
    pub lo: f64,
    pub hi: f64,
    pub integer: bool,
}

/// The cases of a study.
#[derive(Debug, Clone, PartialEq)]
pub enum Design {
    /// (key, values as written): the Cartesian product, the last key varying fastest.
    Grid(Vec<(String, Vec<String>)>),
    Sample {
        sampling: Sampling,
        n: usize,
        seed: u64,
        ranges: Vec<Range>,
    },
}

impl Design {
    /// The design from `--param` texts: `key=v1,v2,…` for a grid (`sample` None), `key=lo..hi`
    /// or `key=lo..=hi` for a sample of `sample = Some((sampling, n, seed))`.
    pub fn parse(
        params: &[String],
        sample: Option<(Sampling, usize, u64)>,
    ) -> Result<Self, SweepError> {
        if params.is_empty() {
            return Err(bad(
                "--param: give at least one parameter (key=v1,v2,… for a grid, key=lo..hi with --sample)".into(),
            ));
        }
        let mut keys: Vec<String> = Vec::new();
        let mut pairs = Vec::new();
        for p in params {
            let (key, values) = p.split_once('=').ok_or_else(|| {
                bad(format!(
                    "--param {p}: expected key.path=v1,v2,… (or key.path=lo..hi with --sample)"
                ))
            })?;
            let key = key.trim().to_string();
            if key.is_empty() {
                return Err(bad(format!("--param {p}: empty key")));
            }
            if keys.contains(&key) {
                return Err(bad(format!(
                    "--param {key} is given twice: give each key once, with all its values \
                     (--param {key}=v1,v2,…)"
                )));
            }
            keys.push(key.clone());
            pairs.push((key, values.trim().to_string()));
        }
        match sample {
            None => {
                let mut axes = Vec::new();
                for (key, values) in pairs {
                    if values.contains("..") {
                        return Err(bad(format!(
                            "--param {key}={values}: a range is sampled, not listed: add --sample N \
                             (and --seed S), or list values key=v1,v2,…"
                        )));
                    }
                    let values: Vec<String> =
                        values.split(',').map(|v| v.trim().to_string()).collect();
                    if values.iter().any(String::is_empty) {
                        return Err(bad(format!("--param {key}: empty value")));
                    }
                    axes.push((key, values));
                }
                let n = axes
                    .iter()
                    .try_fold(1usize, |n, (_, v)| n.checked_mul(v.len()))
                    .filter(|&n| n <= MAX_CASES);
                if n.is_none() {
                    return Err(bad(format!(
                        "--param: the product of the value counts ({}) exceeds {MAX_CASES} cases",
                        axes.iter()
                            .map(|(_, v)| v.len().to_string())
                            .collect::<Vec<_>>()
                            .join(" × ")
                    )));
                }
                Ok(Design::Grid(axes))
            }
            Some((sampling, n, seed)) => {
                if !(1..=MAX_CASES).contains(&n) {
                    return Err(bad(format!(
                        "--sample must be in [1, {MAX_CASES}] (cases), found {n}"
                    )));
                }
                let ranges = pairs
                    .into_iter()
                    .map(|(key, text)| parse_range(&key, &text))
                    .collect::<Result<_, _>>()?;
                Ok(Design::Sample {
                    sampling,
                    n,
                    seed,
                    ranges,
                })
            }
        }
    }

    /// The parameter keys, in column order.
    pub fn keys(&self) -> Vec<String> {
        match self {
            Design::Grid(axes) => axes.iter().map(|(k, _)| k.clone()).collect(),
            Design::Sample { ranges, .. } => ranges.iter().map(|r| r.key.clone()).collect(),
        }
    }

    /// Number of cases.
    pub fn len(&self) -> usize {
        match self {
            Design::Grid(axes) => axes.iter().map(|(_, v)| v.len()).product(),
            Design::Sample { n, .. } => *n,
        }
    }

    /// Whether the design has no case (never, once parsed).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Every case's parameter values as override literals, case i at index i: a pure function
    /// of the design (and, for a sample, its seed).
    pub fn cases(&self) -> Vec<Vec<String>> {
        self.cases_at(&(0..self.len()).collect::<Vec<_>>())
    }

    /// The parameter values of the cases `indices` (each below [`Design::len`]), as
    /// [`Design::cases`] has them.
    pub fn cases_at(&self, indices: &[usize]) -> Vec<Vec<String>> {
        match self {
            Design::Grid(axes) => indices
                .iter()
                .map(|&i| {
                    let mut rest = i;
                    let mut values = vec![String::new(); axes.len()];
                    for (j, (_, v)) in axes.iter().enumerate().rev() {
                        values[j] = v[rest % v.len()].clone();
                        rest /= v.len();
                    }
                    values
                })
                .collect(),
            Design::Sample {
                sampling,
                n,
                seed,
                ranges,
            } => {
                let strata: Vec<Vec<usize>> = match sampling {
                    Sampling::Random => Vec::new(),
                    Sampling::LatinHypercube => (0..ranges.len())
                        .map(|j| permutation(*n, mix(*seed, u64::MAX, j as u64)))
                        .collect(),
                };
                indices
                    .iter()
                    .map(|&i| {
                        ranges
                            .iter()
                            .enumerate()
                            .map(|(j, r)| {
                                let u = unit(mix(*seed, i as u64, j as u64));
                                let x = match sampling {
                                    Sampling::Random => u,
                                    Sampling::LatinHypercube => {
                                        (strata[j][i] as f64 + u) / *n as f64
                                    }
                                };
                                r.value(x)
                            })
                            .collect()
                    })
                    .collect()
            }
        }
    }

    /// The design as `--param` texts and the sample (sampling, n, seed), which
    /// [`Design::parse`] reads back into this design: real bounds as `{:e}` writes them (the
    /// shortest text that reads back as the same number).
    pub(super) fn params(&self) -> (Vec<String>, Option<(Sampling, usize, u64)>) {
        match self {
            Design::Grid(axes) => (
                axes.iter()
                    .map(|(k, v)| format!("{k}={}", v.join(",")))
                    .collect(),
                None,
            ),
            Design::Sample {
                sampling,
                n,
                seed,
                ranges,
            } => (
                ranges
                    .iter()
                    .map(|r| {
                        if r.integer {
                            format!("{}={}..={}", r.key, r.lo as i64, r.hi as i64)
                        } else {
                            format!("{}={:e}..{:e}", r.key, r.lo, r.hi)
                        }
                    })
                    .collect(),
                Some((*sampling, *n, *seed)),
            ),
        }
    }

    /// The design as one line of JSON, recorded in a part file's first line so that
    /// `sweep merge` regenerates every case's parameter values ([`Design::from_json`]).
    pub fn to_json(&self) -> String {
        let (params, sample) = self.params();
        let sample = sample.map(|(sampling, n, seed)| {
            serde_json::json!({
                "sampling": match sampling {
                    Sampling::Random => "random",
                    Sampling::LatinHypercube => "latin-hypercube",
                },
                "n": n,
                "seed": seed,
            })
        });
        serde_json::json!({ "params": params, "sample": sample }).to_string()
    }

    /// The design [`Design::to_json`] wrote, checked as `--param` is (None: not one).
    pub fn from_json(text: &str) -> Option<Self> {
        let v: serde_json::Value = serde_json::from_str(text).ok()?;
        let params: Vec<String> = v
            .get("params")?
            .as_array()?
            .iter()
            .map(|p| p.as_str().map(str::to_string))
            .collect::<Option<_>>()?;
        let sample = match v.get("sample")? {
            serde_json::Value::Null => None,
            s => {
                let sampling = match s.get("sampling")?.as_str()? {
                    "random" => Sampling::Random,
                    "latin-hypercube" => Sampling::LatinHypercube,
                    _ => return None,
                };
                let n = usize::try_from(s.get("n")?.as_u64()?).ok()?;
                Some((sampling, n, s.get("seed")?.as_u64()?))
            }
        };
        let d = Design::parse(&params, sample).ok()?;
        // Only a design's own text: what reads back must write the same.
        (d.params() == (params, sample)).then_some(d)
    }

    /// The design as one line of text (part of the study's fingerprint).
    pub(super) fn canonical(&self) -> String {
        match self {
            Design::Grid(axes) => axes
                .iter()
                .map(|(k, v)| format!("{k}={}", v.join(",")))
                .collect::<Vec<_>>()
                .join(";"),
            Design::Sample {
                sampling,
                n,
                seed,
                ranges,
            } => format!(
                "{sampling:?} n={n} seed={seed} {}",
                ranges
                    .iter()
                    .map(|r| format!(
                        "{}={:e}..{}{:e}",
                        r.key,
                        r.lo,
                        if r.integer { "=" } else { "" },
                        r.hi
                    ))
                    .collect::<Vec<_>>()
                    .join(";")
            ),
        }
    }
}

pub(super) fn parse_range(key: &str, text: &str) -> Result<Range, SweepError> {
    let need = || {
        bad(format!(
            "--param {key}={text}: --sample needs a range for every parameter, key=lo..hi \
             (real, uniform in [lo, hi)) or key=lo..=hi (integers, uniform in lo..=hi)"
        ))
    };
    let (lo, hi, integer) = match text.split_once("..") {
        Some((lo, hi)) => match hi.strip_prefix('=') {
            Some(hi) => (lo.trim(), hi.trim(), true),
            None => (lo.trim(), hi.trim(), false),
        },
        None => return Err(need()),
    };
    if integer {
        let (a, b) = match (lo.parse::<i64>(), hi.parse::<i64>()) {
            (Ok(a), Ok(b)) => (a, b),
            _ => {
                return Err(bad(format!(
                    "--param {key}={text}: lo..=hi is an integer range, found bounds that are not \
                     integers (write lo..hi for real values)"
                )))
            }
        };
        if a > b {
            return Err(bad(format!(
                "--param {key}={text}: lo must be ≤ hi, found {a} > {b}"
            )));
        }
        return Ok(Range {
            key: key.into(),
            lo: a as f64,
            hi: b as f64,
            integer: true,
        });
    }
    let bound = |which: &str, t: &str| match t.parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        Ok(_) => Err(bad(format!(
            "--param {key}={text}: the range's {which} bound must be a finite number, found {t}"
        ))),
        Err(_) => Err(bad(format!(
            "--param {key}={text}: the range's {which} bound {t:?} is not a number (key=lo..hi, \
             real, uniform in [lo, hi))"
        ))),
    };
    let (a, b) = (bound("lower", lo)?, bound("upper", hi)?);
    if a >= b {
        return Err(bad(format!(
            "--param {key}={text}: lo must be < hi, found {} ≥ {}",
            crate::check::show(a),
            crate::check::show(b)
        )));
    }
    Ok(Range {
        key: key.into(),
        lo: a,
        hi: b,
        integer: false,
    })
}

impl Range {
    /// The value at x in [0, 1) of the range, as an override literal.
    pub(super) fn value(&self, x: f64) -> String {
        if self.integer {
            let span = self.hi - self.lo + 1.0;
            let v = (self.lo + (x * span).floor()).min(self.hi);
            format!("{}", v as i64)
        } else {
            format!("{:e}", self.lo + (self.hi - self.lo) * x)
        }
    }
}

/// SplitMix64's output function.
pub(super) fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A 64-bit hash of (seed, case, parameter).
pub(super) fn mix(seed: u64, i: u64, j: u64) -> u64 {
    splitmix(splitmix(splitmix(seed) ^ i) ^ j.wrapping_mul(0xD6E8_FEB8_6659_FD93))
}

/// The top 53 bits as a float in [0, 1).
pub(super) fn unit(bits: u64) -> f64 {
    (bits >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// A Fisher–Yates shuffle of 0..n driven by SplitMix64 from `state`.
pub(super) fn permutation(n: usize, mut state: u64) -> Vec<usize> {
    let mut p: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        state = splitmix(state);
        let j = ((state as u128 * (i as u128 + 1)) >> 64) as usize;
        p.swap(i, j);
    }
    p
}

/// FNV-1a, 64 bits.
pub(super) fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}
