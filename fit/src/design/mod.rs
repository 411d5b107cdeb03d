//! Implant and surgical design (`tendon design`, `tendon.design`): the values of named model
//! numbers, within bounds, that share the muscle's force most evenly among chosen tendons
//! over a set of scenarios (postures such as one finger blocked while the others close).
//!
//! - Objectives: `worst_ratio` maximises the worst scenario's weakest-over-strongest force
//!   ratio (1: an ideal differential, every tendon `F/n`); `share_spread` minimises the
//!   worst scenario's spread of force shares (largest share minus smallest).
//! - Constraint `no_slack`: no chosen tendon slack in any scenario. A design that breaks it,
//!   or in which a scenario has no equilibrium, is infeasible: its cost is 10 plus the number
//!   of slack tendons, above every feasible design's.
//! - The optimiser: the objective is a minimum over scenarios and tendons, continuous but
//!   not smooth, so a derivative-free Nelder–Mead (argmin's) on the box-mapped variables of
//!   [`crate::Param`] (`p = lo + (hi − lo)(1 + sin θ)/2`), from several starts (the model's
//!   own values first, then a Halton sequence); the best start is the answer.
//! - Each scenario is solved from the drawn configuration (scenarios are independent), so a
//!   design's objective is what `tendon solve` gives for its model at those angles.

use std::cell::Cell;

use argmin::core::{CostFunction, Executor, State};
use argmin::solver::neldermead::NelderMead;
use serde_json::{json, Map, Value};
use tendon_model::edit;
use tendon_model::solve::{Posable, Solved};

use crate::{halton, FitError, Param, PRIMES};

mod spec;

/// What "even" means.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Objective {
    /// Maximise `min over scenarios of (min force / max force)`.
    WorstRatio,
    /// Minimise `max over scenarios of (max share − min share)`, share = force / Σ forces.
    ShareSpread,
}

impl Objective {
    fn name(self) -> &'static str {
        match self {
            Objective::WorstRatio => "worst_ratio",
            Objective::ShareSpread => "share_spread",
        }
    }

    /// The objective over scenarios' forces; `None` if a scenario's forces sum to zero.
    fn of(self, forces: &[Vec<f64>]) -> Option<f64> {
        let per = forces.iter().map(|f| {
            let (lo, hi) = f
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                    (a.min(x), b.max(x))
                });
            let sum: f64 = f.iter().sum();
            match self {
                Objective::WorstRatio => (hi > 0.0).then(|| lo.max(0.0) / hi),
                Objective::ShareSpread => (sum > 0.0).then(|| (hi - lo) / sum),
            }
        });
        let per: Option<Vec<f64>> = per.collect();
        let per = per?;
        Some(match self {
            Objective::WorstRatio => per.iter().cloned().fold(f64::INFINITY, f64::min),
            Objective::ShareSpread => per.iter().cloned().fold(0.0, f64::max),
        })
    }

    /// Cost to minimise.
    fn cost(self, objective: f64) -> f64 {
        match self {
            Objective::WorstRatio => -objective,
            Objective::ShareSpread => objective,
        }
    }
}

/// A design value: one number `v` set into one or more model names, each as
/// `scale · v + offset` — `"NAME"` (v), `"-NAME"` (−v: a mirrored node), or
/// `{ name = "NAME", scale = s, offset = c }` (a length that follows a moved node).
#[derive(Debug, Clone, PartialEq)]
pub struct DesignValue {
    pub id: String,
    pub range: Param,
    /// (name, scale, offset).
    pub set: Vec<(String, f64, f64)>,
}

/// A scenario: a name and every joint's angle (radians, model order).
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    pub name: String,
    pub angles: Vec<f64>,
    /// The angles as given (joint id, degrees), for reports.
    pub given: Vec<(String, f64)>,
}

/// A design problem, read from a SPEC.toml.
#[derive(Debug, Clone)]
pub struct Spec {
    /// The model file's text, with the `drawn` fields left out.
    pub model_text: String,
    pub model_file: String,
    /// The elements whose forces are evened, by index, and their ids.
    pub forces: Vec<(usize, String)>,
    pub values: Vec<DesignValue>,
    pub scenarios: Vec<Scenario>,
    pub objective: Objective,
    pub no_slack: bool,
    /// `[constraints] margin`: the fraction of each range by which the design must stay
    /// feasible.
    pub margin: Option<f64>,
}

