//! The simulator's numbers against what any valid history leaves in them: each finite and
//! within the range its setter or a step keeps it in. A number outside is a stray write
//! into the state (C programs only: safe Rust cannot make one), which would otherwise show
//! as the failure it leads to — a NaN time as a step refused for time, a NaN position as no
//! equilibrium — or as a wrong output.

use super::{fiber_step, Drive, Simulator, MAX_DT, MAX_JOINT_ANGLE, MAX_TIME};
use crate::error::Error;
use crate::network::Law;
use crate::real::Real;

/// Every value finite.
fn finite<T: Real>(values: &[T]) -> bool {
    values.iter().all(|v| v.is_finite())
}

/// Every value in `[lo, hi]` (a NaN is in none).
fn within<T: Real>(values: &[T], lo: T, hi: T) -> bool {
    values.iter().all(|&v| v >= lo && v <= hi)
}

/// Every node's coordinates finite.
fn finite_nodes<T: Real>(nodes: &[[T; 2]]) -> bool {
    nodes.iter().all(|p| p[0].is_finite() && p[1].is_finite())
}

impl<T: Real, const N: usize, const E: usize, const J: usize> Simulator<T, N, E, J> {
    /// Every number of the state finite and within its range: the network's positions and
    /// activations, the held nodes within their reach, the joint angles (at most
    /// [`MAX_JOINT_ANGLE`]), the muscles' drives
    /// (as their setters accept them), the fibers' history, the predictor's equilibria, and
    /// the current outputs (time within 0…[`MAX_TIME`], iterations within the solver's
    /// limit, activation and excitation within 0…1). `Err(Error::Damaged)` names the first
    /// that is not.
    pub fn check_numbers(&self) -> Result<(), Error> {
        let damaged = |field| Err(Error::Damaged { field });
        if let Some(field) = self.network.number_damage() {
            return damaged(field);
        }
        // Whole arrays, to the capacity: what lies beyond the model's counts is the value
        // construction wrote, and a saved state carries it.
        let limit = T::from_f64(MAX_JOINT_ANGLE);
        if !within(&self.joint_angle, -limit, limit) {
            return damaged("joint angle");
        }
        let fes = &self.settings.fes;
        let sound = |d: &Drive<T>| match d {
            Drive::Excitation(u) => within(&[*u], T::ZERO, T::ONE),
            Drive::Stimulation(s) => fes.excitation(s).is_ok(),
        };
        if !self.drive.iter().all(sound) {
            return damaged("muscle drive (excitation or stimulation)");
        }
        self.check_fiber_history(self.fiber_state.len())?;
        let reach = super::reach(&self.initial);
        for (i, (n, drawn)) in self
            .network
            .nodes()
            .iter()
            .zip(self.initial.nodes())
            .enumerate()
        {
            // A held node moves at most the reach from where it is drawn, a joint's node its
            // joint's travel more (half a turn along its moment arm).
            let travel = self.joints.held().iter().filter(|j| j.node == i);
            let travel = travel.fold(T::ZERO, |t, j| {
                t + T::from_f64(MAX_JOINT_ANGLE) * j.moment_arm.abs()
            });
            let limit = reach + travel;
            if n.fixed && !((n.x - drawn.x).abs() <= limit && (n.y - drawn.y).abs() <= limit) {
                return damaged("network node positions (a held node beyond its reach)");
            }
            // The posture's last sample: where the held node was, within the same reach.
            let p = self.posture_before.node(i);
            if n.fixed && !((p[0] - drawn.x).abs() <= limit && (p[1] - drawn.y).abs() <= limit) {
                return damaged("posture sample (a held node beyond its reach)");
            }
        }
        // To the capacity: no step writes a sample of a node that is not held.
        let nodes = self.network.nodes();
        let unheld = (0..N).filter(|&i| nodes.get(i).is_none_or(|n| !n.fixed));
        if unheld
            .map(|i| self.posture_before.node(i))
            .any(|p| p != [T::ZERO; 2])
        {
            return damaged("posture sample (of a node not held)");
        }
        if !within(&[self.posture_dt], T::ZERO, T::from_f64(MAX_DT)) {
            return damaged("posture sample's step");
        }
        // (Its parameters are `check_integrity`'s, through `Path::is_sound`.)
        if !self.path.is_finite() {
            return damaged("predictor path");
        }
        self.check_output_numbers()
    }

