//! Local Max-Ent (LME) shape functions (Arroyo and Ortiz; the paper's eq. 1-8, Algorithm 1).
//!
//! PLACEHOLDER: the implementation is being written; the signatures below are the contract.

use crate::Vec2;
use thiserror::Error;

/// Parameters of the modified Nelder-Mead fallback (Algorithm 1; Table 1 values by default).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NelderMeadParams {
    /// Reflection rho (Table 1: 1.0).
    pub rho: f64,
    /// Expansion chi (Table 1: 2.0).
    pub chi: f64,
    /// Contraction gamma (Table 1: 0.5).
    pub gamma: f64,
    /// Shrinkage sigma (Table 1: 0.5).
    pub sigma: f64,
    /// Admissible normalised volume tau of eq. 7 (Table 1: 1e-3).
    pub tau: f64,
    /// Iteration cap.
    pub max_iterations: usize,
}

impl Default for NelderMeadParams {
    fn default() -> Self {
        Self { rho: 1.0, chi: 2.0, gamma: 0.5, sigma: 0.5, tau: 1e-3, max_iterations: 2000 }
    }
}

/// Parameters of one LME evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LmeParams {
    /// Newton converges when `|r| / sqrt(beta)`... see implementation docs.
    pub newton_tolerance: f64,
    /// Newton iteration cap before Nelder-Mead takes over.
    pub newton_max_iterations: usize,
    /// The fallback.
    pub nelder_mead: NelderMeadParams,
}

impl Default for LmeParams {
    fn default() -> Self {
        Self { newton_tolerance: 1e-12, newton_max_iterations: 30, nelder_mead: NelderMeadParams::default() }
    }
}

/// Which path produced the multiplier.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LmePath {
    /// Newton on lambda converged.
    Newton,
    /// Newton failed; modified Nelder-Mead (then a Newton polish) converged.
    NelderMead,
}

/// Report of one evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LmeReport {
    pub path: LmePath,
    pub newton_iterations: usize,
    pub nelder_mead_iterations: usize,
    /// Final `|r|` \[m\] (eq. 5).
    pub residual: f64,
}

/// Why an LME evaluation failed.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum LmeError {
    #[error("LME at ({x:.6e}, {y:.6e}): fewer than 3 neighbour nodes ({count})")]
    TooFewNeighbors { x: f64, y: f64, count: usize },
    #[error("LME at ({x:.6e}, {y:.6e}): neither Newton nor Nelder-Mead converged (|r| = {residual:e})")]
    NotConverged { x: f64, y: f64, residual: f64 },
}

/// Evaluate the LME shape functions (eq. 1) and gradients (eq. 3) at `x`.
///
/// - `nodes`: all nodal positions; `ids`: the neighbours of `x` (indices into `nodes`).
/// - `beta`: locality (eq. 6) \[1/m^2\].
/// - `lambda`: the multiplier, used as the start (warm start) and overwritten with the minimiser.
/// - `n`, `grad`: outputs, same length as `ids`.
pub fn evaluate(
    _x: Vec2,
    _nodes: &[Vec2],
    _ids: &[u32],
    _beta: f64,
    _lambda: &mut Vec2,
    _params: &LmeParams,
    _n: &mut [f64],
    _grad: &mut [Vec2],
) -> Result<LmeReport, LmeError> {
    unimplemented!("lme::evaluate is being written")
}
