//! The static equilibrium of a model at joint angles, and its report: what `tendon solve`
//! prints and the Python binding's `Model.solve` returns, from one function each.

use serde::Serialize;
use tendon_core::dofs::DofVector;
use tendon_core::equilibrium::{self, Solution};
use tendon_core::network::Network;
use tendon_core::posture::Joint;
use tendon_core::simulator::MAX_JOINT_ANGLE;
use tendon_core::spec::Quantity;

use crate::{Id, Model, ModelError, Problem};

/// A model built for solving at many postures: its network and joints, built once.
pub struct Posable<const N: usize, const E: usize> {
    network: Network<f64, N, E>,
    joints: Vec<Joint<f64>>,
}

/// An equilibrium at one posture (or the best state the solver reached).
pub struct Solved<const N: usize, const E: usize> {
    /// The solver's result: positions, forces, lengths, slack, reactions.
    pub solution: Solution<f64, N, E>,
    /// Each joint's torque, file order: N·m when the model gives `[units] length`, else
    /// N times the model's length unit.
    pub torques: Vec<f64>,
}

/// Why a posture could not be solved: a refused angle (as a model file's error, naming
/// the joint) or an error of the core.
fn refused(model_file: &str, message: String) -> ModelError {
    ModelError {
        file: model_file.to_string(),
        line: 0,
        message,
        problem: Problem::Invalid,
    }
}

impl<const N: usize, const E: usize> Posable<N, E> {
    /// `model`'s network and joints (capacity `N` nodes, `E` elements, as the model was
    /// parsed for).
    pub fn new(model: &Model, file: &str) -> Result<Self, ModelError> {
        let (network, joints) = model
            .build::<f64, N, E>()
            .map_err(|e| refused(file, e.to_string()))?;
        Ok(Posable { network, joints })
    }

    /// The equilibrium with joint `j` at `angles[j]` radians (flexion positive, at most
    /// π either way; every joint, file order), from `warm` (an earlier posture's
    /// positions) or the drawn configuration. A refused angle names its joint.
    pub fn solve(
        &mut self,
        model: &Model,
        file: &str,
        angles: &[f64],
        warm: Option<&DofVector<f64, N>>,
    ) -> Result<Solved<N, E>, ModelError> {
        let mut out = Solved::empty();
        self.solve_into(model, file, angles, warm, &mut out)?;
        Ok(out)
    }

    /// [`Posable::solve`] into an existing result (a sweep's rows reuse one: the solution
    /// is capacity-sized, and building it anew each row costs more than small solves).
    pub fn solve_into(
        &mut self,
        model: &Model,
        file: &str,
        angles: &[f64],
        warm: Option<&DofVector<f64, N>>,
        out: &mut Solved<N, E>,
    ) -> Result<(), ModelError> {
        if angles.len() != self.joints.len() {
            return Err(refused(
                file,
                format!(
                    "{} joint angles given for the model's {} joints",
                    angles.len(),
                    self.joints.len()
                ),
            ));
        }
        for ((j, &angle), id) in self.joints.iter().zip(angles).zip(&model.ids.joints) {
            if !angle.is_finite() || angle.abs() > MAX_JOINT_ANGLE {
                return Err(refused(
                    file,
                    format!(
                        "joint {} angle = {} rad is outside [-{MAX_JOINT_ANGLE:.6}, {MAX_JOINT_ANGLE:.6}]",
                        crate::quoted(&id.text()),
                        tendon_core::error::Shown(angle)
                    ),
                ));
            }
            j.place(&mut self.network, angle)
                .map_err(|e| refused(file, e.to_string()))?;
        }
        equilibrium::solve_into(
            &self.network,
            warm,
            &model.solver.settings(),
            &mut out.solution,
        )
        .map_err(|e| refused(file, e.to_string()))?;
        let units = model.units();
        out.torques.clear();
        out.torques.extend(
            self.joints
                .iter()
                .map(|j| units.to_si(Quantity::Torque, j.torque(&out.solution.reaction))),
        );
        Ok(())
    }
}

/// `x` with a negative zero made positive (`-0.0 + 0.0 = 0.0`): a report, a batch row and
/// a sweep say `0.0`.
pub fn tidy(x: f64) -> f64 {
    x + 0.0
}

/// A solved posture as `tendon solve` prints it (docs/cli.md) and `Solution.to_dict()`
/// returns it: fields in this order.
#[derive(Serialize, Debug, Clone, PartialEq)]
pub struct Report {
    /// The force balance holds to the tolerance.
    pub converged: bool,
    /// Newton iterations.
    pub iterations: usize,
    /// Largest out-of-balance force component.
    pub residual: f64,
    /// Every node's position.
    pub nodes: Vec<NodeReport>,
    /// Every element's force, length and slack.
    pub elements: Vec<ElementReport>,
    /// The force each held node's support applies.
    pub reactions: Vec<ReactionReport>,
    /// Each joint's torque.
    pub torques: Vec<TorqueReport>,
}

/// A node's position.
#[derive(Serialize, Debug, Clone, PartialEq)]
pub struct NodeReport {
    /// Its id.
    pub id: Id,
    /// Position, model length units.
    pub x: f64,
    /// Position, model length units.
    pub y: f64,
}

