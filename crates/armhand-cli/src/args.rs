//! Value parsers of the command-line options that take numbers: each reads the value as
//! written (a negative one included, so that `--every -1` is an error naming the option
//! and its bound rather than clap's "unexpected argument '-1'"), then checks its range.
//!
//! Every numeric option is declared with `allow_hyphen_values = true` and one of these
//! parsers; clap then prints `invalid value '-1' for '--every <EVERY>': …` with the bound,
//! and exits 2.

/// Most worker threads `--threads` accepts (every command that takes it).
pub const MAX_THREADS: u64 = 256;

/// A whole number in `LO ..= HI`, read as written: `-1` or `1e3` gets a message with the
/// bound, not a parse error.
pub fn whole<const LO: u64, const HI: u64>(s: &str) -> Result<u64, String> {
    let t = s.trim();
    let bound = || {
        if HI == u64::MAX {
            format!("a whole number ≥ {LO}")
        } else {
            format!("a whole number in {LO} ..= {HI}")
        }
    };
    match t.parse::<i128>() {
        Ok(v) if v < LO as i128 || v > HI as i128 => {
            Err(format!("{v} is out of range: must be {}", bound()))
        }
        Ok(v) => Ok(v as u64),
        Err(_)
            if !t.is_empty()
                && t.trim_start_matches(['-', '+'])
                    .bytes()
                    .all(|b| b.is_ascii_digit()) =>
        {
            Err(format!("`{t}` is out of range: must be {}", bound()))
        }
        Err(_) => Err(format!("`{t}` is not a whole number: must be {}", bound())),
    }
}

/// A whole number in `LO ..= HI` as a `usize`.
pub fn whole_usize<const LO: u64, const HI: u64>(s: &str) -> Result<usize, String> {
    let v = whole::<LO, HI>(s)?;
    usize::try_from(v).map_err(|_| format!("{v} is out of range on this machine"))
}

/// A seed: any whole number in `0 ..= 2^64 − 1` (a negative one is refused with the bound).
pub fn seed(s: &str) -> Result<u64, String> {
    whole::<0, { u64::MAX }>(s)
}

/// `--threads`: `1 ..= 256`.
pub fn threads(s: &str) -> Result<usize, String> {
    let t = s.trim();
    match whole::<1, MAX_THREADS>(t) {
        Ok(v) => Ok(v as usize),
        Err(_) => Err(match t.parse::<i128>() {
            Ok(0) => "--threads must be at least 1".into(),
            Ok(v) if v > MAX_THREADS as i128 => {
                format!("--threads {v}: at most {MAX_THREADS} worker threads are accepted")
            }
            _ => format!("--threads {t}: must be a whole number in 1 ..= {MAX_THREADS}"),
        }),
    }
}

/// A lane width of `sweep --lanes`: one of [`armhand::numerics::lanes::SUPPORTED_WIDTHS`].
pub fn lanes(s: &str) -> Result<usize, String> {
    let t = s.trim();
    match t.parse::<usize>() {
        Ok(v) if armhand::numerics::lanes::SUPPORTED_WIDTHS.contains(&v) => Ok(v),
        _ => Err(format!(
            "--lanes {t}: must be one of {:?} (samples run side by side)",
            armhand::numerics::lanes::SUPPORTED_WIDTHS
        )),
    }
}

/// A finite real number (its range is the setting's own check, which names the bound).
pub fn real(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(v) => Err(format!("{v} is not finite: a finite number is needed")),
        Err(_) => Err(format!("`{}` is not a number", s.trim())),
    }
}

/// A real number in `[0, 1)` (a significance level; 0 switches the test off).
pub fn level_or_zero(s: &str) -> Result<f64, String> {
    let v = real(s)?;
    if (0.0..1.0).contains(&v) {
        Ok(v)
    } else {
        Err(format!(
            "{v} is out of range: must lie in [0, 1) (0 switches the test off)"
        ))
    }
}

/// A real number in `(0, 1)` (a significance level).
pub fn level(s: &str) -> Result<f64, String> {
    let v = real(s)?;
    if v > 0.0 && v < 1.0 {
        Ok(v)
    } else {
        Err(format!("{v} is out of range: must lie in (0, 1)"))
    }
}

/// A real number in `[0, 1]` (a quantile).
pub fn fraction(s: &str) -> Result<f64, String> {
    let v = real(s)?;
    if (0.0..=1.0).contains(&v) {
        Ok(v)
    } else {
        Err(format!("{v} is out of range: must lie in [0, 1]"))
    }
}

/// A positive duration in seconds, at most a year (`check --budget`).
pub fn seconds(s: &str) -> Result<f64, String> {
    let v = real(s)?;
    if v > 0.0 && v <= 3.2e7 {
        Ok(v)
    } else {
        Err(format!(
            "{v} is out of range: must be a number of seconds in (0, 3.2e7]"
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn negative_and_huge_values_name_the_bound() {
        assert_eq!(whole::<1, { u64::MAX }>("3"), Ok(3));
        assert!(whole::<1, { u64::MAX }>("-1").unwrap_err().contains("≥ 1"));
        assert!(whole::<1, 10>("11").unwrap_err().contains("1 ..= 10"));
        assert!(whole::<0, 10>("99999999999999999999999999999999999999999")
            .unwrap_err()
            .contains("out of range"));
        assert!(whole::<0, 10>("x")
            .unwrap_err()
            .contains("not a whole number"));
        assert!(seed("-3").unwrap_err().contains("out of range"));
        assert_eq!(seed("18446744073709551615"), Ok(u64::MAX));
        assert!(threads("257").unwrap_err().contains("256"));
        assert!(level_or_zero("-1").unwrap_err().contains("[0, 1)"));
        assert!(real("nan").is_err());
    }
}
