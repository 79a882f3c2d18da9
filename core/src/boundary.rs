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
    /// A rigid smooth base of fixed width that moves with this motion (along y) and presses on
    /// the soil through [`RigidBase`] contact instead of imposing the motion on `nodes` (which is
    /// then empty). `None`: the motion is imposed on `nodes`.
    pub base: Option<RigidBase>,
}

impl PrescribedMotion {
    /// `(u, v, a)` of the prescribed component at time `t`.
    pub fn at(&self, t: f64) -> (f64, f64, f64) {
        let (s, ds, dds) = self.law.eval(t, self.duration);
        (self.amplitude * s, self.amplitude * ds, self.amplitude * dds)
    }
}

/// Stiffness factor of the [`RigidBase`] penalty: `k = BASE_PENALTY * M / h`, with `M` the
/// p-wave modulus of the soil and `h` the shortest surface edge at the start. At 1 the penalty
/// adds about the stiffness of one cell to a surface node (the stable step shrinks by a few per
/// cent) and the soil sinks into the base by `q h / M` (2.4e-5 m under footing_vm's Prandtl
/// pressure at 80 divisions, 0.24% of the settlement of 10 mm at which the load is read).
pub const BASE_PENALTY: f64 = 1.0;

/// A rigid, smooth, flat base of fixed width `x` at height `y0 + u(t)` (the footing of a
/// [`PrescribedMotion`] with a base), pressing down on the soil's surface edges (`edges`) with the
/// penalty pressure `k max(0, y(s) - y_b)` wherever a surface edge lies inside `x` and above the
/// base. The pressure is integrated over the part of every edge that lies inside `x` (two Gauss
/// points on the penetrating part, exact for the linear gap), and each edge's force goes to its
/// two nodes with the linear weights. A node that slides out from under the edge of the base
/// therefore loses its share continuously, as the part of its edges under the base shrinks, not
/// at once: the loaded width is the base's, whatever the nodes do. (With the footing as a set of
/// prescribed nodes, a smooth footing's nodes slide outward with the soil and its width grows:
/// 11-15% of footing_vm's half-width by u = 0.2 m; releasing a node that passes the edge drops
/// the load by a node's share at once.) The base only pushes (unilateral) and is frictionless.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidBase {
    /// Horizontal extent of the base \[m\] (fixed in space).
    pub x: [f64; 2],
    /// Height of the base at zero displacement \[m\].
    pub y0: f64,
    /// Surface edges of the soil the base can press on (reference top surface at `y0`).
    pub edges: Vec<[u32; 2]>,
    /// The nodes of `edges` whose reference position lies in the footing's region: those whose
    /// base force makes the footing's reaction.
    pub nodes: Vec<u32>,
    /// Penalty stiffness `k` \[Pa/m\].
    pub stiffness: f64,
}

impl RigidBase {
    /// Add the base's forces at base height `yb` to `f` and the Gershgorin row sums of its
    /// penalty (`k int N_a dx` over the edges' parts inside the base) to `rows`, for nodes at `x`.
    pub fn add_forces(&self, x: &[Vec2], yb: f64, f: &mut [Vec2], rows: &mut [f64]) {
        for &[a, c] in &self.edges {
            let (a, c) = (a as usize, c as usize);
            let Some(e) = self.edge_force(x[a], x[c], yb) else { continue };
            rows[a] += e.rows[0];
            rows[c] += e.rows[1];
            f[a].y -= e.force[0];
            f[c].y -= e.force[1];
        }
    }

    /// The penalty of one surface edge from `xa` to `xc` against the base at height `yb`: the
    /// downward forces on its two nodes and their Gershgorin rows; `None` where the edge has no
    /// part inside the base's width.
    pub fn edge_force(&self, xa: Vec2, xc: Vec2, yb: f64) -> Option<EdgeForce> {
        let (lo, hi) = (self.x[0].min(self.x[1]), self.x[0].max(self.x[1]));
        let k = self.stiffness;
        let dx = xc.x - xa.x;
        if dx.abs() <= 1e-12 * (hi - lo) {
            return None; // an edge standing upright has no width under a flat base
        }
        // Part of the edge inside [lo, hi], as parameters s of x(s) = xa + s (xc - xa).
        let (s_lo, s_hi) = ((lo - xa.x) / dx, (hi - xa.x) / dx);
        let (s0, s1) = (s_lo.min(s_hi).max(0.0), s_lo.max(s_hi).min(1.0));
        if s1 <= s0 {
            return None;
        }
        let w = dx.abs();
        // Row sums: k int N dx over the part inside the base, touching or not.
        let (i0, i1) = (s1 - s0, 0.5 * (s1 * s1 - s0 * s0));
        let mut out = EdgeForce { rows: [k * w * (i0 - i1), k * w * i1], force: [0.0; 2] };
        // Penetration pen(s) = y(s) - yb, linear; keep the part where it is positive.
        let (pa, pc) = (xa.y - yb, xc.y - yb);
        let (mut t0, mut t1) = (s0, s1);
        if pa <= 0.0 && pc <= 0.0 {
            return Some(out);
        } else if pa <= 0.0 || pc <= 0.0 {
            let r = pa / (pa - pc);
            if pa <= 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
            if t1 <= t0 {
                return Some(out);
            }
        }
        // Two-point Gauss on [t0, t1]: exact for the product of two linear functions.
        let (m, h) = (0.5 * (t0 + t1), 0.5 * (t1 - t0));
        let g = h / 3f64.sqrt();
        let (mut fa, mut fc) = (0.0, 0.0);
        for s in [m - g, m + g] {
            let q = k * (pa + s * (pc - pa)) * w * h;
            fa += q * (1.0 - s);
            fc += q * s;
        }
        out.force = [fa, fc];
        Some(out)
    }
}

