//! The measured muscle table of the thesis sweep (`tendon thesis-sweep --muscle-csv`, docs/cli.md; `tendon.thesis_sweep(muscle_table=…)`): a header line, then rows
//! `toe1_angle_deg,torque`. Every rejection names the file, the line and the value.

use std::fmt;
use std::path::Path;

use crate::quoted;
use tendon_core::pchip::Pchip;

/// Most rows a table may have (the interpolant is stored in fixed arrays).
pub const MAX_ROWS: usize = 1024;

/// The interpolant the CLI uses.
pub type MuscleCurve = Pchip<f64, MAX_ROWS>;

/// The built-in table used when no `--muscle-csv` is given. ILLUSTRATIVE ONLY: the
/// thesis' measured data (ChickenFits.mat) are not published. Its shape follows the
/// prose of seed §3.3.1 (peak at −15° extension, minimum at 30° flexion) with
/// magnitudes inside the 0–120 mNm axes of Figure 3.3.1.
pub const ILLUSTRATIVE_TABLE: &str = include_str!("../../models/thesis/muscle_illustrative.csv");

/// Why a muscle table was refused.
#[derive(Debug)]
pub struct TableError {
    /// The file as the caller named it.
    pub file: String,
    /// 1-based line, 0 for the whole file.
    pub line: usize,
    /// What is wrong: the value and the rule it breaks.
    pub message: String,
}

impl fmt::Display for TableError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line == 0 {
            write!(f, "{}: {}", self.file, self.message)
        } else {
            write!(f, "{}:{}: {}", self.file, self.line, self.message)
        }
    }
}

/// Reads and validates a table from `path`.
pub fn read(path: &Path) -> Result<MuscleCurve, TableError> {
    let file = path.display().to_string();
    let text = crate::read_text_file(path, &file).map_err(|e| TableError {
        file: e.file,
        line: 0,
        message: e.message,
    })?;
    parse(&text, &file)
}

/// `text` as a message may quote it: a short excerpt in a file whose header is the
/// documented `toe1_angle_deg,torque`, nothing of any other file (it may be anything).
fn echo(text: &str, recognised: bool) -> String {
    if recognised {
        format!(" {}", quoted(text))
    } else {
        String::new()
    }
}

fn number(
    field: &str,
    raw: &str,
    file: &str,
    line: usize,
    recognised: bool,
) -> Result<f64, TableError> {
    let err = |what: &str| TableError {
        file: file.to_string(),
        line,
        message: format!("{field}{} {what}", echo(raw, recognised)),
    };
    let v: f64 = raw.trim().parse().map_err(|_| err("is not a number"))?;
    if !v.is_finite() {
        return Err(err("is not a finite number"));
    }
    Ok(v)
}

