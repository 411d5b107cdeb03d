//! The least-squares problem of a fit: the data's model evaluated at parameter values
//! (each measured posture solved, warm-started from the one before), its residuals, their
//! Jacobian by differences, and the standard errors at the optimum.

use std::cell::Cell;

use levenberg_marquardt::LeastSquaresProblem;
use nalgebra::{DMatrix, DVector, Dyn, Owned};
use tendon_core::dofs::DofVector;
use tendon_model::edit;
use tendon_model::solve::{Posable, Solved};

use crate::{Data, FitError, Measured, Param};

/// The data's model, evaluated at parameter values.
pub(crate) struct Evaluator<'a, const N: usize, const E: usize> {
    text: &'a str,
    file: &'a str,
    pub(crate) params: &'a [Param],
    data: &'a Data,
    /// Per measurement: the posture's index and what is measured (joint or element index).
    targets: Vec<(usize, Measured)>,
    pub(crate) evaluations: Cell<usize>,
}

impl<'a, const N: usize, const E: usize> Evaluator<'a, N, E> {
    pub(crate) fn new(
        text: &'a str,
        file: &'a str,
        params: &'a [Param],
        data: &'a Data,
    ) -> Result<Self, FitError> {
        Ok(Evaluator {
            text,
            file,
            params,
            data,
            targets: data
                .measurements()
                .iter()
                .map(|m| (m.posture, m.what))
                .collect(),
            evaluations: Cell::new(0),
        })
    }

    pub(crate) fn values(&self, theta: &DVector<f64>) -> Vec<f64> {
        self.params
            .iter()
            .zip(theta.iter())
            .map(|(p, &t)| p.value(t))
            .collect()
    }

    /// The model's value at every measurement, at parameter values `p`.
    pub(crate) fn outputs(&self, p: &[f64]) -> Result<Vec<f64>, FitError> {
        self.evaluations.set(self.evaluations.get() + 1);
        let changes: Vec<(&str, f64)> = self
            .params
            .iter()
            .map(|q| q.name.as_str())
            .zip(p.iter().copied())
            .collect();
        let (model, _) = edit::with_values(self.text, self.file, &changes, N, E)
            .map_err(|e| FitError(e.to_string()))?;
        let mut net =
            Posable::<N, E>::new(&model, self.file).map_err(|e| FitError(e.to_string()))?;
        let mut solved = Solved::<N, E>::empty();
        let mut warm: Option<DofVector<f64, N>> = None;
        let mut at = vec![0.0; self.targets.len()];
        let postures = self.data.postures();
        let mut next = 0;
        for (k, posture) in postures.iter().enumerate() {
            net.solve_into(
                &model,
                self.file,
                &posture.angles,
                warm.as_ref(),
                &mut solved,
            )
            .map_err(|e| FitError(e.to_string()))?;
            if let Some(why) = solved.failure(&model) {
                return Err(FitError(format!(
                    "{}, posture {} ({}): {why}",
                    self.file,
                    k + 1,
                    posture.describe(&model)
                )));
            }
            while next < self.targets.len() && self.targets[next].0 == k {
                at[next] = match self.targets[next].1 {
                    Measured::Torque(j) => solved.torques[j],
                    Measured::Force(e) => solved.solution.force[e],
                };
                next += 1;
            }
            warm = Some(solved.solution.positions);
        }
        Ok(at)
    }

    /// `sqrt(w) (model − measured)` per measurement.
    pub(crate) fn residuals(&self, p: &[f64]) -> Result<DVector<f64>, FitError> {
        let at = self.outputs(p)?;
        let m = self.data.measurements();
        Ok(DVector::from_iterator(
            m.len(),
            at.iter()
                .zip(m)
                .map(|(a, m)| m.weight.sqrt() * (a - m.value)),
        ))
    }

    /// `∂r/∂p` by differences (central, one-sided at a bound).
    pub(crate) fn jacobian_p(&self, p: &[f64]) -> Result<DMatrix<f64>, FitError> {
        let m = self.data.measurements().len();
        let mut j = DMatrix::zeros(m, p.len());
        for (i, q) in self.params.iter().enumerate() {
            let h = 1e-6 * p[i].abs().max(1e-3 * q.span());
            let (lo, hi) = ((p[i] - h).max(q.lo), (p[i] + h).min(q.hi));
            let at = |v: f64| -> Result<DVector<f64>, FitError> {
                let mut x = p.to_vec();
                x[i] = v;
                self.residuals(&x)
            };
            let column = (at(hi)? - at(lo)?) / (hi - lo);
            j.set_column(i, &column);
        }
        Ok(j)
    }

    /// Standard errors at `p` (sum of squares `ssr`), the correlations, and the model's
    /// values there.
    /// (And each value's reach: `‖∂r/∂p‖ · (hi − lo)`, how much it can move the residuals
    /// over its range.)
    #[allow(clippy::type_complexity)]
    pub(crate) fn errors(
        &self,
        p: &[f64],
        ssr: f64,
    ) -> Result<(Vec<Option<f64>>, Option<Vec<f64>>, Vec<f64>, Vec<f64>), FitError> {
        let (m, n) = (self.data.measurements().len(), p.len());
        let fitted = self.outputs(p)?;
        let j = self.jacobian_p(p)?;
        let reach: Vec<f64> = self
            .params
            .iter()
            .enumerate()
            .map(|(i, q)| j.column(i).norm() * q.span())
            .collect();
        if m <= n {
            return Ok((vec![None; n], None, fitted, reach));
        }
        let s2 = ssr / (m - n) as f64;
        let Some(inv) = (j.transpose() * &j).try_inverse() else {
            return Ok((vec![None; n], None, fitted, reach));
        };
        let errors: Vec<Option<f64>> = (0..n)
            .map(|i| {
                let v = s2 * inv[(i, i)];
                (v.is_finite() && v >= 0.0).then(|| v.sqrt())
            })
            .collect();
        let correlations = errors.iter().all(|e| e.is_some_and(|e| e > 0.0)).then(|| {
            (0..n * n)
                .map(|k| {
                    let (a, b) = (k / n, k % n);
                    inv[(a, b)] / (inv[(a, a)] * inv[(b, b)]).sqrt()
                })
                .collect()
        });
        Ok((errors, correlations, fitted, reach))
    }
}

/// The least-squares problem in the unbounded variables `θ`.
pub(crate) struct Problem<'e, 'a, const N: usize, const E: usize> {
    pub(crate) model: &'e Evaluator<'a, N, E>,
    pub(crate) theta: DVector<f64>,
}

impl<const N: usize, const E: usize> LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_, '_, N, E> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, x: &DVector<f64>) {
        self.theta.copy_from(x);
    }

    fn params(&self) -> DVector<f64> {
        self.theta.clone()
    }

    /// `None` where the model has no equilibrium: the optimiser then shortens its step.
    fn residuals(&self) -> Option<DVector<f64>> {
        self.model.residuals(&self.model.values(&self.theta)).ok()
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        let p = self.model.values(&self.theta);
        let mut j = self.model.jacobian_p(&p).ok()?;
        for (i, (q, &t)) in self.model.params.iter().zip(self.theta.iter()).enumerate() {
            let slope = q.slope(t);
            j.column_mut(i).scale_mut(slope);
        }
        Some(j)
    }
}
