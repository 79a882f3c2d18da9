//! Boundary conditions: prescribed nodal motion (essential conditions imposed on the nodes
//! directly, thanks to the Kronecker-delta property of LME at the boundary), dead-load
//! tractions on boundary edges (the `Γ_t` term of eq. 15) and gravity (the `ρ g` term).

use crate::Vec2;
use serde::{Deserialize, Serialize};

/// Time history `s(t)` scaling an amplitude; every law starts at 0 and reaches 1 at `duration`
/// (then holds), except [`TimeLaw::Constant`] which is 1 throughout.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum TimeLaw {
    /// `s = 1` at all times (a fixed support when the amplitude is 0).
    #[default]
    Constant,
    /// `s = t / T` up to `T`, then 1.
    Linear,
    /// `s = (t / T)^2` up to `T`, then 1 (the footing settlement law of section 4.1).
    Quadratic,
    /// `s = 3 (t/T)^2 - 2 (t/T)^3` up to `T`, then 1: smooth start and end, for quasi-static loading.
    Smooth,
}

impl TimeLaw {
    /// `(s, ds/dt, d2s/dt2)` at time `t` \[s\] for a law of duration `duration` \[s\].
    pub fn eval(self, t: f64, duration: f64) -> (f64, f64, f64) {
        if matches!(self, TimeLaw::Constant) {
            return (1.0, 0.0, 0.0);
        }
        if t >= duration {
            return (1.0, 0.0, 0.0);
        }
        let t = t.max(0.0);
        let d = duration;
        let r = t / d;
        match self {
            TimeLaw::Constant => unreachable!(),
            TimeLaw::Linear => (r, 1.0 / d, 0.0),
            TimeLaw::Quadratic => (r * r, 2.0 * r / d, 2.0 / (d * d)),
            TimeLaw::Smooth => (3.0 * r * r - 2.0 * r * r * r, (6.0 * r - 6.0 * r * r) / d, (6.0 - 12.0 * r) / (d * d)),
        }
    }
}

/// Prescribed displacement of one component of a set of nodes: `u(t) = amplitude * s(t)`.
#[derive(Debug, Clone, PartialEq)]
pub struct PrescribedMotion {
    /// Node indices.
    pub nodes: Vec<u32>,
    /// Component: 0 = x, 1 = y.
    pub component: usize,
    /// Final displacement \[m\] (0 for a fixed support).
    pub amplitude: f64,
    /// Time law.
    pub law: TimeLaw,
    /// Duration of the law \[s\].
    pub duration: f64,
}

impl PrescribedMotion {
    /// `(u, v, a)` of the prescribed component at time `t`.
    pub fn at(&self, t: f64) -> (f64, f64, f64) {
        let (s, ds, dds) = self.law.eval(t, self.duration);
        (self.amplitude * s, self.amplitude * ds, self.amplitude * dds)
    }
}

/// A rigid load-controlled footing: its nodes move together along `component` (one rigid degree
/// of freedom, the other component of each node stays free, i.e. smooth), driven by the force
/// `force * s(t)` plus the weight of the footing's own `mass`. Its equation of motion is the sum of
/// those of its nodes: `(sum_a m_a + M) a = sum_a (f_ext - f_int)_a + F(t) + M g - alpha (...) v`.
/// The Gershgorin bound of the stable step holds for it: the ratio of the summed row sums to the
/// summed masses never exceeds the largest ratio of its nodes.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidLoad {
    /// Node indices.
    pub nodes: Vec<u32>,
    /// Component: 0 = x, 1 = y.
    pub component: usize,
    /// Force at full load on the modelled nodes, along `+component` \[N/m\] (negative pushes down).
    pub force: f64,
    /// Time law of the force.
    pub law: TimeLaw,
    /// Duration of the law \[s\].
    pub duration: f64,
    /// Mass of the footing itself on top of the soil's nodal masses \[kg/m\] (0: massless).
    pub mass: f64,
}

impl RigidLoad {
    /// The applied force at time `t` \[N/m\].
    pub fn force_at(&self, t: f64) -> f64 {
        self.force * self.law.eval(t, self.duration).0
    }
}

/// A dead-load traction on boundary edges, lumped to the edge nodes by the edge length in the
/// reference configuration (each end gets half).
#[derive(Debug, Clone, PartialEq)]
pub struct Traction {
    /// Boundary edges `[a, b]`.
    pub edges: Vec<[u32; 2]>,
    /// Traction vector at full load \[Pa\] (force per unit length per unit thickness).
    pub traction: Vec2,
    /// Time law.
    pub law: TimeLaw,
    /// Duration of the law \[s\].
    pub duration: f64,
}

impl Traction {
    /// Add the nodal forces at time `t` to `f` \[N/m\], with reference vertex positions `x0`.
    pub fn add_forces(&self, x0: &[Vec2], t: f64, f: &mut [Vec2]) {
        let (s, _, _) = self.law.eval(t, self.duration);
        for &[a, b] in &self.edges {
            let l = (x0[b as usize] - x0[a as usize]).norm();
            let half = self.traction * (0.5 * l * s);
            f[a as usize] += half;
            f[b as usize] += half;
        }
    }

    /// Total force at full load \[N/m\].
    pub fn resultant(&self, x0: &[Vec2]) -> Vec2 {
        let l: f64 = self.edges.iter().map(|&[a, b]| (x0[b as usize] - x0[a as usize]).norm()).sum();
        self.traction * l
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn laws_are_consistent_with_their_derivatives() {
        for law in [TimeLaw::Linear, TimeLaw::Quadratic, TimeLaw::Smooth] {
            let d = 2.0;
            let h = 1e-6;
            for &t in &[0.3, 1.0, 1.7] {
                let (s, ds, dds) = law.eval(t, d);
                let (sp, dsp, _) = law.eval(t + h, d);
                let (sm, dsm, _) = law.eval(t - h, d);
                assert!((ds - (sp - sm) / (2.0 * h)).abs() < 1e-6);
                assert!((dds - (dsp - dsm) / (2.0 * h)).abs() < 1e-5);
                assert!((0.0..=1.0).contains(&s));
            }
            assert_eq!(law.eval(0.0, d).0, 0.0);
            assert_eq!(law.eval(d, d).0, 1.0);
        }
    }
}
