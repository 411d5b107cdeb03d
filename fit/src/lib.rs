//! Calibration of a model file to measured postures (`tendon fit`, `tendon.fit`): the values
//! of named model numbers — the `--set` names of `tendon solve` (`element.<id>.stiffness`,
//! `node.<id>.x`, `load.<node>.fy`, …) — that best reproduce measured joint torques and
//! element forces, in the weighted least-squares sense, within bounds.
//!
//! - The model: every evaluation makes the changes in the model file's text and parses it
//!   again ([`tendon_model::edit::with_values`]), so a fitted model is a valid model file
//!   and a value a file may not hold is never tried twice; each measured posture is solved
//!   by the nonlinear equilibrium, warm-started from the posture before it.
//! - The optimiser: MINPACK's Levenberg–Marquardt (the `levenberg-marquardt` crate, a port
//!   of `lmder`), on unbounded variables `θ` mapped into the bounds by
//!   `p = lo + (hi − lo)(1 + sin θ)/2` (the transformation MINUIT uses for two-sided
//!   limits, James & Roos 1975), from several starts (the first the model's own values, the
//!   rest a Halton sequence in the box); the best converged start is the answer.
//! - The Jacobian: central differences in `p` (one-sided at a bound), step
//!   `1e-6 · max(|p|, 1e-3 · (hi − lo))`, against the solver's relative tolerance 1e-11.
//! - Standard errors: `sqrt(diag(s² (JᵀJ)⁻¹))` at the optimum with `s² = Σr²/(m − n)`, the
//!   usual linearised estimate (Bates & Watts 1988, §2.3); undefined (`None`) when there are
//!   no more measurements than parameters or `JᵀJ` is singular. A value within 1e-6 of its
//!   range from a bound is flagged: its error is not a confidence interval there.

use std::fmt;

use levenberg_marquardt::LevenbergMarquardt;
use nalgebra::DVector;
use tendon_core::error::Shown;
use tendon_model::edit;
use tendon_model::{Id, Model};

mod data;
pub mod design;
mod evaluator;
pub use data::{Data, Measured, Measurement, Posture};
use evaluator::{Evaluator, Problem};

/// Why a fit could not be made: the message names the input, the value and the rule.
#[derive(Debug, Clone, PartialEq)]
pub struct FitError(pub String);

impl fmt::Display for FitError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for FitError {}

/// A model value to fit, by its `--set` name, within `[lo, hi]`, from `start` (default: the
/// model file's value, else the middle of the range).
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    pub name: String,
    pub lo: f64,
    pub hi: f64,
    pub start: Option<f64>,
}

impl Param {
    /// `NAME=LO:HI` or `NAME=LO:HI:START`, as `tendon fit --param` takes it.
    pub fn parse(arg: &str) -> Result<Param, FitError> {
        let bad = |why: &str| {
            FitError(format!(
                "--param {arg:?}: {why} (expected NAME=LO:HI or NAME=LO:HI:START)"
            ))
        };
        let (name, range) = arg.split_once('=').ok_or_else(|| bad("no '='"))?;
        let numbers: Vec<&str> = range.split(':').collect();
        if !(2..=3).contains(&numbers.len()) {
            return Err(bad("the range needs two or three numbers"));
        }
        let number = |s: &str| {
            s.trim()
                .parse::<f64>()
                .map_err(|_| bad(&format!("{s:?} is not a number")))
        };
        let p = Param {
            name: name.trim().to_string(),
            lo: number(numbers[0])?,
            hi: number(numbers[1])?,
            start: numbers.get(2).map(|s| number(s)).transpose()?,
        };
        p.check()?;
        Ok(p)
    }

    /// The bounds are finite with `lo < hi`, and a start lies within them.
    pub fn check(&self) -> Result<(), FitError> {
        let name = &self.name;
        if name.is_empty() {
            return Err(FitError("a parameter without a name".into()));
        }
        if !(self.lo.is_finite() && self.hi.is_finite()) {
            return Err(FitError(format!(
                "{name}: the bounds {}:{} must be finite",
                Shown(self.lo),
                Shown(self.hi)
            )));
        }
        if self.lo >= self.hi {
            return Err(FitError(format!(
                "{name}: the range {}:{} is empty or inverted (lo must be < hi)",
                Shown(self.lo),
                Shown(self.hi)
            )));
        }
        if let Some(s) = self.start {
            if !(self.lo <= s && s <= self.hi) {
                return Err(FitError(format!(
                    "{name}: start {} is outside {}:{}",
                    Shown(s),
                    Shown(self.lo),
                    Shown(self.hi)
                )));
            }
        }
        Ok(())
    }

    fn span(&self) -> f64 {
        self.hi - self.lo
    }