/// A design's evaluation.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// The objective (`None`: a scenario without equilibrium, or with no force at all).
    pub objective: Option<f64>,
    /// Per scenario, the chosen elements' forces (N) and slack flags.
    pub forces: Vec<Vec<f64>>,
    pub slack: Vec<Vec<bool>>,
    /// Why a scenario has no equilibrium, if one has none.
    pub failure: Option<String>,
}

impl Evaluation {
    /// Feasible: every scenario solved, and no chosen element slack where that is asked.
    pub fn feasible(&self, no_slack: bool) -> bool {
        self.objective.is_some() && !(no_slack && self.slack.iter().flatten().any(|&s| s))
    }
}

/// A design's outcome.
#[derive(Debug, Clone)]
pub struct Design {
    pub values: Vec<f64>,
    /// Per value: `Some("lower")` or `Some("upper")` when it ends at that bound.
    pub at_bound: Vec<Option<&'static str>>,
    pub before: Evaluation,
    pub after: Evaluation,
    pub evaluations: usize,
    pub message: String,
    /// The designed model file's text.
    pub model_text: String,
    /// What the user should know: values at a bound, a start moved into the bounds, a
    /// design no better than the model as it is, why no design is feasible, a design on a
    /// knife edge.
    pub warnings: Vec<String>,
    /// The values a margin of whose range away the design is infeasible (`[constraints]
    /// margin`, else [`MARGIN`]).
    pub fragile: Vec<usize>,
}

/// The step, as a fraction of each value's range, by which a design is checked to stay
/// feasible when `[constraints] margin` does not say: a design that loses its equilibrium
/// or a tendon's tension 1 % of a range away sits on a knife edge (a strut triangle about
/// to turn collinear), which no surgeon can place. It is reported (`fragile`); with
/// `margin` given, the design keeps that margin from every such edge.
pub const MARGIN: f64 = 1e-2;

impl Spec {
    /// The model changes of design values `v`.
    fn changes(&self, v: &[f64]) -> Vec<(&str, f64)> {
        self.values
            .iter()
            .zip(v)
            .flat_map(|(d, &x)| {
                d.set
                    .iter()
                    .map(move |(n, scale, offset)| (n.as_str(), scale * x + offset))
            })
            .collect()
    }

    /// The model's own values of the design values (the first name each sets; the middle
    /// of the range where the file leaves it to a default), moved into the bounds with a
    /// warning.
    fn own(&self, warnings: &mut Vec<String>) -> Result<Vec<f64>, FitError> {
        self.values
            .iter()
            .map(|d| {
                let (name, scale, offset) = &d.set[0];
                let v = edit::value_of(&self.model_text, &self.model_file, name)
                    .map_err(|e| FitError(e.to_string()))?;
                let own = v.map_or((d.range.lo + d.range.hi) / 2.0, |v| (v - offset) / scale);
                let inside = own.clamp(d.range.lo, d.range.hi);
                if inside != own {
                    warnings.push(format!(
                        "{}: the model's value {} is outside {}:{}; the first start is {}",
                        d.id,
                        tendon_core::error::Shown(own),
                        tendon_core::error::Shown(d.range.lo),
                        tendon_core::error::Shown(d.range.hi),
                        tendon_core::error::Shown(inside)
                    ));
                }
                Ok(inside)
            })
            .collect()
    }

    /// The design `v` evaluated at every scenario.
    pub fn evaluate<const N: usize, const E: usize>(
        &self,
        v: &[f64],
    ) -> Result<(Evaluation, String), FitError> {
        self.evaluate_changes::<N, E>(&self.changes(v))
    }

    /// The model with `changes` evaluated at every scenario (no changes: the model file as
    /// it is), and its text.
    pub fn evaluate_changes<const N: usize, const E: usize>(
        &self,
        changes: &[(&str, f64)],
    ) -> Result<(Evaluation, String), FitError> {
        let (model, text) = edit::with_values(&self.model_text, &self.model_file, changes, N, E)
            .map_err(|e| FitError(e.to_string()))?;
        let mut net =
            Posable::<N, E>::new(&model, &self.model_file).map_err(|e| FitError(e.to_string()))?;
        let mut solved = Solved::<N, E>::empty();
        let mut eval = Evaluation {
            objective: None,
            forces: Vec::new(),
            slack: Vec::new(),
            failure: None,
        };
        for s in &self.scenarios {
            net.solve_into(&model, &self.model_file, &s.angles, None, &mut solved)
                .map_err(|e| FitError(e.to_string()))?;
            if let Some(why) = solved.failure(&model) {
                eval.failure = Some(format!("scenario {:?}: {why}", s.name));
                return Ok((eval, text));
            }
            eval.forces.push(
                self.forces
                    .iter()
                    .map(|&(e, _)| solved.solution.force[e])
                    .collect(),
            );
            eval.slack.push(
                self.forces
                    .iter()
                    .map(|&(e, _)| solved.solution.slack[e])
                    .collect(),
            );
        }
        eval.objective = self.objective.of(&eval.forces);
        Ok((eval, text))
    }

