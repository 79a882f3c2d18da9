//! Neighbour search on a uniform cell grid. PLACEHOLDER: being written.

use crate::Vec2;

/// Support radius of the LME functions: `exp(-beta r^2) = tol` gives `r = sqrt(-ln(tol)/beta)`.
pub fn support_radius(beta: f64, tol: f64) -> f64 {
    (-tol.ln() / beta).sqrt()
}

/// A uniform cell grid over a set of points, rebuilt in O(N).
#[derive(Debug, Clone, Default)]
pub struct CellGrid {}

impl CellGrid {
    /// (Re)build over `points` with cells of side `cell` \[m\], reusing the allocation.
    pub fn rebuild(&mut self, _points: &[Vec2], _cell: f64) {
        unimplemented!()
    }
    /// Indices of the points within distance `r` of `x`, sorted ascending, written to `out`.
    pub fn query(&self, _points: &[Vec2], _x: Vec2, _r: f64, _out: &mut Vec<u32>) {
        unimplemented!()
    }
}