    /// `p(θ)`: the bounded value of an unbounded variable.
    pub(crate) fn value(&self, theta: f64) -> f64 {
        (self.lo + self.span() * (1.0 + theta.sin()) / 2.0).clamp(self.lo, self.hi)
    }

    /// `θ(p)`, the inverse of [`Param::value`] on `[−π/2, π/2]`.
    pub(crate) fn theta(&self, p: f64) -> f64 {
        (2.0 * (p - self.lo) / self.span() - 1.0)
            .clamp(-1.0, 1.0)
            .asin()
    }

    /// `dp/dθ`.
    fn slope(&self, theta: f64) -> f64 {
        self.span() / 2.0 * theta.cos()
    }
}

/// How to fit: the number of starts and the evaluation budget per start.
#[derive(Debug, Clone, Copy)]
pub struct Options {
    /// Starts: the model's own values first, then points of a Halton sequence in the box.
    pub starts: usize,
    /// Most Levenberg–Marquardt residual evaluations per start (`patience` × (n + 1)).
    pub patience: usize,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            starts: 3,
            patience: 100,
        }
    }
}

/// A fit's outcome.
#[derive(Debug, Clone)]
pub struct Fit {
    /// The fitted values, as the parameters were given.
    pub values: Vec<f64>,
    /// Their standard errors (`None` where undefined).
    pub standard_errors: Vec<Option<f64>>,
    /// Whether each value lies at a bound.
    pub at_bound: Vec<bool>,
    /// `sqrt(Σ w (model − measured)² / m)` over the `m` measurements.
    pub rms_residual: f64,
    /// The optimiser converged (MINPACK's tests on the step and the decrease).
    pub converged: bool,
    /// Why the best start stopped, in words.
    pub message: String,
    /// Model evaluations (every measured posture solved once), over all starts and the
    /// differences.
    pub evaluations: usize,
    /// The fitted model file's text.
    pub model_text: String,
    /// The model's value at each measurement, in [`Data::measurements`] order.
    pub fitted: Vec<f64>,
    /// The values' correlation matrix (row-major, `n × n`), where the standard errors are
    /// defined.
    pub correlations: Option<Vec<f64>>,
    /// What the user should know about this fit: values the data do not determine, a
    /// start moved into its range, as many values as measurements.
    pub warnings: Vec<String>,
}

impl Fit {
    /// `fit.json` (and `tendon.fit`'s numbers), built in one place: `{"parameters",
    /// "standard_errors", "at_bound", "rms_residual", "converged", "message",
    /// "evaluations", "correlations", "warnings"}`, the names as `params` gives them.
    pub fn to_json(&self, params: &[Param]) -> serde_json::Value {
        use serde_json::{json, Map, Value};
        let fit = self;
        let mut values = Map::new();
        let mut errors = Map::new();
        for ((p, &v), e) in params.iter().zip(&fit.values).zip(&fit.standard_errors) {
            values.insert(p.name.clone(), json!(v));
            errors.insert(p.name.clone(), e.map_or(Value::Null, |e| json!(e)));
        }
        let at_bound: Vec<&str> = params
            .iter()
            .zip(&fit.at_bound)
            .filter(|(_, b)| **b)
            .map(|(p, _)| p.name.as_str())
            .collect();
        json!({
            "parameters": values,
            "standard_errors": errors,
            "at_bound": at_bound,
            "rms_residual": fit.rms_residual,
            "converged": fit.converged,
            "message": fit.message,
            "evaluations": fit.evaluations,
            "correlations": fit.correlations.as_ref().map(|c| {
                c.chunks(params.len()).map(|row| row.to_vec()).collect::<Vec<_>>()
            }),
            "warnings": fit.warnings,
        })
    }
}