/// An element's state.
#[derive(Serialize, Debug, Clone, PartialEq)]
pub struct ElementReport {
    /// Its id.
    pub id: Id,
    /// Axial force, N, tension positive.
    pub force: f64,
    /// Length, model length units.
    pub length: f64,
    /// At or below its slack length (no force).
    pub slack: bool,
    /// A muscle's fiber length (muscles only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fiber_length: Option<f64>,
}

/// A support's reaction.
#[derive(Serialize, Debug, Clone, PartialEq)]
pub struct ReactionReport {
    /// The held node.
    pub node: Id,
    /// Force on the network, N.
    pub fx: f64,
    /// Force on the network, N.
    pub fy: f64,
}

/// A joint's torque.
#[derive(Serialize, Debug, Clone, PartialEq)]
pub struct TorqueReport {
    /// The joint.
    pub joint: Id,
    /// Torque (see [`Solved::torques`] for its unit).
    pub torque: f64,
}

impl<const N: usize, const E: usize> Solved<N, E> {
    /// A result to solve into ([`Posable::solve_into`]).
    pub fn empty() -> Self {
        Solved {
            solution: Solution::empty(),
            torques: Vec::new(),
        }
    }

    /// Why this posture of `model` holds no equilibrium (`None` when it holds one), as
    /// `tendon solve` warns it and `tendon.NotConverged` says it.
    pub fn failure(&self, model: &Model) -> Option<String> {
        let s = &self.solution;
        if s.converged {
            return None;
        }
        let limit = model.solver.max_iterations;
        let tolerance = model.solver.settings::<f64>().relative_tolerance;
        let scale = s
            .force
            .iter()
            .chain(model.loads.iter().flatten())
            .fold(0.0f64, |m, f| m.max(f.abs()));
        let why = if s.inverted {
            "the only balance found flips a strut through a node that pulls on both its ends (an implant through its tendons), which the model forbids".to_string()
        } else if s.residual <= tolerance * scale {
            // Balanced, so the solver refused the state itself: a muscle without an
            // internal equilibrium (`Solution::converged`).
            "the forces balance, but a muscle has no internal equilibrium (a muscle–tendon unit shorter than its tendon's slack length)".to_string()
        } else if s.iterations >= limit {
            format!("the solver used all {limit} iterations")
        } else {
            format!(
                "the solver stopped after {} of {limit} iterations without progress",
                s.iterations
            )
        };
        let hint = if model.nodes.iter().any(|n| n.fixed) {
            ""
        } else {
            " (no node is fixed: nothing holds the network)"
        };
        Some(format!(
            "no equilibrium: {why}{hint}; the out-of-balance force is {} (\"residual\")",
            tendon_core::error::Shown(s.residual)
        ))
    }

    /// The report of this posture of `model`.
    pub fn report(&self, model: &Model) -> Report {
        let (s, ids) = (&self.solution, &model.ids);
        Report {
            converged: s.converged,
            iterations: s.iterations,
            residual: s.residual,
            nodes: ids
                .nodes
                .iter()
                .enumerate()
                .map(|(i, id)| {
                    let p = s.positions.node(i);
                    NodeReport {
                        id: id.clone(),
                        x: tidy(p[0]),
                        y: tidy(p[1]),
                    }
                })
                .collect(),
            elements: model
                .elements
                .iter()
                .zip(&ids.elements)
                .enumerate()
                .map(|(i, (e, id))| ElementReport {
                    id: id.clone(),
                    force: tidy(s.force[i]),
                    length: s.length[i],
                    slack: s.slack[i],
                    fiber_length: matches!(e.law, crate::Law::Thelen2003Muscle { .. })
                        .then_some(s.fiber_length[i]),
                })
                .collect(),
            reactions: model
                .nodes
                .iter()
                .zip(&ids.nodes)
                .enumerate()
                .filter(|(_, (n, _))| n.fixed)
                .map(|(i, (_, id))| {
                    let r = s.reaction.node(i);
                    ReactionReport {
                        node: id.clone(),
                        fx: tidy(r[0]),
                        fy: tidy(r[1]),
                    }
                })
                .collect(),
            torques: ids
                .joints
                .iter()
                .zip(&self.torques)
                .map(|(id, &t)| TorqueReport {
                    joint: id.clone(),
                    torque: tidy(t),
                })
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A residual of any size reads as a number to 12 digits, not as 240 digits (`Shown`).
    #[test]
    fn a_huge_residual_is_shown_in_exponent_form() {
        let text = "[[node]]\nid = \"a\"\nx = 0.0\ny = 0.0\nfixed = true\n[[node]]\nid = \"b\"\nx = 1.0\ny = 0.0\n\
                    [[element]]\nid = \"t\"\nfrom = \"a\"\nto = \"b\"\nkind = \"tendon\"\nstiffness = 10.0\n";
        let model = Model::parse(text, "m.toml", 4, 4).unwrap();
        let mut solved = Solved::<4, 4>::empty();
        solved.solution.converged = false;
        solved.solution.iterations = 100;
        solved.solution.residual = 6.26191120114776e239;
        let why = solved.failure(&model).unwrap();
        assert!(
            why.ends_with("is 6.26191120115e239 (\"residual\")"),
            "{why}"
        );
    }
}