    /// The current outputs' time within 0…[`MAX_TIME`]: a step advances it, so every call
    /// checks it (a negative time would otherwise step on from there with `TENDON_OK`).
    pub(super) fn check_output_time(&self) -> Result<(), Error> {
        let t = self.out().time;
        // In `T`, not through the `f64` seconds (software on the Cortex-M4F); a part that
        // is not finite makes the sum NaN or infinite.
        if within(&[t.high + t.low], T::ZERO, T::from_f64(MAX_TIME)) {
            Ok(())
        } else {
            Err(Error::Damaged {
                field: "output time",
            })
        }
    }

    /// The fibers' history of the first `elements` elements: every length finite, the last
    /// step a step's length within [`MAX_DT`], [`fiber_step::AT_REST`] (0) or
    /// [`fiber_step::NO_HISTORY`] — what a load accepts. A step reads it and its fallbacks
    /// would hide a NaN there (a backward-Euler step instead of BDF2, the answer changed
    /// within the tolerance), so every call checks it in a model with muscles.
    pub(super) fn check_fiber_history(&self, elements: usize) -> Result<(), Error> {
        let damaged = |field| Err(Error::Damaged { field });
        let lengths = |f: &[T; E]| finite(f.get(..elements).unwrap_or(f));
        if !lengths(&self.fiber_state) || !lengths(&self.fiber_before) {
            return damaged("fiber length history");
        }
        // A muscle's fibers have a length (the anchor of its next step is made of them).
        let muscles = self.network.elements().iter().zip(&self.fiber_state);
        if muscles
            .zip(&self.fiber_before)
            .filter(|((e, _), _)| matches!(e.law, Law::Thelen2003Muscle { .. }))
            .any(|((_, &now), &before)| !(now > T::ZERO && before > T::ZERO))
        {
            return damaged("fiber length history (a muscle's fibers without length)");
        }
        let dt = self.fiber_dt;
        let (at_rest, none) = (
            T::from_f64(fiber_step::AT_REST),
            T::from_f64(fiber_step::NO_HISTORY),
        );
        if !(dt == none || (dt >= at_rest && dt <= T::from_f64(MAX_DT))) {
            return damaged("fiber step history");
        }
        Ok(())
    }

    /// The current outputs' part of [`Simulator::check_numbers`]: the time within
    /// 0…[`MAX_TIME`], the iterations within twice the simulator's own limit (a network
    /// with struts solved without a start: directly, then by load increments) and the
    /// solves within twice the most sub-steps a setting allows (at least 1; a budgeted
    /// step's shorter tries, 1, 2, 4, … below its count, add fewer than that most), the last solve's work
    /// within the call's, the residual not negative, every number
    /// of the equilibrium and every joint torque finite, each muscle's fiber length
    /// positive, activation and excitation within 0…1. A getter that hands out the
    /// solver's counts runs it (one pass over the outputs).
    pub fn check_output_numbers(&self) -> Result<(), Error> {
        let damaged = |field| Err(Error::Damaged { field });
        let out = self.out();
        self.check_output_time()?;
        let s = &out.solution;
        if s.iterations > 2 * self.settings.solver.max_iterations {
            return damaged("output solver iterations");
        }
        let muscles = self.network.elements().iter().zip(&s.fiber_length);
        if muscles
            .filter(|(e, _)| matches!(e.law, Law::Thelen2003Muscle { .. }))
            .any(|(_, &l)| !(l > T::ZERO))
        {
            return damaged("output fiber length");
        }
        if !(1..=2 * fiber_step::MAX_SUBSTEPS).contains(&out.solves) {
            return damaged("output solves");
        }
        if s.work > out.work {
            return damaged("output work");
        }
        let per_element = [&s.force, &s.length, &s.fiber_length];
        if !(finite(&[s.residual, s.energy])
            && finite_nodes(s.positions.nodes())
            && finite_nodes(s.reaction.nodes())
            && per_element.iter().all(|v| finite(&v[..])))
        {
            return damaged("output equilibrium (a position, force, length or reaction)");
        }
        if s.residual < T::ZERO {
            return damaged("output residual");
        }
        if !finite(&out.joint_torque) {
            return damaged("output joint torque");
        }
        if !within(&out.activation, T::ZERO, T::ONE) || !within(&out.excitation, T::ZERO, T::ONE) {
            return damaged("output activation or excitation");
        }
        Ok(())
    }
}