/// The fit of `params` of the model file `text` (named `file`) to `data`. Capacity: `N`
/// nodes and `E` elements, as the model is parsed for.
pub fn fit<const N: usize, const E: usize>(
    text: &str,
    file: &str,
    params: &[Param],
    data: &Data,
    options: Options,
) -> Result<Fit, FitError> {
    if params.is_empty() {
        return Err(FitError("nothing to fit: no value to fit was given".into()));
    }
    for (i, p) in params.iter().enumerate() {
        p.check()?;
        if params[..i].iter().any(|q| q.name == p.name) {
            return Err(FitError(format!("{}: named twice", p.name)));
        }
    }
    if options.starts == 0 {
        return Err(FitError("starts must be at least 1".into()));
    }
    if options.starts > MAX_STARTS {
        return Err(FitError(format!(
            "starts = {} is more than {MAX_STARTS}",
            options.starts
        )));
    }
    let (m, n) = (data.measurements().len(), params.len());
    if m < n {
        return Err(FitError(format!(
            "{m} measured values cannot determine {n} model values: measure more, or fit fewer"
        )));
    }
    let mut warnings = Vec::new();
    if m == n {
        warnings.push(format!(
            "as many measured values as fitted ones ({m}): the fit passes through the data and no standard error is defined"
        ));
    }
    // Each bound must be a value the model file may hold: an optimiser should never have
    // to discover that a stiffness must be positive.
    for p in params {
        for (end, v) in [("LO", p.lo), ("HI", p.hi)] {
            edit::with_values(text, file, &[(p.name.as_str(), v)], N, E).map_err(|e| {
                FitError(format!(
                    "{}: the range's {end} = {} is refused: {e}",
                    p.name,
                    Shown(v)
                ))
            })?;
        }
    }
    let model = Evaluator::<N, E>::new(text, file, params, data)?;
    let mut first = Vec::with_capacity(n);
    for p in params {
        let own = edit::value_of(text, file, &p.name).map_err(|e| FitError(e.to_string()))?;
        let start = p.start.or(own).unwrap_or((p.lo + p.hi) / 2.0);
        let inside = start.clamp(p.lo, p.hi);
        if inside != start {
            warnings.push(format!(
                "{}: the model's value {} is outside {}:{}; the fit starts from {}",
                p.name,
                Shown(start),
                Shown(p.lo),
                Shown(p.hi),
                Shown(inside)
            ));
        }
        first.push(inside);
    }
    // The model's own values must solve: otherwise the data or the model is wrong, and no
    // optimiser should be blamed for it.
    model.outputs(&first)?;

    let mut best: Option<(f64, bool, Vec<f64>, String)> = None;
    for k in 0..options.starts {
        let start: Vec<f64> = if k == 0 {
            first.clone()
        } else {
            params
                .iter()
                .enumerate()
                .map(|(i, p)| p.lo + p.span() * halton(k, PRIMES[i % PRIMES.len()]))
                .collect()
        };
        let problem = Problem {
            model: &model,
            theta: DVector::from_iterator(
                params.len(),
                params.iter().zip(&start).map(|(p, &v)| p.theta(v)),
            ),
        };
        let (solved, report) = LevenbergMarquardt::new()
            .with_patience(options.patience)
            .minimize(problem);
        let values = model.values(&solved.theta);
        let Ok(r) = model.residuals(&values) else {
            continue;
        };
        let ssr = r.norm_squared();
        let ok = report.termination.was_successful();
        let better = match &best {
            None => true,
            Some((b, b_ok, ..)) => (ok && !b_ok) || (ok == *b_ok && ssr < *b),
        };
        if better {
            best = Some((ssr, ok, values, termination(&report.termination)));
        }
    }
    let (ssr, converged, values, message) = best.ok_or_else(|| {
        FitError("no start reached a model that solves every measured posture".into())
    })?;
    let (standard_errors, correlations, fitted, reach) = model.errors(&values, ssr)?;
    let widest = reach.iter().cloned().fold(0.0, f64::max);
    for (((p, e), v), r) in params.iter().zip(&standard_errors).zip(&values).zip(&reach) {
        // Over its whole range it moves the measured values a millionth of what the most
        // telling value does: exact data fit it as well anywhere.
        if *r <= 1e-6 * widest {
            warnings.push(format!(
                "{}: the measured values hardly depend on it (over its range it changes them by {} of what the value that changes them most does; fitted {}): measure what it changes, or fix it",
                p.name,
                Shown(r / widest),
                Shown(*v)
            ));
            continue;
        }
        if let Some(e) = e {
            if *e > p.span() {
                warnings.push(format!(
                    "{}: the data hardly determine it (standard error {} over a range of {}; fitted {}): measure what it changes, or fix it",
                    p.name,
                    Shown(*e),
                    Shown(p.span()),
                    Shown(*v)
                ));
            }
        }
    }
    let at_bound = params
        .iter()
        .zip(&values)
        .map(|(p, &v)| (v - p.lo).min(p.hi - v) <= 1e-6 * p.span())
        .collect();
    let changes: Vec<(&str, f64)> = params
        .iter()
        .map(|p| p.name.as_str())
        .zip(values.iter().copied())
        .collect();
    let (_, model_text) =
        edit::with_values(text, file, &changes, N, E).map_err(|e| FitError(e.to_string()))?;
    // The file keeps its comments; the first line says which numbers the fit set.
    let model_text = format!(
        "# Fitted by `tendon fit` to {} measured values (rms residual {:.3e}): {}. Comments below describe the model before the fit.\n{model_text}",
        data.measurements().len(),
        (ssr / data.measurements().len() as f64).sqrt(),
        changes.iter().map(|(n, v)| format!("{n} = {}", Shown(*v))).collect::<Vec<_>>().join(", ")
    );
    Ok(Fit {
        values,
        standard_errors,
        at_bound,
        rms_residual: (ssr / data.measurements().len() as f64).sqrt(),
        converged,
        message,
        evaluations: model.evaluations.get(),
        model_text,
        fitted,
        correlations,
        warnings,
    })
}

