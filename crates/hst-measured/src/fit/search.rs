//! The search: ½ Σ r² minimised by Levenberg–Marquardt (MINPACK's
//! `lmder`, the `levenberg-marquardt` crate) in coordinates z where every
//! z is a θ within its bounds ([`super::params`]), pass after pass while a
//! pass still lowers the cost; a cancelled fit ends the search at its next
//! evaluation.

use super::problem::Problem;
use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt, TerminationReason};
use nalgebra::{storage::Owned, DMatrix, DVector, Dyn};

/// Simulations the search may take, per parameter (MINPACK's patience).
const PATIENCE: usize = 100;

/// The most searches from the estimate of the one before.
const MAX_PASSES: usize = 4;

/// The relative lowering of the cost a pass must bring for another.
const PASS_IMPROVEMENT: f64 = 1e-6;

/// The first trust region, relative to the scaled start (MINPACK's
/// `factor`, 100 by default): a log's plant is far from linear in its
/// parameters, and a first step into divergence would only be shrunk back.
const STEP_BOUND: f64 = 1.0;

/// Where the search's coordinates z have the start (z − [`Z_ORIGIN`] is
/// the x of [`super::params`]): MINPACK sizes its first trust region
/// relative to ‖D z‖, which at z = 0 would be no step at all.
const Z_ORIGIN: f64 = 1.0;

/// What the search found.
pub(super) struct Found {
    /// The estimate, in the problem's coordinates w.
    pub w: Vec<f64>,
    /// How the last pass ended (MINPACK's words).
    pub termination: String,
}

/// Searches from `start` (in w): MINPACK stops where its trust region has
/// shrunk; a fresh one from the estimate goes on while that still lowers
/// the cost.
pub(super) fn search(problem: &Problem, start: &[f64]) -> Found {
    let mut search = Search {
        problem,
        z: DVector::from_vec(z_of_w(problem, start)),
        best: std::cell::Cell::new(f64::INFINITY),
    };
    let mut cost = f64::INFINITY;
    let mut termination = String::new();
    for _ in 0..MAX_PASSES {
        let (done, report) = LevenbergMarquardt::new()
            .with_patience(PATIENCE)
            .with_stepbound(STEP_BOUND)
            .minimize(search);
        search = done;
        termination = termination_words(&report.termination);
        let improved = report.objective_function < cost * (1.0 - PASS_IMPROVEMENT);
        cost = cost.min(report.objective_function);
        if !improved || !report.termination.was_successful() {
            break;
        }
    }
    Found {
        w: w_of_z(problem, search.z.as_slice()),
        termination,
    }
}

/// w at z: θ within its bounds, the offsets as they are.
fn w_of_z(problem: &Problem, z: &[f64]) -> Vec<f64> {
    let mut w: Vec<f64> = z.iter().map(|zi| zi - Z_ORIGIN).collect();
    for (wi, p) in w.iter_mut().zip(problem.setup.params.iter()) {
        *wi = p.ln_at(*wi);
    }
    debug_assert_eq!(w.len(), problem.dimension());
    w
}

/// z at w.
fn z_of_w(problem: &Problem, w: &[f64]) -> Vec<f64> {
    let mut z = w.to_vec();
    for (zi, (p, &wi)) in z.iter_mut().zip(problem.setup.params.iter().zip(w)) {
        *zi = p.x_at(wi);
    }
    z.iter().map(|zi| zi + Z_ORIGIN).collect()
}

/// How MINPACK's search ended, in words.
fn termination_words(t: &TerminationReason) -> String {
    use TerminationReason as T;
    match t {
        T::Converged { ftol, xtol } => format!(
            "converged ({})",
            match (ftol, xtol) {
                (true, true) => "the cost and the parameters no longer change",
                (true, false) => "the cost no longer changes",
                _ => "the parameters no longer change",
            }
        ),
        T::Orthogonal => "converged (the gradient vanishes)".into(),
        T::ResidualsZero => "converged (the residuals are zero)".into(),
        T::LostPatience => format!(
            "stopped: {PATIENCE} simulations per parameter without converging (the \
             estimate is the best found)"
        ),
        other => format!("stopped: {other:?}"),
    }
}

/// The least-squares problem in z for the LM crate.
struct Search<'a> {
    problem: &'a Problem<'a>,
    z: DVector<f64>,
    best: std::cell::Cell<f64>,
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Search<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, z: &DVector<f64>) {
        self.z.copy_from(z);
    }

    fn params(&self) -> DVector<f64> {
        self.z.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        if self.problem.cancelled() {
            return None;
        }
        let w = w_of_z(self.problem, self.z.as_slice());
        let r = self.problem.residuals_at(&w);
        let cost = 0.5 * r.norm_squared();
        if cost < self.best.get() {
            self.best.set(cost);
        }
        self.problem.progress(self.best.get());
        Some(r)
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        // ∂r/∂z = ∂r/∂u · du/dz, du/dz = (b − a) σ(z)(1 − σ(z)); the
        // offsets are z themselves
        let w = w_of_z(self.problem, self.z.as_slice());
        let mut j = self.problem.jacobian_in_w(&w);
        if self.problem.cancelled() {
            return None;
        }
        for (col, (p, &z)) in self
            .problem
            .setup
            .params
            .iter()
            .zip(self.z.iter())
            .enumerate()
        {
            j.column_mut(col).scale_mut(p.d_ln_dx(z - Z_ORIGIN));
        }
        Some(j)
    }
}