/// Parses the CSV text; `file` names it in errors.
pub fn parse(text: &str, file: &str) -> Result<MuscleCurve, TableError> {
    let mut angles: Vec<f64> = Vec::new();
    let mut torques: Vec<f64> = Vec::new();
    let mut header_seen = false;
    let mut recognised = false;
    let mut last_line = 0;
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let content = raw.trim();
        if content.is_empty() || content.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = content.split(',').collect();
        if !header_seen {
            header_seen = true;
            recognised = fields.len() == 2
                && fields[0].trim() == "toe1_angle_deg"
                && fields[1].trim() == "torque";
            if fields.len() != 2 {
                return Err(TableError {
                    file: file.to_string(),
                    line,
                    message: format!("expected a header line of 2 fields (toe1_angle_deg,torque), found {}: not a muscle table", fields.len()),
                });
            }
            if fields.iter().all(|f| f.trim().parse::<f64>().is_ok()) {
                return Err(TableError {
                    file: file.to_string(),
                    line,
                    message: "expected a header line (toe1_angle_deg,torque), found two numbers"
                        .to_string(),
                });
            }
            continue;
        }
        if fields.len() != 2 {
            return Err(TableError {
                file: file.to_string(),
                line,
                message: format!(
                    "expected 2 fields (toe1_angle_deg,torque), found {}{}",
                    fields.len(),
                    if recognised {
                        format!(" in {}", quoted(content))
                    } else {
                        String::new()
                    }
                ),
            });
        }
        let angle = number("toe1_angle_deg", fields[0], file, line, recognised)?;
        let torque = number("torque", fields[1], file, line, recognised)?;
        if let Some(&prev) = angles.last() {
            if !(angle > prev) {
                return Err(TableError {
                    file: file.to_string(),
                    line,
                    message: format!("toe1_angle_deg {angle} does not increase (previous row: {prev}); angles must increase strictly"),
                });
            }
        }
        if angles.len() == MAX_ROWS {
            return Err(TableError {
                file: file.to_string(),
                line,
                message: format!("more than {MAX_ROWS} rows (the compiled limit)"),
            });
        }
        angles.push(angle);
        torques.push(torque);
        last_line = line;
    }
    if angles.len() < 2 {
        return Err(TableError {
            file: file.to_string(),
            line: last_line,
            message: format!(
                "has {} data row(s); at least 2 are needed for interpolation",
                angles.len()
            ),
        });
    }
    Pchip::with_names(&angles, &torques, "toe1_angle_deg", "torque").map_err(|e| TableError {
        file: file.to_string(),
        line: 0,
        message: e.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn illustrative_table_parses() {
        let c = parse(ILLUSTRATIVE_TABLE, "builtin").unwrap();
        assert_eq!(c.len(), 7);
        assert!((c.eval(-15.0) - 95.0).abs() < 1e-12);
    }

    #[test]
    fn errors_name_line_and_value() {
        let e = parse("toe1_angle_deg,torque\n0,1\n1,x\n", "m.csv").unwrap_err();
        assert_eq!(e.line, 3);
        assert!(
            e.to_string().contains("m.csv:3") && e.to_string().contains("\"x\""),
            "{e}"
        );
        // Another header: the file may be anything, so the value is not quoted.
        let e = parse("a,b\n0,1\n1,x\n", "m.csv").unwrap_err();
        assert!(
            e.to_string().contains("m.csv:3") && !e.to_string().contains("\"x\""),
            "{e}"
        );
        let e = parse("a,b\n0,1\n0,2\n", "m.csv").unwrap_err();
        assert_eq!(e.line, 3);
        let e = parse("toe1_angle_deg,torque\n0,1\n1,NaN\n", "m.csv").unwrap_err();
        assert!(e.to_string().contains("NaN"), "{e}");
        let e = parse("a,b\n0,1\n", "m.csv").unwrap_err();
        assert!(e.to_string().contains("at least 2"), "{e}");
        let e = parse("0,1\n1,2\n2,3\n", "m.csv").unwrap_err();
        assert_eq!(e.line, 1);
        let e = parse("a,b\n0,1,2\n", "m.csv").unwrap_err();
        assert!(e.to_string().contains("2 fields"), "{e}");
    }
}

/// What a table narrower than the thesis sweep's Toe1 angles (−30…60°) does to it, if
/// anything: outside its rows the force is its end cubics' extrapolation (as Octave's
/// `pchip`), which can turn negative. `None` when the table spans the sweep.
pub fn extrapolation_warning(curve: &MuscleCurve) -> Option<String> {
    use tendon_core::thesis;
    let (lo, hi) = curve.domain();
    let angles =
        (0..thesis::SWEEP_POINTS).map(|i| thesis::toe1_angle_deg(thesis::muscle_length::<f64>(i)));
    let (first, last) = (
        thesis::toe1_angle_deg(thesis::muscle_length::<f64>(0)),
        thesis::toe1_angle_deg(thesis::muscle_length::<f64>(thesis::SWEEP_POINTS - 1)),
    );
    if lo <= first && hi >= last {
        return None;
    }
    let (at, least) = angles
        .map(|a| (a, curve.eval(a)))
        .fold((first, f64::INFINITY), |m, p| if p.1 < m.1 { p } else { m });
    let negative = if least < 0.0 {
        format!(
            "; the extrapolated torque falls to {least:.3} at {at:.1}° (a muscle force below zero)"
        )
    } else {
        String::new()
    };
    Some(format!(
        "the muscle table spans {lo}…{hi}°, the sweep {first}…{last}°: outside the table the torque is extrapolated{negative}"
    ))
}

#[cfg(test)]
mod extrapolation_tests {
    use super::*;

    #[test]
    fn a_table_spanning_the_sweep_gives_no_warning() {
        let curve = parse(ILLUSTRATIVE_TABLE, "t").unwrap();
        assert_eq!(extrapolation_warning(&curve), None);
    }

    /// Rows −10…20°: SciPy's `PchipInterpolator` of these rows, extrapolated at the
    /// sweep's angles, is least at 40° with −20.0; the warning says the span and that.
    #[test]
    fn a_narrow_table_is_named_with_its_negative_extrapolation() {
        let curve = parse("a,t\n-10,60\n0,80\n10,70\n20,40\n", "t").unwrap();
        let w = extrapolation_warning(&curve).unwrap();
        assert!(
            w.starts_with("the muscle table spans -10…20°, the sweep -30…60°"),
            "{w}"
        );
        assert!(
            w.ends_with("falls to -20.000 at 40.0° (a muscle force below zero)"),
            "{w}"
        );
        let wide = parse("a,t\n-30,60\n0,80\n60,40\n", "t").unwrap();
        assert_eq!(extrapolation_warning(&wide), None);
        let short_end = parse("a,t\n-30,60\n0,80\n59,40\n", "t").unwrap();
        assert!(extrapolation_warning(&short_end).is_some());
    }
}