/// Most starts a fit takes (each runs a whole Levenberg–Marquardt minimisation).
pub const MAX_STARTS: usize = 1000;

/// Bases of the Halton sequence, one per parameter.
pub(crate) const PRIMES: [usize; 12] = [2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37];

/// Element `k ≥ 1` of the van der Corput sequence in base `b`, in (0, 1).
pub(crate) fn halton(mut k: usize, b: usize) -> f64 {
    let (mut f, mut x) = (1.0, 0.0);
    while k > 0 {
        f /= b as f64;
        x += f * (k % b) as f64;
        k /= b;
    }
    x
}

fn termination(t: &levenberg_marquardt::TerminationReason) -> String {
    use levenberg_marquardt::TerminationReason as T;
    match t {
        T::ResidualsZero => "the model reproduces the data exactly".into(),
        T::Converged {
            ftol: true,
            xtol: true,
        } => "converged: neither the sum of squares nor the values change any more".into(),
        T::Converged { ftol: true, .. } => {
            "converged: the sum of squares no longer decreases".into()
        }
        T::Converged { .. } => "converged: the values no longer change".into(),
        T::Orthogonal => "converged: the residuals are orthogonal to the Jacobian".into(),
        T::LostPatience => {
            "stopped: the evaluation budget of a start ran out before convergence".into()
        }
        T::NoImprovementPossible(why) => format!("stopped: no improvement possible ({why})"),
        T::Numerical(why) => format!("stopped: a model evaluation failed ({why})"),
        other => format!("stopped: {other:?}"),
    }
}

/// A joint's or an element's id as a message shows it.
fn shown_id(id: &Id) -> String {
    format!("\"{}\"", id.text())
}

/// The model's joints, for messages.
pub(crate) fn joint_list(model: &Model) -> String {
    model
        .ids
        .joints
        .iter()
        .map(shown_id)
        .collect::<Vec<_>>()
        .join(", ")
}

/// The model's elements, for messages.
pub(crate) fn element_list(model: &Model) -> String {
    model
        .ids
        .elements
        .iter()
        .map(shown_id)
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_box_map_is_onto_the_bounds_and_inverts() {
        let p = Param::parse("element.t.stiffness=100:300").unwrap();
        assert_eq!(
            (
                p.value(-std::f64::consts::FRAC_PI_2),
                p.value(std::f64::consts::FRAC_PI_2)
            ),
            (100.0, 300.0)
        );
        for v in [100.0, 137.5, 200.0, 299.0, 300.0] {
            assert!((p.value(p.theta(v)) - v).abs() < 1e-9, "{v}");
        }
        // dp/dθ against a central difference.
        for t in [-1.2, -0.3, 0.0, 0.8] {
            let h = 1e-6;
            let fd = (p.value(t + h) - p.value(t - h)) / (2.0 * h);
            assert!(
                (p.slope(t) - fd).abs() < 1e-6,
                "{t}: {} vs {fd}",
                p.slope(t)
            );
        }
    }

    #[test]
    fn halton_points_are_the_van_der_corput_radical_inverses() {
        let base2: Vec<f64> = (1..=6).map(|k| halton(k, 2)).collect();
        assert_eq!(base2, [0.5, 0.25, 0.75, 0.125, 0.625, 0.375]);
        let base3: Vec<f64> = (1..=4).map(|k| halton(k, 3)).collect();
        for (a, b) in base3
            .iter()
            .zip([1.0 / 3.0, 2.0 / 3.0, 1.0 / 9.0, 4.0 / 9.0])
        {
            assert!((a - b).abs() < 1e-15);
        }
    }

    #[test]
    fn a_param_is_read_with_an_optional_start_and_refused_by_rule() {
        let p = Param::parse(" node.a.x = -1.5 : 2 : 0.25 ").unwrap();
        assert_eq!(
            (p.name.as_str(), p.lo, p.hi, p.start),
            ("node.a.x", -1.5, 2.0, Some(0.25))
        );
        for (arg, says) in [
            ("x", "no '='"),
            ("x=1", "two or three numbers"),
            ("x=1:2:3:4", "two or three numbers"),
            ("x=a:2", "\"a\" is not a number"),
            ("x=2:1", "empty or inverted"),
            ("x=1:inf", "must be finite"),
            ("x=1:2:5", "start 5 is outside 1:2"),
            ("=1:2", "without a name"),
        ] {
            let e = Param::parse(arg).unwrap_err().0;
            assert!(e.contains(says), "{arg}: {e}");
        }
    }
}