    /// The objective's name, as `design.json` gives it.
    pub fn objective_name(&self) -> &'static str {
        self.objective.name()
    }
}

/// Nelder–Mead's cost of a design.
struct Cost<'s, const N: usize, const E: usize> {
    spec: &'s Spec,
    evaluations: &'s Cell<usize>,
}

impl<const N: usize, const E: usize> Cost<'_, N, E> {
    fn feasible_cost(&self, v: &[f64]) -> Option<f64> {
        self.evaluations.set(self.evaluations.get() + 1);
        match self.spec.evaluate::<N, E>(v) {
            Ok((e, _)) if e.feasible(self.spec.no_slack) => {
                Some(self.spec.objective.cost(e.objective.unwrap_or(0.0)))
            }
            _ => None,
        }
    }

    /// The values a `margin` of whose range away, on either side, the design is
    /// infeasible (none: the design is robust).
    fn fragile(&self, v: &[f64], margin: f64) -> Vec<usize> {
        (0..v.len())
            .filter(|&i| {
                let d = &self.spec.values[i];
                [-1.0, 1.0].iter().any(|side| {
                    let mut w = v.to_vec();
                    w[i] = (v[i] + side * margin * (d.range.hi - d.range.lo))
                        .clamp(d.range.lo, d.range.hi);
                    self.feasible_cost(&w).is_none()
                })
            })
            .collect()
    }

    fn at(&self, v: &[f64]) -> f64 {
        self.evaluations.set(self.evaluations.get() + 1);
        match self.spec.evaluate::<N, E>(v) {
            Ok((e, _)) if e.feasible(self.spec.no_slack) => match self.spec.margin {
                // A design that must keep a margin and does not is as good as infeasible.
                Some(m) if !self.fragile(v, m).is_empty() => 9.0,
                _ => self.spec.objective.cost(e.objective.unwrap_or(0.0)),
            },
            Ok((e, _)) => 10.0 + e.slack.iter().flatten().filter(|&&s| s).count() as f64,
            Err(_) => 100.0,
        }
    }
}

impl<const N: usize, const E: usize> CostFunction for Cost<'_, N, E> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, theta: &Vec<f64>) -> Result<f64, argmin::core::Error> {
        let v: Vec<f64> = self
            .spec
            .values
            .iter()
            .zip(theta)
            .map(|(d, &t)| d.range.value(t))
            .collect();
        Ok(self.at(&v))
    }
}