/// What one surface edge gets from a [`RigidBase`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EdgeForce {
    /// Gershgorin row sums of its two nodes \[N/m^2\].
    pub rows: [f64; 2],
    /// Downward force on its two nodes \[N/m\] (the base pushes along -y).
    pub force: [f64; 2],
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

    /// A surface of `n` edges from x = 0 to 2 at heights `y`, under a base over x in [0, 1].
    fn base_on(y: &[f64]) -> (RigidBase, Vec<Vec2>) {
        let n = y.len() - 1;
        let x: Vec<Vec2> = y.iter().enumerate().map(|(i, &y)| Vec2::new(2.0 * i as f64 / n as f64, y)).collect();
        let edges = (0..n as u32).map(|i| [i, i + 1]).collect();
        let base = RigidBase { x: [0.0, 1.0], y0: 0.0, edges, nodes: (0..=n as u32).collect(), stiffness: 1e6 };
        (base, x)
    }

    fn forces(base: &RigidBase, x: &[Vec2], yb: f64) -> (Vec<Vec2>, Vec<f64>) {
        let (mut f, mut rows) = (vec![Vec2::zeros(); x.len()], vec![0.0; x.len()]);
        base.add_forces(x, yb, &mut f, &mut rows);
        (f, rows)
    }

    #[test]
    fn rigid_base_presses_over_its_own_width_only() {
        // A level surface 1 mm above the base: the penalty pressure k d acts on x in [0, 1]
        // exactly, whatever the nodes, and pushes down.
        for n in [2, 4, 7] {
            let (base, x) = base_on(&vec![1e-3; n + 1]);
            let (f, rows) = forces(&base, &x, 0.0);
            let total: f64 = f.iter().map(|v| v.y).sum();
            assert!((total + 1e6 * 1e-3 * 1.0).abs() < 1e-9, "{n} edges: {total}");
            assert!(f.iter().all(|v| v.x == 0.0 && v.y <= 0.0));
            // Row sums: k times the width under the base.
            assert!((rows.iter().sum::<f64>() - 1e6).abs() < 1e-6);
            // Nodes beyond the base get nothing (the first node past x = 1 shares the straddling edge).
            for (a, p) in x.iter().enumerate() {
                let next_inside = a > 0 && x[a - 1].x < 1.0;
                if p.x > 1.0 && !next_inside {
                    assert_eq!(f[a].y, 0.0);
                }
            }
        }
        // Below the base, or with the base lifted off: no force.
        let (base, x) = base_on(&[-1e-3; 5]);
        assert!(forces(&base, &x, 0.0).0.iter().all(|v| v.y == 0.0));
    }

    #[test]
    fn rigid_base_force_is_linear_in_the_gap_and_exact_where_it_crosses() {
        // One edge across the base from 0 to 2 (only [0, 1] under it), penetrating by 2 mm at x = 0
        // and rising out of contact at x = 2/3: pen(x) = 2e-3 (1 - 1.5 x).
        let (base, x) = base_on(&[2e-3, -4e-3]);
        let (f, _) = forces(&base, &x, 0.0);
        // int_0^{2/3} k pen(x) dx = k 2e-3 / 3, shared by the weights 1 - x/2 and x/2.
        let total = -(f[0].y + f[1].y);
        assert!((total - 1e6 * 2e-3 / 3.0).abs() < 1e-9, "{total}");
        let moment = -f[1].y * 2.0; // int x k pen(x) dx = k 2e-3 (x^2/2 - x^3/2) at 2/3
        assert!((moment - 1e6 * 2e-3 * (2.0 / 9.0 - 4.0 / 27.0)).abs() < 1e-9, "{moment}");
    }

    #[test]
    fn a_node_sliding_out_from_under_the_base_loses_its_share_continuously() {
        // Three nodes at x = 0, xe, 2 on a level surface 1 mm up; xe slides from 0.9 to 1.1 past
        // the base's edge at x = 1. The force on it falls smoothly, and the total stays k d b.
        let mut last = None;
        for i in 0..=40 {
            let xe = 0.9 + 0.2 * i as f64 / 40.0;
            let x = vec![Vec2::new(0.0, 1e-3), Vec2::new(xe, 1e-3), Vec2::new(2.0, 1e-3)];
            let base =
                RigidBase { x: [0.0, 1.0], y0: 0.0, edges: vec![[0, 1], [1, 2]], nodes: vec![0, 1, 2], stiffness: 1e6 };
            let (f, _) = forces(&base, &x, 0.0);
            let total: f64 = f.iter().map(|v| v.y).sum();
            assert!((total + 1e3).abs() < 1e-9);
            if let Some(prev) = last {
                let change: f64 = f[1].y - prev;
                assert!(change.abs() < 0.05 * 1e3 / 2.0, "step of {change} N/m at xe = {xe}");
            }
            last = Some(f[1].y);
        }
    }
}