/// The design of `spec` from `starts` starts, at most `iterations` Nelder–Mead iterations
/// each, every start restarted from its best point with a fresh simplex while a restart
/// improves it (twice at most: Nelder–Mead can stall on a simplex that has collapsed, and
/// a restart is the standard remedy).
pub fn design<const N: usize, const E: usize>(
    spec: &Spec,
    starts: usize,
    iterations: u64,
) -> Result<Design, FitError> {
    if starts == 0 {
        return Err(FitError("starts must be at least 1".into()));
    }
    if starts > crate::MAX_STARTS {
        return Err(FitError(format!(
            "starts = {starts} is more than {}",
            crate::MAX_STARTS
        )));
    }
    let mut warnings = Vec::new();
    let own = spec.own(&mut warnings)?;
    // Before: the model file as it is (its own values may lie outside the ranges).
    let (before, _) = spec.evaluate_changes::<N, E>(&[])?;
    let evaluations = Cell::new(1);
    let n = spec.values.len();
    let mut best: Option<(f64, Vec<f64>, String)> = None;
    let to_values = |theta: &[f64]| -> Vec<f64> {
        spec.values
            .iter()
            .zip(theta)
            .map(|(d, &t)| d.range.value(t))
            .collect()
    };
    for k in 0..starts {
        let start: Vec<f64> = if k == 0 {
            own.clone()
        } else {
            spec.values
                .iter()
                .enumerate()
                .map(|(i, d)| {
                    d.range.lo + (d.range.hi - d.range.lo) * halton(k, PRIMES[i % PRIMES.len()])
                })
                .collect()
        };
        let mut theta: Vec<f64> = spec
            .values
            .iter()
            .zip(&start)
            .map(|(d, &v)| d.range.theta(v))
            .collect();
        let mut cost_here = f64::INFINITY;
        let mut why = String::new();
        for restart in 0..3 {
            // The simplex: the point and a step in each variable (0.4 rad at first, then
            // 0.1: a restart looks near), towards the middle of its range.
            let step = if restart == 0 { 0.4 } else { 0.1 };
            let mut simplex = vec![theta.clone()];
            for i in 0..n {
                let mut t = theta.clone();
                t[i] += if t[i] > 0.0 { -step } else { step };
                simplex.push(t);
            }
            let solver = NelderMead::new(simplex)
                .with_sd_tolerance(1e-8)
                .map_err(|e| FitError(e.to_string()))?;
            let cost = Cost::<N, E> {
                spec,
                evaluations: &evaluations,
            };
            let result = Executor::new(cost, solver)
                .configure(|state| state.max_iters(iterations))
                .run()
                .map_err(|e| FitError(format!("the optimiser failed: {e}")))?;
            let state = result.state();
            let Some(t) = state.get_best_param() else {
                break;
            };
            let c = state.get_best_cost();
            why = match state.get_termination_reason() {
                Some(argmin::core::TerminationReason::SolverConverged) => {
                    format!(
                        "converged (the simplex shrank below its tolerance; {} restarts)",
                        restart
                    )
                }
                Some(argmin::core::TerminationReason::MaxItersReached) => {
                    format!("stopped at the iteration limit ({iterations} per run)")
                }
                Some(r) => format!("stopped: {r:?}"),
                None => "stopped".into(),
            };
            let improved = c < cost_here - 1e-5 * c.abs().max(1e-12);
            if c <= cost_here {
                (theta, cost_here) = (t.clone(), c);
            }
            if !improved {
                break;
            }
        }
        let values = to_values(&theta);
        if best.as_ref().is_none_or(|b| cost_here < b.0) {
            best = Some((cost_here, values, why));
        }
    }
    let (_, values, why) = best.ok_or_else(|| FitError("no start gave a design".into()))?;
    let (after, model_text) = spec.evaluate::<N, E>(&values)?;
    let at_bound: Vec<Option<&'static str>> = spec
        .values
        .iter()
        .zip(&values)
        .map(|(d, &v)| {
            let tol = 1e-6 * (d.range.hi - d.range.lo);
            if v - d.range.lo <= tol {
                Some("lower")
            } else if d.range.hi - v <= tol {
                Some("upper")
            } else {
                None
            }
        })
        .collect();
    for (d, b) in spec.values.iter().zip(&at_bound) {
        if let Some(side) = b {
            let bound = if *side == "lower" {
                d.range.lo
            } else {
                d.range.hi
            };
            warnings.push(format!(
                "{} ended at its {side} bound {}: the bound, not the mechanics, limits the design there",
                d.id,
                tendon_core::error::Shown(bound)
            ));
        }
    }
    let feasible = after.feasible(spec.no_slack);
    let margin = spec.margin.unwrap_or(MARGIN);
    let fragile = if feasible {
        Cost::<N, E> {
            spec,
            evaluations: &evaluations,
        }
        .fragile(&values, margin)
    } else {
        Vec::new()
    };
    if !fragile.is_empty() {
        let ids: Vec<&str> = fragile
            .iter()
            .map(|&i| spec.values[i].id.as_str())
            .collect();
        warnings.push(format!(
            "the design is infeasible {} % of a range away in {}: it sits on a knife edge (a strut triangle about to turn collinear, a tendon about to go slack); `[constraints] margin = {}` designs away from it",
            margin * 100.0,
            ids.join(", "),
            margin
        ));
    }
    let message = if feasible {
        format!("Nelder–Mead: {why}")
    } else {
        let reason = match (
            &after.failure,
            after.slack.iter().flatten().filter(|&&s| s).count(),
        ) {
            (Some(f), _) => f.clone(),
            (None, k) if k > 0 => format!("{k} chosen tendon-scenario pairs slack"),
            _ => "a scenario carries no force".to_string(),
        };
        format!("no feasible design found (Nelder–Mead: {why}); the values reported are the least infeasible: {reason}")
    };
    if !feasible {
        warnings.push(message.clone());
    }
    if let (Some(b), Some(a)) = (before.objective, after.objective) {
        let worse = match spec.objective {
            Objective::WorstRatio => a < b,
            Objective::ShareSpread => a > b,
        };
        if worse && feasible {
            warnings.push(format!(
                "the design ({}) is worse than the model as it is ({}): the model's own values lie outside the bounds, or are infeasible",
                tendon_core::error::Shown(a),
                tendon_core::error::Shown(b)
            ));
        }
    }
    let header = format!(
        "# Designed by `tendon design` ({}): {}. Comments below describe the model before the design.\n",
        spec.objective.name(),
        spec.values
            .iter()
            .zip(&values)
            .map(|(d, v)| format!("{} = {}", d.id, tendon_core::error::Shown(*v)))
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(Design {
        values,
        at_bound,
        before,
        after,
        evaluations: evaluations.get(),
        message,
        model_text: header + &model_text,
        warnings,
        fragile,
    })
}

/// A scenario's forces as `{element id: N}`.
fn forces_json(spec: &Spec, f: Option<&Vec<f64>>) -> Value {
    match f {
        Some(f) => Value::Object(
            spec.forces
                .iter()
                .zip(f)
                .map(|((_, id), &x)| (id.clone(), json!(x)))
                .collect(),
        ),
        None => Value::Null,
    }
}

impl Design {
    /// `design.json` (and `tendon.design`'s result), built in one place: `{"objective",
    /// "values", "at_bound", "objective_before", "objective_after", "feasible_before",
    /// "feasible_after", "scenarios": [{"name", "angles", "forces", "forces_before",
    /// "slack"}], "evaluations", "message"}`.
    pub fn to_json(&self, spec: &Spec) -> Value {
        let d = self;
        let values: Map<String, Value> = spec
            .values
            .iter()
            .zip(&d.values)
            .map(|(v, &x)| (v.id.clone(), json!(x)))
            .collect();
        let at_bound: Vec<&str> = spec
            .values
            .iter()
            .zip(&d.at_bound)
            .filter(|(_, b)| b.is_some())
            .map(|(v, _)| v.id.as_str())
            .collect();
        let scenarios: Vec<Value> = spec
            .scenarios
            .iter()
            .enumerate()
            .map(|(k, s)| {
                let angles: Map<String, Value> =
                    s.given.iter().map(|(j, a)| (j.clone(), json!(a))).collect();
                let slack: Vec<&str> = d.after.slack.get(k).map_or(Vec::new(), |sl| {
                    spec.forces
                        .iter()
                        .zip(sl)
                        .filter(|(_, s)| **s)
                        .map(|((_, id), _)| id.as_str())
                        .collect()
                });
                json!({
                    "name": s.name,
                    "angles": angles,
                    "forces": forces_json(spec, d.after.forces.get(k)),
                    "forces_before": forces_json(spec, d.before.forces.get(k)),
                    "slack": slack,
                })
            })
            .collect();
        json!({
            "objective": spec.objective_name(),
            "values": values,
            "at_bound": at_bound,
            "objective_before": d.before.objective,
            "objective_after": d.after.objective,
            "feasible_before": d.before.feasible(spec.no_slack),
            "feasible_after": d.after.feasible(spec.no_slack),
            "scenarios": scenarios,
            "evaluations": d.evaluations,
            "message": d.message,
            "failure": d.after.failure,
            "fragile": d.fragile.iter().map(|&i| spec.values[i].id.as_str()).collect::<Vec<_>>(),
            "warnings": d.warnings,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_objectives_follow_their_definitions() {
        let f = vec![vec![1.0, 2.0, 4.0], vec![3.0, 3.0, 3.0]];
        assert_eq!(Objective::WorstRatio.of(&f), Some(0.25));
        // Shares (1, 2, 4)/7 and 1/3 each: spreads 3/7 and 0.
        assert_eq!(Objective::ShareSpread.of(&f), Some(3.0 / 7.0));
        let none = vec![vec![0.0, 0.0], vec![1.0, 1.0]];
        assert_eq!(Objective::WorstRatio.of(&none), None);
        assert_eq!(Objective::ShareSpread.of(&none), None);
        // A negative force (a strut in compression among the chosen) counts as none.
        assert_eq!(Objective::WorstRatio.of(&[vec![-1.0, 2.0]]), Some(0.0));
        assert_eq!(
            (
                Objective::WorstRatio.cost(0.7),
                Objective::ShareSpread.cost(0.7)
            ),
            (-0.7, 0.7)
        );
    }
}
