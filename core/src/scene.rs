//! Scene files: the TOML description of a run, read with serde. Unknown keys are refused; every
//! error names the key, the value and the reason. All units SI.
//!
//! A scene names what the run contains, and nothing else costs: no F-bar unless `solver.fbar`,
//! no remapping unless `solver.remap` (and only once a stretch passes the tolerance), no plastic
//! history for elastic materials.
//!
//! ```toml
//! name = "cook_membrane"
//! [mesh]
//! kind = "cook"          # "rectangle" | "cook"
//! divisions = 16         # elements per side (rectangle: along the width)
//! element = "quad"       # "quad" | "tri"
//! [material]
//! model = "neo_hookean"
//! young_modulus = 240.565e6
//! poisson_ratio = 0.49999
//! density = 1000.0
//! [solver]
//! end_time = 2e-3
//! damping = 2e4
//! [[fixed]]
//! region = { x = [0.0, 0.0] }
//! components = "xy"
//! [[traction]]
//! region = { x = [0.048, 0.048] }
//! traction = [0.0, 6.25e6]
//! law = "smooth"
//! duration = 1e-3
//! [[result]]
//! name = "tip_displacement_y"
//! kind = "node_displacement"
//! at = [0.048, 0.060]
//! component = "y"
//! reference = 6.9e-3
//! ```

use crate::boundary::{BaseBox, PrescribedMotion, RigidBase, RigidLoad, TimeLaw, Traction, BASE_PENALTY};
#[cfg(feature = "contact")]
use crate::contact::{Contact, ContactPair, Master, Wall};
use crate::discretization::{CellKind, Mesh, Quadrature};
use crate::integrator::{Model, RemapBeta, Settings, StableStep, StepError};
use crate::material::common::{Hardening, Perzyna};
use crate::material::drucker_prager::{DpFit, DruckerPrager};
use crate::material::j2::J2;
use crate::material::neo_hookean::NeoHookean;
use crate::material::tresca::Tresca;
use crate::material::{Material, MaterialError, MaterialModel};
use crate::quasi_static::{Mode, Newton};
use crate::rigid_footing::RigidFooting;
use crate::Vec2;
use serde::{Deserialize, Serialize};
use std::path::Path;
use thiserror::Error;

/// Why a scene could not be read or built.
#[derive(Debug, Error)]
pub enum SceneError {
    #[error("cannot read scene file {path}: {source}")]
    Io { path: String, source: std::io::Error },
    #[error("scene is not valid TOML: {0}")]
    Syntax(String),
    #[error("scene key `{key}`: {reason}")]
    Key { key: String, reason: String },
    #[error("scene key `{key}` = {value}: {reason}")]
    Invalid { key: String, value: String, reason: String },
    #[error("scene key `material`: {0}")]
    Material(#[from] MaterialError),
    #[error("building the model: {0}")]
    Build(#[from] StepError),
}

fn invalid(key: &str, value: impl std::fmt::Display, reason: &str) -> SceneError {
    SceneError::Invalid { key: key.into(), value: value.to_string(), reason: reason.into() }
}

/// A whole scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Name of the case (as in BENCHMARKS.md).
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    pub mesh: MeshSpec,
    pub material: MaterialSpec,
    pub solver: SolverSpec,
    /// Fixed supports (zero prescribed displacement).
    #[serde(default)]
    pub fixed: Vec<FixedSpec>,
    /// Prescribed nodal displacements.
    #[serde(default)]
    pub prescribed: Vec<PrescribedSpec>,
    /// Dead-load tractions on boundary edges.
    #[serde(default)]
    pub traction: Vec<TractionSpec>,
    /// Initial conditions.
    #[serde(default)]
    pub initial: InitialSpec,
    /// Quantities of interest reported at the end.
    #[serde(default)]
    pub result: Vec<ResultSpec>,
    /// What the run writes.
    #[serde(default)]
    pub output: OutputSpec,
    /// Further bodies, each with its own mesh and material. The scene's `mesh` and `material` are
    /// body 0; `body[i]` is body `i + 1`.
    #[serde(default)]
    pub body: Vec<BodySpec>,
    /// Rigid walls (contact masters with prescribed motion, section 2.4).
    #[serde(default)]
    pub wall: Vec<WallSpec>,
    /// Master-slave contact between bodies (section 2.4).
    #[serde(default)]
    pub contact: Vec<ContactSpec>,
    /// A rigid footing with three degrees of freedom, V, H and M ([`crate::rigid_footing`]):
    /// the scene's footing, in place of a `[[prescribed]]` one. Default: none.
    #[serde(default)]
    pub footing: Option<FootingSpec>,
}

/// The base of a `[footing]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum BaseKind {
    /// The base nodes move with the footing in both components (no slip; tension allowed).
    #[default]
    Rough,
    /// The base nodes follow the footing vertically only and slide freely (no horizontal load).
    Smooth,
}

/// What drives one degree of freedom of a `[footing]`: a `displacement` \[m; rad for the
/// rotation\] or a `load` \[N/m; N m/m for the moment\] at the end of the law (one of the two;
/// neither: held at zero displacement), reached by `law` over `duration`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct DriveSpec {
    #[serde(default)]
    pub displacement: Option<f64>,
    #[serde(default)]
    pub load: Option<f64>,
    /// Default `"linear"`.
    #[serde(default)]
    pub law: Option<TimeLaw>,
    /// \[s\]. Default `solver.end_time`.
    #[serde(default)]
    pub duration: Option<f64>,
}

/// A rigid strip footing with three degrees of freedom on the soil's surface
/// ([`crate::rigid_footing`]): settlement `w` (positive down), horizontal displacement `u` (along
/// +x) and rotation `theta` (counter-clockwise) about the centre of its base, each prescribed or
/// loaded by V (positive down), H (along +x) and M (counter-clockwise). It needs the whole
/// footing in the model (no symmetric half) and plane strain; load control needs
/// `solver.mode = "quasi_static"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FootingSpec {
    /// Horizontal extent of the base \[m\]: the surface nodes with x in it are its nodes.
    pub x: [f64; 2],
    /// Height of the base \[m\]. Default: the top of the mesh.
    #[serde(default)]
    pub y: Option<f64>,
    /// Default `"rough"`.
    #[serde(default)]
    pub base: BaseKind,
    /// Settlement `w` \[m, positive down\] or the vertical load V \[N/m, positive down\].
    #[serde(default)]
    pub vertical: DriveSpec,
    /// Horizontal displacement `u` \[m\] or the horizontal load H \[N/m\], along +x.
    #[serde(default)]
    pub horizontal: DriveSpec,
    /// Rotation `theta` \[rad\] or the moment M \[N m/m\], counter-clockwise, about the base's centre.
    #[serde(default)]
    pub rotation: DriveSpec,
}

impl FootingSpec {
    /// The drives of `(w, u, theta)`, with the defaults of `end_time`.
    pub fn drives(&self, end_time: f64) -> [crate::rigid_footing::Drive; 3] {
        use crate::rigid_footing::Drive;
        [self.vertical, self.horizontal, self.rotation].map(|d| {
            let law = d.law.unwrap_or(TimeLaw::Linear);
            let duration = d.duration.unwrap_or(end_time);
            match (d.displacement, d.load) {
                (_, Some(l)) => Drive { control: Control::Load, amplitude: l, law, duration },
                (Some(u), None) => Drive { control: Control::Displacement, amplitude: u, law, duration },
                (None, None) => Drive::held(),
            }
        })
    }

    /// Check the footing against the rest of the scene.
    fn validate(&self, scene: &Scene) -> Result<(), SceneError> {
        if !(self.x.iter().all(|v| v.is_finite()) && self.x[1] > self.x[0]) {
            return Err(invalid("footing.x", format!("{:?}", self.x), "needs two finite bounds, the lower first"));
        }
        if let Some(y) = self.y.filter(|y| !y.is_finite()) {
            return Err(invalid("footing.y", y, "must be finite"));
        }
        let quasi_static = scene.solver.mode == crate::quasi_static::Mode::QuasiStatic;
        for (name, d) in [("vertical", self.vertical), ("horizontal", self.horizontal), ("rotation", self.rotation)] {
            let key = format!("footing.{name}");
            if d.displacement.is_some() && d.load.is_some() {
                return Err(SceneError::Key {
                    key,
                    reason: "both a displacement and a load are given: a component is either prescribed or loaded"
                        .into(),
                });
            }
            for (k, v) in [("displacement", d.displacement), ("load", d.load), ("duration", d.duration)] {
                if let Some(v) = v.filter(|v| !v.is_finite()) {
                    return Err(invalid(&format!("{key}.{k}"), v, "must be finite"));
                }
            }
            if let Some(t) = d.duration.filter(|t| *t <= 0.0) {
                return Err(invalid(&format!("{key}.duration"), t, "must be > 0"));
            }
            if d.load.is_some() && !quasi_static {
                return Err(SceneError::Key {
                    key: format!("{key}.load"),
                    reason: "load control of the [footing] needs solver.mode = \"quasi_static\": the explicit solver \
                             would need the footing's own mass and inertia, which it does not model (prescribe the \
                             displacement, or use [[prescribed]] with control = \"load\" for a vertical load)"
                        .into(),
                });
            }
        }
        if self.base == BaseKind::Smooth
            && (self.horizontal.load.is_some_and(|l| l != 0.0)
                || self.horizontal.displacement.is_some_and(|u| u != 0.0))
        {
            return Err(SceneError::Key {
                key: "footing.horizontal".into(),
                reason: "a smooth base carries no horizontal load and does not drive the soil sideways: choose footing.base = \"rough\"".into(),
            });
        }
        if scene.solver.kinematics == KinematicsSpec::Axisymmetric {
            return Err(SceneError::Key {
                key: "footing".into(),
                reason:
                    "the [footing] with V, H and M is plane strain: an axisymmetric (circular) footing has only its \
                         vertical degree of freedom; use [[prescribed]] (examples/scenes/footing_circular.toml)"
                        .into(),
            });
        }
        if !scene.prescribed.is_empty() {
            return Err(SceneError::Key {
                key: "footing".into(),
                reason: "a scene has one footing: the [footing] table or a [[prescribed]] entry, not both".into(),
            });
        }
        Ok(())
    }
}

/// A further body: its own background mesh and material.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodySpec {
    /// Free name.
    #[serde(default)]
    pub name: String,
    pub mesh: MeshSpec,
    pub material: MaterialSpec,
    /// Initial velocity of the body's nodes \[m/s\]; default the scene's `initial.velocity`.
    #[serde(default)]
    pub velocity: Option<[f64; 2]>,
    /// Keep the body's nodal spacing the scene mesh's as the resolution changes: the body is
    /// meshed with `round(width / h)` divisions (at least 1) instead of its own
    /// `mesh.divisions`, `h` being the scene mesh's spacing along x (`mesh.width /
    /// mesh.divisions`, divided by `mesh.refine`'s x factor where that mesh is graded along x, the
    /// spacing of its fine part). Both meshes must be rectangles. Default false (the body's own
    /// `mesh.divisions`). Why: a footing body meshed finer than the soil under it chatters on it
    /// (a soft soil at 40 divisions with the footing at half the soil's spacing: the load jumps
    /// by up to 38% of q_u from step to step; matched, 0.08%), and one meshed coarser lets the
    /// two contact passes fight over soil nodes caught at its corner (footing_dp_body at 64
    /// divisions with 4 footing divisions stops on the energy check), so a scene refined by
    /// `mesh.divisions` alone (`otm curve`, the FMU's divisions) must refine its footing too.
    #[serde(default)]
    pub match_spacing: bool,
}

impl BodySpec {
    /// The body's mesh as it is built in `scene`: its own, or with the divisions that match the
    /// scene mesh's spacing ([`BodySpec::match_spacing`]).
    pub fn mesh_in(&self, scene: &MeshSpec) -> MeshSpec {
        let mut m = self.mesh.clone();
        if self.match_spacing {
            let fx = scene.refine.as_ref().filter(|r| r.x.is_some()).map_or(1.0, |r| r.factor.xy()[0]);
            let h = scene.width.unwrap_or(1.0) / scene.divisions as f64 / fx;
            m.divisions = (m.width.unwrap_or(1.0) / h).round().max(1.0) as usize;
        }
        m
    }
}

/// A rigid straight wall from `from` to `to` \[m\]; the admissible side is on the left of
/// `from -> to` (a floor runs in +x). It moves by `displacement * law(t / duration)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallSpec {
    pub from: [f64; 2],
    pub to: [f64; 2],
    /// Coulomb friction coefficient. Default 0 (frictionless).
    #[serde(default)]
    pub friction: f64,
    /// Bodies the wall acts on (their boundary nodes are the slaves). Default all.
    #[serde(default)]
    pub bodies: Option<Vec<usize>>,
    /// Final displacement \[m\]. Default none.
    #[serde(default)]
    pub displacement: [f64; 2],
    #[serde(default)]
    pub law: TimeLaw,
    /// \[s\]
    #[serde(default = "d_one")]
    pub duration: f64,
    /// Whether nodes may leave the wall again. Default true (unilateral contact, section 2.4);
    /// false: a node that touched the wall stays on it and only slides.
    #[serde(default = "d_true")]
    pub separation: bool,
}

/// Contact of the boundary nodes of body `slave` against the boundary edges of body `master`.
/// List a pair twice with the roles swapped for a symmetric, two-pass treatment (see `contact`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSpec {
    pub master: usize,
    pub slave: usize,
    /// Coulomb friction coefficient. Default 0 (frictionless).
    #[serde(default)]
    pub friction: f64,
}

/// Kinematics of the 2D model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum KinematicsSpec {
    #[default]
    PlaneStrain,
    /// x = r, y = z (see `Settings::axisymmetric`).
    Axisymmetric,
}

/// Kind of background mesh.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MeshKind {
    /// `width` x `height` rectangle at `origin`.
    Rectangle,
    /// Cook's tapered panel, corners (0,0) (48,44) (48,60) (0,44) mm.
    Cook,
}

/// The background mesh.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshSpec {
    pub kind: MeshKind,
    /// Divisions per side (Cook) or along the width (rectangle). The resolution knob.
    pub divisions: usize,
    /// Divisions along the height of a rectangle; default keeps the cells square.
    #[serde(default)]
    pub divisions_y: Option<usize>,
    /// Cell shape: `quad` (default), `tri` (a diagonal per quad) or `crossed` (both diagonals).
    #[serde(default = "default_element")]
    pub element: CellKind,
    /// Rectangle width \[m\].
    #[serde(default)]
    pub width: Option<f64>,
    /// Rectangle height \[m\].
    #[serde(default)]
    pub height: Option<f64>,
    /// Rectangle lower-left corner \[m\]. Default (0, 0).
    #[serde(default)]
    pub origin: [f64; 2],
    /// Cells per side of an F-bar patch (a triangle pair counts as one cell). Default 1: the two
    /// triangles of a quad, or one quad (no averaging for quads). Larger patches leave volumetric
    /// modes inside the patch that cost no energy once the deviatoric stiffness is gone (perfect
    /// plasticity): a J2 block in plane-strain compression then yields 30% low.
    #[serde(default = "default_patch")]
    pub fbar_patch: usize,
    /// Material points per cell: `centroid` (default, the paper: one per cell) or `three_point`
    /// (three per triangle; see [`Quadrature`] for what each does and costs).
    #[serde(default)]
    pub quadrature: Quadrature,
    /// A graded rectangle: finer cells in a region (see [`RefineSpec`]). Default none: the
    /// uniform `divisions` by `divisions_y` grid.
    #[serde(default)]
    pub refine: Option<RefineSpec>,
}

/// Grading of a rectangle mesh towards a region, for instance
/// `refine = { x = [-1.6, 1.6], y = [-1.2, 0.0], factor = 4 }`: a tensor-product grid whose
/// spacing is `h / factor` inside the x and y intervals, growing geometrically by `growth` per cell
/// outside them to the coarse spacing `h` of `divisions` (x: `width / divisions`, y:
/// `height / divisions_y`), which stays the resolution knob. Every cell is still a rectangle split
/// into the same pair of triangles (one F-bar patch), and node lines land exactly on the mesh
/// edges, on the interval bounds and on every bound of the scene's regions on the mesh's body
/// (`[[fixed]]`, `[[prescribed]]`, `[[traction]]`, the `[footing]`'s x range and height), so that
/// region selections still find their lines. An axis without an interval stays uniform (as
/// without `refine`). The cells where the fine strip of one axis crosses the coarse part of the
/// other are stretched up to an aspect of `factor`; their LME locality follows their shortest edge
/// (`gamma / h_min^2`). Why the grading (footing_vhm, Tresca): the slip surfaces of sliding and
/// rotation are 2 to 3 cells thick, and H and M converge as O(h) on uniform meshes (+39% / +19.5% in
/// H at 32 / 64 divisions); see [`crate::discretization::Grading`] for how the lines are placed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RefineSpec {
    /// The fine interval along x \[m\], lower bound first. Default none: x uniform.
    #[serde(default)]
    pub x: Option<[f64; 2]>,
    /// The fine interval along y \[m\], lower bound first. Default none: y uniform.
    #[serde(default)]
    pub y: Option<[f64; 2]>,
    /// Coarse over fine spacing, in 1..=64: one number for both axes, or `[fx, fy]`.
    pub factor: RefineFactor,
    /// Ratio of the widths of neighbouring cells in the transition, in (1, 2]. Default 1.2.
    #[serde(default = "default_growth")]
    pub growth: f64,
}

/// `refine.factor`: one number for both axes, or `[fx, fy]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum RefineFactor {
    Both(f64),
    Each([f64; 2]),
}

impl RefineFactor {
    /// The factors along x and y.
    pub fn xy(self) -> [f64; 2] {
        match self {
            RefineFactor::Both(f) => [f, f],
            RefineFactor::Each(f) => f,
        }
    }
}

fn default_growth() -> f64 {
    1.2
}

impl MeshSpec {
    /// Check the ranges; `key` names the table in errors.
    pub fn validate(&self, key: &str) -> Result<(), SceneError> {
        let m = self;
        if m.divisions == 0 || m.divisions > 4096 {
            return Err(invalid(&format!("{key}.divisions"), m.divisions, "must lie in 1..=4096"));
        }
        if m.fbar_patch == 0 {
            return Err(invalid(&format!("{key}.fbar_patch"), m.fbar_patch, "must be >= 1"));
        }
        if m.quadrature == Quadrature::ThreePoint && m.element == CellKind::Quad {
            return Err(SceneError::Key {
                key: format!("{key}.quadrature"),
                reason: "\"three_point\" places three points in a triangle: it needs element = \"tri\" or \"crossed\""
                    .into(),
            });
        }
        if m.kind == MeshKind::Rectangle {
            for (k, v) in [("width", m.width), ("height", m.height)] {
                let k = format!("{key}.{k}");
                match v {
                    None => return Err(SceneError::Key { key: k, reason: "required for a rectangle".into() }),
                    Some(v) if !(v.is_finite() && v > 0.0) => return Err(invalid(&k, v, "must be finite and > 0")),
                    _ => {}
                }
            }
        }
        if let Some(r) = &m.refine {
            let k = format!("{key}.refine");
            if m.kind != MeshKind::Rectangle {
                return Err(SceneError::Key { key: k, reason: "grades a rectangle mesh only".into() });
            }
            if r.x.is_none() && r.y.is_none() {
                return Err(SceneError::Key { key: k, reason: "needs an interval x or y (or both)".into() });
            }
            let (w, h) = (m.width.unwrap_or(1.0), m.height.unwrap_or(1.0));
            for (axis, iv, lo) in [("x", r.x, m.origin[0]), ("y", r.y, m.origin[1])] {
                let size = if axis == "x" { w } else { h };
                if let Some([a, b]) = iv {
                    if !(a.is_finite() && b.is_finite() && b > a) {
                        return Err(invalid(
                            &format!("{k}.{axis}"),
                            format!("[{a}, {b}]"),
                            "needs two finite bounds, the lower first",
                        ));
                    }
                    if b <= lo || a >= lo + size {
                        return Err(invalid(
                            &format!("{k}.{axis}"),
                            format!("[{a}, {b}]"),
                            &format!("lies outside the mesh's [{lo}, {}]", lo + size),
                        ));
                    }
                }
            }
            for f in r.factor.xy() {
                if !(f.is_finite() && (1.0..=64.0).contains(&f)) {
                    return Err(invalid(&format!("{k}.factor"), f, "must lie in 1..=64"));
                }
            }
            if !(r.growth.is_finite() && r.growth > 1.0 && r.growth <= 2.0) {
                return Err(invalid(&format!("{k}.growth"), r.growth, "must lie in (1, 2]"));
            }
            let [nx, ny] = self.graded_lines(&[], &[]).map(|l| l.len() - 1);
            if nx > 16384 || ny > 16384 {
                return Err(invalid(&k, format!("{nx} x {ny} cells"), "gives more than 16384 cells along a side"));
            }
        }
        Ok(())
    }

    /// Divisions along the height of a rectangle (`divisions_y`, or square cells).
    fn ny(&self) -> usize {
        let (w, h) = (self.width.unwrap_or(1.0), self.height.unwrap_or(1.0));
        self.divisions_y.unwrap_or(((self.divisions as f64) * h / w).round().max(1.0) as usize)
    }

    /// The node lines of a graded rectangle along x and y, with lines on `breaks_x` and
    /// `breaks_y` \[m\] where an axis is graded; an axis without an interval is uniform.
    pub fn graded_lines(&self, breaks_x: &[f64], breaks_y: &[f64]) -> [Vec<f64>; 2] {
        let (w, h) = (self.width.unwrap_or(1.0), self.height.unwrap_or(1.0));
        let r = self.refine.as_ref();
        let f = r.map_or([1.0, 1.0], |r| r.factor.xy());
        let growth = r.map_or(default_growth(), |r| r.growth);
        let axis = |lo: f64, size: f64, n: usize, iv: Option<[f64; 2]>, f: f64, breaks: &[f64]| match iv {
            Some(interval) => {
                crate::discretization::Grading { interval, factor: f, growth }.lines(lo, lo + size, n, breaks)
            }
            None => (0..=n).map(|i| lo + size * i as f64 / n as f64).collect(),
        };
        [
            axis(self.origin[0], w, self.divisions.max(1), r.and_then(|r| r.x), f[0], breaks_x),
            axis(self.origin[1], h, self.ny().max(1), r.and_then(|r| r.y), f[1], breaks_y),
        ]
    }

    /// The background mesh (a graded one without lines on region bounds: see [`Self::build_with`]).
    pub fn build(&self) -> Mesh {
        self.build_with(&[], &[])
    }

    /// The background mesh; a graded rectangle puts node lines on `breaks_x` and `breaks_y` \[m\]
    /// (the scene's region bounds), an ungraded mesh ignores them.
    pub fn build_with(&self, breaks_x: &[f64], breaks_y: &[f64]) -> Mesh {
        let m = self;
        match (m.kind, &m.refine) {
            (MeshKind::Cook, _) => Mesh::cook(m.divisions, m.element, m.fbar_patch),
            (MeshKind::Rectangle, None) => {
                let (w, h) = (m.width.unwrap_or(1.0), m.height.unwrap_or(1.0));
                Mesh::rectangle(Vec2::new(m.origin[0], m.origin[1]), w, h, m.divisions, m.ny(), m.element, m.fbar_patch)
            }
            (MeshKind::Rectangle, Some(_)) => {
                let [xs, ys] = self.graded_lines(breaks_x, breaks_y);
                Mesh::tensor_grid(&xs, &ys, m.element, m.fbar_patch)
            }
        }
        .with_quadrature(m.quadrature)
    }
}

fn default_element() -> CellKind {
    CellKind::Quad
}
fn default_patch() -> usize {
    1
}

/// The material of the body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, tag = "model", rename_all = "snake_case")]
pub enum MaterialSpec {
    /// Compressible Neo-Hookean.
    NeoHookean {
        /// \[Pa\]
        young_modulus: f64,
        poisson_ratio: f64,
        /// \[kg/m^3\]
        density: f64,
    },
    /// Finite-strain visco-plastic von Mises (Cuitiño-Ortiz).
    J2 {
        /// \[Pa\]
        young_modulus: f64,
        poisson_ratio: f64,
        /// \[kg/m^3\]
        density: f64,
        /// Uniaxial yield stress \[Pa\] (`c = yield / sqrt(3)` in Prandtl's formula).
        yield_stress: f64,
        #[serde(default)]
        hardening: HardeningSpec,
        #[serde(default)]
        viscosity: Option<PerzynaSpec>,
    },
    /// Finite-strain visco-plastic Drucker-Prager (Sanavia, Algorithm 3).
    DruckerPrager {
        /// \[Pa\]
        young_modulus: f64,
        poisson_ratio: f64,
        /// \[kg/m^3\]
        density: f64,
        /// \[Pa\]
        cohesion: f64,
        /// \[deg\]
        friction_angle: f64,
        /// \[deg\]
        dilatancy_angle: f64,
        /// Table 2 parameter set. Default plane strain.
        #[serde(default)]
        fit: FitSpec,
        #[serde(default)]
        hardening: HardeningSpec,
        #[serde(default)]
        viscosity: Option<PerzynaSpec>,
    },
    /// Finite-strain perfectly plastic Tresca (undrained soil; [`crate::material::tresca`]).
    Tresca {
        /// \[Pa\]
        young_modulus: f64,
        poisson_ratio: f64,
        /// \[kg/m^3\]
        density: f64,
        /// Undrained shear strength `c = s_u` \[Pa\] (`tau_1 - tau_3 <= 2c`).
        cohesion: f64,
    },
}

/// Isotropic hardening of the yield stress (J2) or cohesion (Drucker-Prager).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, tag = "kind", rename_all = "snake_case")]
pub enum HardeningSpec {
    /// No hardening.
    #[default]
    Perfect,
    /// `y0 + modulus eps_p` (negative modulus: softening) \[Pa\].
    Linear { modulus: f64 },
    /// `y0 (1 + eps_p / eps0)^(1/n)`.
    PowerLaw { eps0: f64, n: f64 },
}

impl From<HardeningSpec> for Hardening {
    fn from(h: HardeningSpec) -> Self {
        match h {
            HardeningSpec::Perfect => Hardening::Perfect,
            HardeningSpec::Linear { modulus } => Hardening::Linear { modulus },
            HardeningSpec::PowerLaw { eps0, n } => Hardening::PowerLaw { eps0, n },
        }
    }
}

/// Perzyna viscosity: strength times `(1 + mu rate)^epsilon`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PerzynaSpec {
    /// \[s\]
    pub mu: f64,
    /// Rate sensitivity in \[0, 1\].
    pub epsilon: f64,
}

/// Drucker-Prager fit to Mohr-Coulomb (Table 2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum FitSpec {
    #[default]
    PlaneStrain,
    OuterCone,
}

impl MaterialSpec {
    /// The model and its density \[kg/m^3\].
    pub fn build(&self) -> Result<(MaterialModel, f64), SceneError> {
        match *self {
            MaterialSpec::NeoHookean { young_modulus, poisson_ratio, density } => {
                check_density(density)?;
                Ok((MaterialModel::NeoHookean(NeoHookean::new(young_modulus, poisson_ratio)?), density))
            }
            MaterialSpec::J2 { young_modulus, poisson_ratio, density, yield_stress, hardening, viscosity } => {
                check_density(density)?;
                let v = viscosity.map(|v| Perzyna { mu: v.mu, epsilon: v.epsilon });
                Ok((
                    MaterialModel::J2(J2::new(young_modulus, poisson_ratio, yield_stress, hardening.into(), v)?),
                    density,
                ))
            }
            MaterialSpec::DruckerPrager {
                young_modulus,
                poisson_ratio,
                density,
                cohesion,
                friction_angle,
                dilatancy_angle,
                fit,
                hardening,
                viscosity,
            } => {
                check_density(density)?;
                let v = viscosity.map(|v| Perzyna { mu: v.mu, epsilon: v.epsilon });
                let fit = match fit {
                    FitSpec::PlaneStrain => DpFit::PlaneStrain,
                    FitSpec::OuterCone => DpFit::OuterCone,
                };
                let m = DruckerPrager::new(
                    young_modulus,
                    poisson_ratio,
                    cohesion,
                    friction_angle,
                    dilatancy_angle,
                    fit,
                    hardening.into(),
                    v,
                )?;
                Ok((MaterialModel::DruckerPrager(m), density))
            }
            MaterialSpec::Tresca { young_modulus, poisson_ratio, density, cohesion } => {
                check_density(density)?;
                Ok((MaterialModel::Tresca(Tresca::new(young_modulus, poisson_ratio, cohesion)?), density))
            }
        }
    }
}

fn check_density(d: f64) -> Result<(), SceneError> {
    if d.is_finite() && d > 0.0 {
        Ok(())
    } else {
        Err(invalid("material.density", d, "must be finite and > 0"))
    }
}

/// Solver settings (see [`Settings`] for the meaning and defaults).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverSpec {
    /// End of the run \[s\].
    pub end_time: f64,
    #[serde(default = "d_gamma")]
    pub gamma: f64,
    #[serde(default = "d_support")]
    pub support_tolerance: f64,
    #[serde(default = "d_true")]
    pub fbar: bool,
    #[serde(default = "d_true")]
    pub remap: bool,
    #[serde(default = "d_remap_tol")]
    pub remap_tolerance: f64,
    /// `reach` (default: beta kept, lowered only to reach the cell's vertices) or `stretch` (the
    /// paper's step 6.1.1); see `RemapBeta`.
    #[serde(default)]
    pub remap_beta: RemapBeta,
    #[serde(default = "d_cfl")]
    pub cfl: f64,
    /// `gershgorin` (default: the bound, every step) or `power` (a power-iteration estimate of
    /// the largest eigenvalue, `otm_core::stable_step`); `cfl` applies to either.
    #[serde(default)]
    pub stable_step: StableStep,
    /// Fixed time step \[s\]; default: the stable step.
    #[serde(default)]
    pub dt: Option<f64>,
    /// Mass-proportional damping \[1/s\].
    #[serde(default)]
    pub damping: f64,
    /// Gravity \[m/s^2\].
    #[serde(default)]
    pub gravity: [f64; 2],
    #[serde(default = "d_energy_tol")]
    pub energy_tolerance: f64,
    /// Cell stabilisation coefficient (see `Settings::stabilization`; 0 = the paper's scheme).
    #[serde(default = "d_stab")]
    pub stabilization: f64,
    /// Volumetric stabilisation of F-bar (see `Settings::volumetric_stabilization`; 0 = off).
    #[serde(default = "d_vol_stab")]
    pub volumetric_stabilization: f64,
    /// Explicit steps between fresh evaluations of every point's LME functions (see
    /// `Settings::lme_every`; 1 = every step, the paper's scheme). Default 2.
    #[serde(default = "d_lme_every")]
    pub lme_every: u32,
    /// Stop after this many steps (a guard against a run that would never end). Default 1e8.
    #[serde(default = "d_max_steps")]
    pub max_steps: u64,
    /// `plane_strain` (default) or `axisymmetric`.
    #[serde(default)]
    pub kinematics: KinematicsSpec,
    /// `dynamic` (default: explicit dynamics in physical time) or `quasi_static` (load
    /// increments driven to equilibrium, [`crate::quasi_static`]).
    #[serde(default)]
    pub mode: Mode,
    /// Quasi-static mode: equal time increments of the scene's laws over `end_time`. Default 20.
    #[serde(default = "d_increments")]
    pub increments: u32,
    /// Quasi-static mode: relative residual of equilibrium (see `Newton::tolerance`). Default 1e-4.
    #[serde(default = "d_tolerance")]
    pub tolerance: f64,
    /// Quasi-static mode: Newton iterations before an increment is cut. Default 25.
    #[serde(default = "d_max_iterations")]
    pub max_iterations: u32,
}

fn d_lme_every() -> u32 {
    crate::integrator::LME_EVERY
}
fn d_increments() -> u32 {
    20
}
fn d_tolerance() -> f64 {
    Newton::default().tolerance
}
fn d_max_iterations() -> u32 {
    Newton::default().max_iterations
}

fn d_gamma() -> f64 {
    1.8
}
fn d_support() -> f64 {
    1e-6
}
fn d_true() -> bool {
    true
}
fn d_remap_tol() -> f64 {
    0.2
}
fn d_vol_stab() -> f64 {
    crate::integrator::VOLUMETRIC_STABILIZATION
}
fn d_cfl() -> f64 {
    0.8
}
fn d_energy_tol() -> f64 {
    0.25
}
fn d_stab() -> f64 {
    0.0
}
fn d_max_steps() -> u64 {
    100_000_000
}

/// A box selecting nodes by their reference coordinates; an absent bound is unbounded.
/// Bounds are widened by 1e-9 of the domain size.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Region {
    #[serde(default)]
    pub x: Option<[f64; 2]>,
    #[serde(default)]
    pub y: Option<[f64; 2]>,
    /// Only nodes (points) of this body. Default any body.
    #[serde(default)]
    pub body: Option<usize>,
}

impl Region {
    /// Whether `p` of body `body` lies in the region, with tolerance `tol` \[m\].
    pub fn selects(&self, p: Vec2, body: u16, tol: f64) -> bool {
        self.body.is_none_or(|b| b == body as usize) && self.contains(p, tol)
    }

    /// Whether `p` lies in the region, with tolerance `tol` \[m\].
    pub fn contains(&self, p: Vec2, tol: f64) -> bool {
        let inside = |r: Option<[f64; 2]>, v: f64| r.is_none_or(|[a, b]| v >= a.min(b) - tol && v <= a.max(b) + tol);
        inside(self.x, p.x) && inside(self.y, p.y)
    }
}

/// Components of a support.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Components {
    X,
    Y,
    Xy,
}

/// One displacement component.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Component {
    X,
    Y,
}

impl Component {
    /// 0 for x, 1 for y.
    pub fn index(self) -> usize {
        match self {
            Component::X => 0,
            Component::Y => 1,
        }
    }
}

/// A fixed support.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FixedSpec {
    pub region: Region,
    pub components: Components,
}

/// What drives a `[[prescribed]]` entry (the footing when it is the first one).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Control {
    /// The nodes follow `u(t) = displacement * law(t / duration)` (a settlement-controlled footing).
    #[default]
    Displacement,
    /// The nodes move as one rigid footing along `component`, pushed by the force
    /// `load * law(t / duration)` plus the weight of its own `mass` (a load-controlled footing).
    Load,
}

impl Control {
    /// The co-simulation input that drives a footing of this control.
    pub fn input_name(self) -> &'static str {
        match self {
            Control::Displacement => "footing.settlement",
            Control::Load => "footing.load",
        }
    }
}

/// How a displacement-controlled `[[prescribed]]` footing meets the soil.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Interface {
    /// The nodes of `region` follow the motion (in `component` only: smooth, so they slide with
    /// the soil and the loaded width goes with them).
    #[default]
    Nodes,
    /// A rigid smooth base of fixed width, the x range of `region` at its height (`region.y`
    /// one value), moves with the motion and presses on the soil's top surface by penalty
    /// contact ([`crate::boundary::RigidBase`]): the soil may slide out from under its edge, and
    /// the width stays the base's. Component `y` only.
    SmoothContact,
}

/// The rigid base of a `smooth_contact` footing: the boundary edges of the soil's reference top
/// surface at the region's height, and their nodes in the region for the reaction (every node of
/// those edges for a footing with a height, `body`: its height and corner radius).
fn rigid_base(
    model: &Model,
    boundary: &[[u32; 2]],
    region: &Region,
    nodes: &[u32],
    body: Option<(f64, Option<f64>)>,
    tol: f64,
) -> RigidBase {
    let x0 = &model.nodes.x0;
    let y0 = region.y.map_or(0.0, |y| y[0]);
    let edges: Vec<[u32; 2]> = boundary
        .iter()
        .copied()
        .filter(|e| {
            e.iter().all(|&a| {
                (x0[a as usize].y - y0).abs() <= tol
                    && region.body.is_none_or(|b| b == model.nodes.body[a as usize] as usize)
            })
        })
        .collect();
    let h = edges.iter().map(|e| (x0[e[1] as usize] - x0[e[0] as usize]).norm()).fold(f64::INFINITY, f64::min);
    let mat = nodes.first().map_or(0, |&a| {
        // The material of the soil under the base: that of a point next to its first node.
        (0..model.points.x0.len())
            .min_by(|&p, &q| {
                (model.points.x0[p] - x0[a as usize])
                    .norm_squared()
                    .total_cmp(&(model.points.x0[q] - x0[a as usize]).norm_squared())
            })
            .map_or(0, |p| model.points.material[p] as usize)
    });
    let m = model.materials[mat].p_wave_modulus(1.0);
    let in_edges: std::collections::BTreeSet<u32> = edges.iter().flatten().copied().collect();
    let x = region.x.unwrap_or([0.0, 0.0]);
    // A footing with a height: a side presses where the surface reaches beyond it.
    let body = body.map(|(height, radius)| {
        let (lo, hi) = in_edges.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &a| {
            (lo.min(x0[a as usize].x), hi.max(x0[a as usize].x))
        });
        BaseBox {
            height,
            sides: [lo < x[0].min(x[1]) - tol, hi > x[0].max(x[1]) + tol],
            radius: radius.unwrap_or(0.01 * (x[1] - x[0]).abs()),
        }
    });
    RigidBase {
        x,
        y0,
        // A footing that penetrates may press on soil that was beside it: every surface node.
        nodes: if body.is_some() {
            in_edges.iter().copied().collect()
        } else {
            nodes.iter().copied().filter(|a| in_edges.contains(a)).collect()
        },
        edges,
        stiffness: BASE_PENALTY * m / h,
        body,
    }
}

/// A prescribed displacement `u(t) = displacement * law(t / duration)` of the nodes in `region`,
/// or with `control = "load"` a rigid footing on them pushed by `load * law(t / duration)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PrescribedSpec {
    pub region: Region,
    pub component: Component,
    /// Default `"displacement"`.
    #[serde(default)]
    pub control: Control,
    /// Final displacement \[m\] (displacement control; must be 0 or absent under load control).
    #[serde(default)]
    pub displacement: f64,
    /// Final force on the modelled nodes along the component \[N/m\] (load control; negative
    /// pushes down; a half model carries half the footing's load). Default 0.
    #[serde(default)]
    pub load: f64,
    /// Mass of the rigid footing itself \[kg/m\] (load control). Default 0.
    #[serde(default)]
    pub mass: f64,
    /// How a displacement-controlled footing meets the soil. Default `"nodes"`.
    #[serde(default)]
    pub interface: Interface,
    /// Height of a `smooth_contact` footing \[m\]: the base becomes a rigid rectangle, the x range
    /// of `region` by `base_height` above its base, whose sides press on the soil too wherever
    /// soil lies beyond them (not at a symmetry axis on the model's edge), so that it can
    /// penetrate: without sides the soil that heaves beside a sinking base flows over it
    /// ([`crate::boundary::BaseBox`]). Its reaction is then the base's force on every node of the
    /// soil's top surface (select them all in the result's region). Default: none, a flat base.
    #[serde(default)]
    pub base_height: Option<f64>,
    /// Radius of the rounded corners of a footing with a `base_height` \[m\], where a side meets
    /// the base (and the top): soil pressed into a sharp corner would be pushed out through the
    /// base or the side depending on which is nearer, a right-angle turn of a large force at the
    /// corner's bisector; round, the push turns with the position. Default: 1% of the region's
    /// x range (5 mm on the half of a 1 m footing), which removes about that fraction of the
    /// loaded width.
    #[serde(default)]
    pub corner_radius: Option<f64>,
    pub law: TimeLaw,
    /// \[s\]
    pub duration: f64,
}

/// A dead-load traction on the boundary edges inside a region.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TractionSpec {
    pub region: Region,
    /// \[Pa\]
    pub traction: [f64; 2],
    pub law: TimeLaw,
    /// \[s\]
    pub duration: f64,
}

/// Initial velocity field.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialSpec {
    /// Uniform velocity \[m/s\].
    #[serde(default)]
    pub velocity: [f64; 2],
    /// `v_x = amplitude sin(pi X / (2 L))` with L the mesh width: the first axial mode of a bar
    /// fixed at X = 0 \[m/s\].
    #[serde(default)]
    pub axial_mode_amplitude: f64,
}

/// Which value of a time history a result reports: `"final"`, `"max"`, `"min"`, or
/// `{ at_time = T }`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Statistic {
    /// At the end of the run.
    #[default]
    Final,
    /// Largest over the run.
    Max,
    /// Smallest over the run.
    Min,
    /// At the first step that reaches this time \[s\] (T > 0), or at the end of a run that ends
    /// before T (as `final`): for example a load read on its plateau, before the geometry of
    /// large deformation lifts it.
    AtTime(f64),
}

/// What a result measures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, tag = "kind", rename_all = "snake_case")]
pub enum ResultKind {
    /// Displacement of the node nearest to `at` (reference coordinates) \[m\].
    NodeDisplacement { at: [f64; 2], component: Component },
    /// `scale` times the sum of the support forces on the prescribed nodes in `region` \[N/m\].
    Reaction {
        region: Region,
        component: Component,
        #[serde(default = "d_one")]
        scale: f64,
    },
    /// Largest `|energy imbalance| / max(E_kin, W_int, W_ext, E_kin0)` over the run.
    EnergyDrift,
    /// RMS of pressure jumps between edge-adjacent points over the RMS pressure fluctuation.
    PressureCheckerboard,
    /// Smallest `det F` over the points.
    MinJacobian,
    /// Material points remapped, counted once per remap.
    Remaps,
    /// Kinetic over internal energy.
    KineticToInternal,
    /// Kinetic plus stored elastic energy \[J/m\] (hyperelastic materials only).
    MechanicalEnergy,
    /// The paper's footing load from the top material points (section 4.1):
    /// `P = scale * sum_i sigma_yy,i |x_i - x_{i-1}|` over the points whose reference position
    /// lies in `region` and whose cell touches the top surface, sorted by current x, with `x_0`
    /// the region's lower x bound \[N/m\].
    TopStressResultant {
        region: Region,
        #[serde(default = "d_one")]
        scale: f64,
    },
    /// Largest equivalent plastic strain over the points.
    MaxPlasticStrain,
    /// Largest current coordinate over the nodes (of `body`, default all) \[m\]: e.g. the
    /// mushroom radius of the Taylor bar.
    MaxPosition {
        component: Component,
        #[serde(default)]
        body: Option<usize>,
    },
    /// Current extent `max - min` of a coordinate over the nodes (of `body`, default all) \[m\]:
    /// e.g. the length of the Taylor bar.
    Extent {
        component: Component,
        #[serde(default)]
        body: Option<usize>,
    },
    /// A load of the `[footing]`: V \[N/m, positive down\], H \[N/m, along +x\] or M \[N m/m,
    /// counter-clockwise\] (`dof` = "vertical", "horizontal", "rotation"), times `scale`.
    FootingLoad {
        dof: FootingDof,
        #[serde(default = "d_one")]
        scale: f64,
    },
    /// A displacement of the `[footing]`: w \[m, positive down\], u \[m\] or theta \[rad\], times `scale`.
    FootingDisplacement {
        dof: FootingDof,
        #[serde(default = "d_one")]
        scale: f64,
    },
    /// `scale` times the mean force that wall `wall` exerted on the bodies in the last step \[N/m\].
    WallForce {
        wall: usize,
        component: Component,
        #[serde(default = "d_one")]
        scale: f64,
    },
}

/// A degree of freedom of the `[footing]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FootingDof {
    Vertical,
    Horizontal,
    Rotation,
}

impl FootingDof {
    /// 0, 1, 2 for w, u, theta.
    pub fn index(self) -> usize {
        self as usize
    }
}

fn d_one() -> f64 {
    1.0
}

/// A quantity of interest: `name`, `kind` and the fields of that kind, `statistic`, `unit`,
/// `reference`, `reference_source`. Unknown keys are refused (checked by the kind).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "toml::Table")]
pub struct ResultSpec {
    pub name: String,
    #[serde(flatten)]
    pub kind: ResultKind,
    #[serde(default)]
    pub statistic: Statistic,
    /// Unit shown in the summary; default from the kind.
    #[serde(default)]
    pub unit: Option<String>,
    /// Reference value, where one applies.
    #[serde(default)]
    pub reference: Option<f64>,
    /// Where the reference comes from.
    #[serde(default)]
    pub reference_source: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ResultCommon {
    name: String,
    #[serde(default)]
    statistic: Statistic,
    #[serde(default)]
    unit: Option<String>,
    #[serde(default)]
    reference: Option<f64>,
    #[serde(default)]
    reference_source: Option<String>,
}

impl TryFrom<toml::Table> for ResultSpec {
    type Error = String;
    fn try_from(mut t: toml::Table) -> Result<Self, String> {
        let mut common = toml::Table::new();
        for k in ["name", "statistic", "unit", "reference", "reference_source"] {
            if let Some(v) = t.remove(k) {
                common.insert(k.into(), v);
            }
        }
        let c: ResultCommon = toml::Value::Table(common).try_into().map_err(|e: toml::de::Error| e.to_string())?;
        let keys: Vec<String> = t.keys().cloned().collect();
        let kind: ResultKind = toml::Value::Table(t)
            .try_into()
            .map_err(|e: toml::de::Error| format!("result `{}`: {}", c.name, e.message()))?;
        // serde lets unit variants of an internally tagged enum ignore extra keys: check them
        // against the fields the kind has.
        let known = toml::Table::try_from(&kind).map_err(|e| e.to_string())?;
        if let Some(k) = keys.iter().find(|k| !known.contains_key(*k)) {
            return Err(format!("result `{}`: unknown field `{k}` for kind `{}`", c.name, known["kind"]));
        }
        Ok(ResultSpec {
            name: c.name,
            kind,
            statistic: c.statistic,
            unit: c.unit,
            reference: c.reference,
            reference_source: c.reference_source,
        })
    }
}

/// Outputs of a run. The streams and recordings (`mcap`, `zenoh_key`, `rerun`, `vtk`) are off when
/// empty; the `otm` command line can also name them (`--mcap` ...). They are served by `otm-bridge`
/// built with the matching cargo feature.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// A row of the CSV history every this many steps (0: only the first and last).
    #[serde(default = "d_hist")]
    pub history_every: u64,
    /// MCAP recording (channels `/otm/reaction`, `/otm/points`): file path, empty = off.
    #[serde(default)]
    pub mcap: String,
    /// Zenoh run name: keys `otm/<zenoh_key>/reaction`, `fields`, `step`; empty = off.
    #[serde(default)]
    pub zenoh_key: String,
    /// Rerun recording (`.rrd`): file path, empty = off.
    #[serde(default)]
    pub rerun: String,
    /// VTK series for ParaView: a folder for `points.pvd`, `nodes.pvd` and their `.vtu` files; empty = off.
    #[serde(default)]
    pub vtk: String,
    /// Fields (material points, nodes) every this many steps to MCAP, Zenoh, Rerun and VTK (the first
    /// and last step always). 0: only the first and last.
    #[serde(default = "d_fields")]
    pub fields_every: u64,
    /// Point field shown by default in the Rerun recording's 2D view: "pressure" or
    /// "plastic_strain" (both `soil/pressure` and `soil/plastic_strain` are recorded; the other
    /// one is hidden in the recording's blueprint).
    #[serde(default = "d_color")]
    pub color_by: String,
    /// Rerun colour scale of `soil/pressure`, `[lo, hi]` \[Pa, positive in compression\]: blue at
    /// `lo`, red at `hi`, one scale for the whole run. Default `[-s, 6 s]` with `s` a stress scale
    /// of the scene's first material ([`OutputSpec::pressure_scale`]): J2 `yield_stress /
    /// sqrt(3)` (the shear strength c), Drucker-Prager and Tresca the `cohesion` (c, or the
    /// undrained strength s_u), Neo-Hookean `young_modulus / 100`. Under a strip footing the
    /// pressure at failure is a few c (Prandtl's (2 + pi) c on the base).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pressure_range: Option<[f64; 2]>,
    /// Rerun colour scale of `soil/plastic_strain`, `[lo, hi]` \[1\]: blue at `lo`, red at `hi`.
    /// Default `[0, 1]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plastic_strain_range: Option<[f64; 2]>,
    /// Zenoh endpoints to listen on (default: none when `zenoh_connect` is given, else tcp/127.0.0.1:7447).
    #[serde(default)]
    pub zenoh_listen: Vec<String>,
    /// Zenoh endpoints to connect to.
    #[serde(default)]
    pub zenoh_connect: Vec<String>,
    /// Zenoh multicast scouting (off by default: peers find each other through the endpoints).
    #[serde(default)]
    pub zenoh_multicast: bool,
    /// Seconds to wait, before the first step, for a subscriber of `reaction` (0: do not wait).
    #[serde(default)]
    pub zenoh_wait_s: f64,
    /// Zenoh session mode: "peer" (default: listens on `zenoh_listen` and connects to
    /// `zenoh_connect`) or "client" (listens on nothing and connects only to the router(s) of
    /// `zenoh_connect`; a lockstep run that loses its router for 10 s stops with an error).
    #[serde(default = "d_zenoh_mode")]
    pub zenoh_mode: String,
}

impl Default for OutputSpec {
    fn default() -> Self {
        Self {
            history_every: d_hist(),
            mcap: String::new(),
            zenoh_key: String::new(),
            rerun: String::new(),
            vtk: String::new(),
            fields_every: d_fields(),
            color_by: d_color(),
            pressure_range: None,
            plastic_strain_range: None,
            zenoh_listen: Vec::new(),
            zenoh_connect: Vec::new(),
            zenoh_multicast: false,
            zenoh_wait_s: 0.0,
            zenoh_mode: d_zenoh_mode(),
        }
    }
}

impl OutputSpec {
    /// Field names accepted by `color_by`.
    pub const COLOR_FIELDS: &'static [&'static str] = &["pressure", "plastic_strain"];

    /// The stress scale `s` of a material for the default [`pressure_range`](Self::pressure_range)
    /// \[Pa\]: J2 `yield_stress / sqrt(3)`, Drucker-Prager and Tresca `cohesion`, Neo-Hookean
    /// `young_modulus / 100`.
    pub fn pressure_scale(material: &MaterialSpec) -> f64 {
        match material {
            MaterialSpec::J2 { yield_stress, .. } => yield_stress / 3f64.sqrt(),
            MaterialSpec::DruckerPrager { cohesion, .. } | MaterialSpec::Tresca { cohesion, .. } => *cohesion,
            MaterialSpec::NeoHookean { young_modulus, .. } => young_modulus / 100.0,
        }
    }

    /// The colour scale of `soil/pressure` \[Pa\]: `pressure_range`, or `[-s, 6 s]` with `s` the
    /// [`pressure_scale`](Self::pressure_scale) of `material` (the scene's first; `[-1, 6]` Pa
    /// when that is not a positive number).
    pub fn pressure_colors(&self, material: &MaterialSpec) -> [f64; 2] {
        self.pressure_range.unwrap_or_else(|| {
            let s = Self::pressure_scale(material);
            let s = if s.is_finite() && s > 0.0 { s } else { 1.0 };
            [-s, 6.0 * s]
        })
    }

    /// The colour scale of `soil/plastic_strain` \[1\]: `plastic_strain_range`, or `[0, 1]`.
    pub fn plastic_strain_colors(&self) -> [f64; 2] {
        self.plastic_strain_range.unwrap_or([0.0, 1.0])
    }

    /// Check the values (called by [`Scene::validate`]).
    pub fn validate(&self) -> Result<(), SceneError> {
        if !Self::COLOR_FIELDS.contains(&self.color_by.as_str()) {
            return Err(invalid("output.color_by", &self.color_by, "must be \"pressure\" or \"plastic_strain\""));
        }
        for (key, range) in
            [("output.pressure_range", self.pressure_range), ("output.plastic_strain_range", self.plastic_strain_range)]
        {
            if let Some([lo, hi]) = range {
                if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                    return Err(invalid(key, format!("[{lo}, {hi}]"), "must be [lo, hi], finite, with lo < hi"));
                }
            }
        }
        if !(self.zenoh_wait_s.is_finite() && self.zenoh_wait_s >= 0.0) {
            return Err(invalid("output.zenoh_wait_s", self.zenoh_wait_s, "must be finite and >= 0"));
        }
        if !["peer", "client"].contains(&self.zenoh_mode.as_str()) {
            return Err(invalid("output.zenoh_mode", &self.zenoh_mode, "must be \"peer\" or \"client\""));
        }
        if self.zenoh_key.contains(['*', '$', '#', '?'])
            || self.zenoh_key.starts_with('/')
            || self.zenoh_key.ends_with('/')
        {
            return Err(invalid(
                "output.zenoh_key",
                &self.zenoh_key,
                "must be a plain key (no wildcards, no leading or trailing '/')",
            ));
        }
        Ok(())
    }
}

fn d_fields() -> u64 {
    10
}

fn d_color() -> String {
    "pressure".into()
}

fn d_zenoh_mode() -> String {
    "peer".into()
}

fn d_hist() -> u64 {
    100
}

/// Set `key` (a dotted path, array entries by index: `result.0.reference`) in a TOML table to
/// `value`, parsed as a TOML value (a bare word that is not TOML is taken as a string).
pub fn set_key(table: &mut toml::Table, key: &str, value: &str) -> Result<(), SceneError> {
    let parsed: toml::Value = match toml::from_str::<toml::Table>(&format!("v = {value}")) {
        Ok(mut t) => t.remove("v").unwrap_or(toml::Value::String(value.into())),
        Err(_) => toml::Value::String(value.into()),
    };
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(SceneError::Key { key: key.into(), reason: "empty path component in --set".into() });
    }
    let (last, walk) = parts.split_last().expect("split gives at least one part");
    let mut cur: &mut toml::Value =
        table.entry(parts[0].to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
    if walk.is_empty() {
        *cur = parsed;
        return Ok(());
    }
    for (i, part) in parts[1..].iter().enumerate() {
        let is_last = i + 2 == parts.len();
        let here = parts[..=i].join(".");
        cur = match cur {
            toml::Value::Table(t) => {
                if is_last {
                    t.insert((*last).into(), parsed);
                    return Ok(());
                }
                t.entry(part.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()))
            }
            toml::Value::Array(a) => {
                let idx: usize = part.parse().map_err(|_| SceneError::Key {
                    key: key.into(),
                    reason: format!("`{here}` is an array: `{part}` must be an index"),
                })?;
                let len = a.len();
                let slot = a.get_mut(idx).ok_or_else(|| SceneError::Key {
                    key: key.into(),
                    reason: format!("index {idx} out of range (`{here}` has {len} entries)"),
                })?;
                if is_last {
                    *slot = parsed;
                    return Ok(());
                }
                slot
            }
            _ => {
                return Err(SceneError::Key { key: key.into(), reason: format!("`{here}` is a value, not a table") });
            }
        };
    }
    Ok(())
}

impl Scene {
    /// Parse a scene from TOML text with `--set KEY=VALUE` overrides applied first.
    pub fn from_toml_with(text: &str, sets: &[(String, String)]) -> Result<Scene, SceneError> {
        let mut table: toml::Table = toml::from_str(text).map_err(|e| SceneError::Syntax(e.to_string()))?;
        for (k, v) in sets {
            set_key(&mut table, k, v)?;
        }
        let scene: Scene = serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| {
            let path = e.path().to_string();
            SceneError::Key { key: path, reason: e.into_inner().to_string() }
        })?;
        scene.validate()?;
        Ok(scene)
    }

    /// Parse a scene from TOML text.
    pub fn from_toml(text: &str) -> Result<Scene, SceneError> {
        Self::from_toml_with(text, &[])
    }

    /// Read a scene file with overrides.
    pub fn from_file_with(path: &Path, sets: &[(String, String)]) -> Result<Scene, SceneError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| SceneError::Io { path: path.display().to_string(), source })?;
        Self::from_toml_with(&text, sets)
    }

    /// Check ranges that serde cannot.
    pub fn validate(&self) -> Result<(), SceneError> {
        self.mesh.validate("mesh")?;
        let s = &self.solver;
        let pos = |k: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(invalid(k, v, "must be finite and > 0"))
            }
        };
        pos("solver.end_time", s.end_time)?;
        pos("solver.gamma", s.gamma)?;
        pos("solver.cfl", s.cfl)?;
        pos("solver.remap_tolerance", s.remap_tolerance)?;
        if !(s.support_tolerance > 0.0 && s.support_tolerance < 1.0) {
            return Err(invalid("solver.support_tolerance", s.support_tolerance, "must lie in (0, 1)"));
        }
        if let Some(dt) = s.dt {
            pos("solver.dt", dt)?;
        }
        if !(s.stabilization.is_finite() && s.stabilization >= 0.0) {
            return Err(invalid("solver.stabilization", s.stabilization, "must be finite and >= 0"));
        }
        if s.mode == Mode::QuasiStatic {
            if s.increments == 0 {
                return Err(invalid("solver.increments", s.increments, "must be >= 1"));
            }
            if !(s.tolerance.is_finite() && s.tolerance > 0.0 && s.tolerance < 1.0) {
                return Err(invalid("solver.tolerance", s.tolerance, "must be finite and in (0, 1)"));
            }
            if s.max_iterations == 0 {
                return Err(invalid("solver.max_iterations", s.max_iterations, "must be >= 1"));
            }
            let refuse = |key: &str, why: &str| SceneError::Key {
                key: key.into(),
                reason: format!("solver.mode = \"quasi_static\" {why}"),
            };
            let v = &self.initial;
            if v.velocity != [0.0, 0.0]
                || v.axial_mode_amplitude != 0.0
                || self.body.iter().any(|b| b.velocity.is_some_and(|v| v != [0.0, 0.0]))
            {
                return Err(refuse("initial", "has no inertia, so initial velocities have no meaning (an impact such as the Taylor bar is dynamic)"));
            }
            if !self.wall.is_empty() {
                return Err(refuse(
                    "wall",
                    "does not handle contact with rigid walls yet: run this scene in dynamic mode",
                ));
            }
            if !self.contact.is_empty() {
                return Err(refuse(
                    "contact",
                    "does not handle contact between bodies yet: run this scene in dynamic mode",
                ));
            }
        }
        if s.lme_every == 0 {
            return Err(invalid("solver.lme_every", s.lme_every, "must be >= 1 (1 evaluates every step)"));
        }
        if !(s.volumetric_stabilization.is_finite() && s.volumetric_stabilization >= 0.0) {
            return Err(invalid(
                "solver.volumetric_stabilization",
                s.volumetric_stabilization,
                "must be finite and >= 0",
            ));
        }
        if !(s.damping.is_finite() && s.damping >= 0.0) {
            return Err(invalid("solver.damping", s.damping, "must be finite and >= 0"));
        }
        if !s.gravity.iter().all(|g| g.is_finite()) {
            return Err(invalid("solver.gravity", format!("{:?}", s.gravity), "must be finite"));
        }
        for (i, r) in self.result.iter().enumerate() {
            if let Statistic::AtTime(t) = r.statistic {
                if !(t.is_finite() && t > 0.0) {
                    return Err(invalid(&format!("result.{i}.statistic.at_time"), t, "must be finite and > 0"));
                }
            }
        }
        for (i, p) in self.prescribed.iter().enumerate() {
            pos(&format!("prescribed.{i}.duration"), p.duration)?;
            if !p.displacement.is_finite() {
                return Err(invalid(&format!("prescribed.{i}.displacement"), p.displacement, "must be finite"));
            }
            if !p.load.is_finite() {
                return Err(invalid(&format!("prescribed.{i}.load"), p.load, "must be finite"));
            }
            if !(p.mass.is_finite() && p.mass >= 0.0) {
                return Err(invalid(&format!("prescribed.{i}.mass"), p.mass, "must be finite and >= 0"));
            }
            match p.control {
                Control::Displacement if p.load != 0.0 || p.mass != 0.0 => {
                    return Err(invalid(
                        &format!("prescribed.{i}.load"),
                        format!("load = {}, mass = {}", p.load, p.mass),
                        "load and mass need control = \"load\"",
                    ));
                }
                Control::Load if p.displacement != 0.0 => {
                    return Err(invalid(
                        &format!("prescribed.{i}.displacement"),
                        p.displacement,
                        "must be 0 (or absent) when control = \"load\": the load drives the footing",
                    ));
                }
                _ => {}
            }
            if p.interface == Interface::SmoothContact {
                let single_y = p.region.y.is_some_and(|[a, b]| a == b);
                if p.control != Control::Displacement || p.component.index() != 1 || p.region.x.is_none() || !single_y {
                    return Err(invalid(
                        &format!("prescribed.{i}.interface"),
                        "smooth_contact",
                        "needs control = \"displacement\", component = \"y\", and a region with an x range and one y value (the base's height)",
                    ));
                }
            }
            if let Some(h) = p.base_height {
                if p.interface != Interface::SmoothContact {
                    return Err(invalid(
                        &format!("prescribed.{i}.base_height"),
                        h,
                        "needs interface = \"smooth_contact\" (the height of a rigid base)",
                    ));
                }
                pos(&format!("prescribed.{i}.base_height"), h)?;
            }
            if let Some(r) = p.corner_radius {
                if p.base_height.is_none() {
                    return Err(invalid(
                        &format!("prescribed.{i}.corner_radius"),
                        r,
                        "needs base_height (the corners of a footing with sides)",
                    ));
                }
                if !(r.is_finite() && r >= 0.0) {
                    return Err(invalid(&format!("prescribed.{i}.corner_radius"), r, "must be finite and >= 0"));
                }
            }
        }
        for (i, t) in self.traction.iter().enumerate() {
            pos(&format!("traction.{i}.duration"), t.duration)?;
            if !t.traction.iter().all(|v| v.is_finite()) {
                return Err(invalid(&format!("traction.{i}.traction"), format!("{:?}", t.traction), "must be finite"));
            }
        }
        self.material.build()?;
        for (i, b) in self.body.iter().enumerate() {
            if b.match_spacing && (b.mesh.kind != MeshKind::Rectangle || self.mesh.kind != MeshKind::Rectangle) {
                return Err(SceneError::Key {
                    key: format!("body.{i}.match_spacing"),
                    reason:
                        "matches a rectangle body's spacing to a rectangle scene mesh's: both must be \"rectangle\""
                            .into(),
                });
            }
            b.mesh_in(&self.mesh).validate(&format!("body.{i}.mesh"))?;
            b.material.build()?;
        }
        let nb = self.body.len() + 1;
        for (i, c) in self.contact.iter().enumerate() {
            for (k, v) in [("master", c.master), ("slave", c.slave)] {
                if v >= nb {
                    return Err(invalid(&format!("contact.{i}.{k}"), v, &format!("no such body (the scene has {nb})")));
                }
            }
            if c.master == c.slave {
                return Err(invalid(&format!("contact.{i}.slave"), c.slave, "must differ from the master"));
            }
            if !(c.friction.is_finite() && c.friction >= 0.0) {
                return Err(invalid(&format!("contact.{i}.friction"), c.friction, "must be finite and >= 0"));
            }
        }
        for (i, w) in self.wall.iter().enumerate() {
            if !(w.friction.is_finite() && w.friction >= 0.0) {
                return Err(invalid(&format!("wall.{i}.friction"), w.friction, "must be finite and >= 0"));
            }
            let fin = |v: [f64; 2]| v.iter().all(|x| x.is_finite());
            if !(fin(w.from) && fin(w.to) && fin(w.displacement)) || w.from == w.to {
                return Err(invalid(
                    &format!("wall.{i}"),
                    format!("from {:?} to {:?}", w.from, w.to),
                    "needs two distinct finite end points and a finite displacement",
                ));
            }
            pos(&format!("wall.{i}.duration"), w.duration)?;
            if let Some(b) = w.bodies.as_ref().and_then(|b| b.iter().find(|&&b| b >= nb)) {
                return Err(invalid(&format!("wall.{i}.bodies"), b, &format!("no such body (the scene has {nb})")));
            }
        }
        if self.solver.kinematics == KinematicsSpec::Axisymmetric {
            if !self.traction.is_empty() {
                return Err(SceneError::Key {
                    key: "traction".into(),
                    reason: "tractions are plane-strain only (not weighted by 2 pi r): not allowed with solver.kinematics = \"axisymmetric\"".into(),
                });
            }
            let mesh = self.full_mesh().0;
            if let Some(x) = mesh.vertices.iter().find(|v| v.x < -1e-12 * bbox_size(&mesh.vertices)) {
                return Err(invalid("mesh", format!("vertex at r = {}", x.x), "axisymmetric meshes need r >= 0"));
            }
        }
        if let Some(f) = &self.footing {
            f.validate(self)?;
        }
        for (i, r) in self.result.iter().enumerate() {
            if matches!(r.kind, ResultKind::FootingLoad { .. } | ResultKind::FootingDisplacement { .. })
                && self.footing.is_none()
            {
                return Err(SceneError::Key {
                    key: format!("result.{i}"),
                    reason: format!("result `{}` reads the [footing], and the scene has none", r.name),
                });
            }
        }
        self.output.validate()?;
        Ok(())
    }

    /// The background mesh of body 0.
    pub fn mesh(&self) -> Mesh {
        let [bx, by] = self.region_bounds(0);
        self.mesh.build_with(&bx, &by)
    }

    /// The x and y bounds of the regions that select nodes of `body` (`[[fixed]]`,
    /// `[[prescribed]]`, `[[traction]]`, and for body 0 the `[footing]`'s x range and height):
    /// the lines a graded mesh keeps \[m\].
    pub fn region_bounds(&self, body: usize) -> [Vec<f64>; 2] {
        let regions = self
            .fixed
            .iter()
            .map(|f| &f.region)
            .chain(self.prescribed.iter().map(|p| &p.region))
            .chain(self.traction.iter().map(|t| &t.region))
            .filter(|r| r.body.is_none_or(|b| b == body));
        let (mut bx, mut by) = (Vec::new(), Vec::new());
        for r in regions {
            bx.extend(r.x.iter().flatten());
            by.extend(r.y.iter().flatten());
        }
        if let (0, Some(f)) = (body, &self.footing) {
            bx.extend(f.x);
            by.extend(f.y);
        }
        [bx, by]
    }

    /// The meshes of all bodies merged (no shared vertex), with the body of every cell.
    pub fn full_mesh(&self) -> (Mesh, Vec<u16>) {
        let mut mesh = self.mesh();
        let mut cell_body = vec![0u16; mesh.cells.len()];
        for (i, b) in self.body.iter().enumerate() {
            let [bx, by] = self.region_bounds(i + 1);
            mesh.append(&b.mesh_in(&self.mesh).build_with(&bx, &by));
            cell_body.resize(mesh.cells.len(), (i + 1) as u16);
        }
        (mesh, cell_body)
    }

    /// The solver settings of the scene.
    pub fn settings(&self) -> Settings {
        let s = &self.solver;
        Settings {
            gamma: s.gamma,
            support_tolerance: s.support_tolerance,
            fbar: s.fbar,
            remap: s.remap,
            remap_tolerance: s.remap_tolerance,
            remap_beta: s.remap_beta,
            cfl: s.cfl,
            stable_step: s.stable_step,
            dt_fixed: s.dt,
            damping: s.damping,
            gravity: Vec2::new(s.gravity[0], s.gravity[1]),
            energy_tolerance: s.energy_tolerance,
            stabilization: s.stabilization,
            volumetric_stabilization: s.volumetric_stabilization,
            lme_every: s.lme_every,
            axisymmetric: s.kinematics == KinematicsSpec::Axisymmetric,
            mode: s.mode,
            newton: Newton { tolerance: s.tolerance, max_iterations: s.max_iterations, ..Newton::default() },
            ..Settings::default()
        }
    }

    /// Build the model: mesh, material points, supports, loads, initial velocities; initialised.
    pub fn build(&self) -> Result<Model, SceneError> {
        let (mesh, cell_body) = self.full_mesh();
        let mut materials = Vec::new();
        let mut densities = Vec::new();
        for m in std::iter::once(&self.material).chain(self.body.iter().map(|b| &b.material)) {
            let (material, density) = m.build()?;
            materials.push(material);
            densities.push(density);
        }
        let size = bbox_size(&mesh.vertices);
        let tol = 1e-9 * size;
        let boundary = mesh.boundary_edges();
        let cell_material = cell_body.clone();
        let mut model = Model::new(mesh, materials, &densities, cell_material, cell_body, self.settings())?;
        let x0 = model.nodes.x0.clone();
        let nbody = model.nodes.body.clone();
        let select = |r: &Region| -> Vec<u32> {
            (0..x0.len() as u32).filter(|&a| r.selects(x0[a as usize], nbody[a as usize], tol)).collect()
        };
        for (i, f) in self.fixed.iter().enumerate() {
            let nodes = select(&f.region);
            if nodes.is_empty() {
                return Err(SceneError::Key { key: format!("fixed.{i}.region"), reason: "selects no node".into() });
            }
            let comps: &[usize] = match f.components {
                Components::X => &[0],
                Components::Y => &[1],
                Components::Xy => &[0, 1],
            };
            for &c in comps {
                model.add_prescribed(PrescribedMotion {
                    nodes: nodes.clone(),
                    component: c,
                    amplitude: 0.0,
                    law: TimeLaw::Constant,
                    duration: 1.0,
                    base: None,
                });
            }
        }
        for (i, p) in self.prescribed.iter().enumerate() {
            let nodes = select(&p.region);
            if nodes.is_empty() {
                return Err(SceneError::Key {
                    key: format!("prescribed.{i}.region"),
                    reason: "selects no node".into(),
                });
            }
            match p.control {
                Control::Displacement => {
                    let base = match p.interface {
                        Interface::Nodes => None,
                        Interface::SmoothContact => {
                            let body = p.base_height.map(|h| (h, p.corner_radius));
                            Some(rigid_base(&model, &boundary, &p.region, &nodes, body, tol))
                        }
                    };
                    model.add_prescribed(PrescribedMotion {
                        nodes: if base.is_some() { Vec::new() } else { nodes },
                        component: p.component.index(),
                        amplitude: p.displacement,
                        law: p.law,
                        duration: p.duration,
                        base,
                    })
                }
                Control::Load => model
                    .add_rigid_load(RigidLoad {
                        nodes,
                        component: p.component.index(),
                        force: p.load,
                        law: p.law,
                        duration: p.duration,
                        mass: p.mass,
                    })
                    .map_err(|reason| SceneError::Key { key: format!("prescribed.{i}.region"), reason })?,
            }
        }
        if let Some(f) = &self.footing {
            model
                .add_rigid_footing(self.rigid_footing(f, &model, tol)?)
                .map_err(|reason| SceneError::Key { key: "footing".into(), reason })?;
        }
        for (i, t) in self.traction.iter().enumerate() {
            let edges: Vec<[u32; 2]> = boundary
                .iter()
                .copied()
                .filter(|&[a, b]| {
                    t.region.selects(x0[a as usize], nbody[a as usize], tol)
                        && t.region.selects(x0[b as usize], nbody[b as usize], tol)
                })
                .collect();
            if edges.is_empty() {
                return Err(SceneError::Key {
                    key: format!("traction.{i}.region"),
                    reason: "selects no boundary edge".into(),
                });
            }
            model.tractions.push(Traction {
                edges,
                traction: Vec2::new(t.traction[0], t.traction[1]),
                law: t.law,
                duration: t.duration,
            });
        }
        let v0 = Vec2::new(self.initial.velocity[0], self.initial.velocity[1]);
        let (xmin, xmax) = x0.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.x), b.max(p.x)));
        let len = xmax - xmin;
        for a in 0..x0.len() {
            let b = nbody[a] as usize;
            let mut v = if b > 0 { self.body[b - 1].velocity.map_or(v0, |v| Vec2::new(v[0], v[1])) } else { v0 };
            if self.initial.axial_mode_amplitude != 0.0 {
                v.x +=
                    self.initial.axial_mode_amplitude * (std::f64::consts::PI * (x0[a].x - xmin) / (2.0 * len)).sin();
            }
            if !model.nodes.prescribed[a][0] {
                model.nodes.v[a].x = v.x;
            }
            if !model.nodes.prescribed[a][1] {
                model.nodes.v[a].y = v.y;
            }
        }
        if !self.wall.is_empty() || !self.contact.is_empty() {
            #[cfg(feature = "contact")]
            {
                model.contact = Some(self.build_contact(&boundary, &nbody));
            }
            #[cfg(not(feature = "contact"))]
            {
                let _ = (&boundary, &nbody);
                let key = if self.wall.is_empty() { "contact" } else { "wall" };
                return Err(SceneError::Key {
                    key: key.into(),
                    reason: "this build of otm-core has no contact: enable its cargo feature `contact` (a default)"
                        .into(),
                });
            }
        }
        model.initialize()?;
        Ok(model)
    }

    /// The rigid footing of `[footing]`: the nodes of body 0 at the base's height with x in its
    /// extent.
    fn rigid_footing(&self, f: &FootingSpec, model: &Model, tol: f64) -> Result<RigidFooting, SceneError> {
        let x0 = &model.nodes.x0;
        let top =
            (0..x0.len()).filter(|&a| model.nodes.body[a] == 0).map(|a| x0[a].y).fold(f64::NEG_INFINITY, f64::max);
        let y = f.y.unwrap_or(top);
        let nodes: Vec<u32> = (0..x0.len() as u32)
            .filter(|&a| {
                let p = x0[a as usize];
                model.nodes.body[a as usize] == 0
                    && (p.y - y).abs() <= tol
                    && p.x >= f.x[0] - tol
                    && p.x <= f.x[1] + tol
            })
            .collect();
        if nodes.is_empty() {
            return Err(SceneError::Key {
                key: "footing.x".into(),
                reason: format!("the base covers no node at y = {y} m (refine the mesh or widen the base)"),
            });
        }
        let pos: Vec<Vec2> = nodes.iter().map(|&a| x0[a as usize]).collect();
        let centre = Vec2::new(0.5 * (f.x[0] + f.x[1]), y);
        Ok(RigidFooting::new(
            nodes,
            pos,
            centre,
            f.x[1] - f.x[0],
            f.base == BaseKind::Rough,
            f.drives(self.solver.end_time),
        ))
    }

    /// Contact pairs: walls against the boundary nodes of their bodies, and body pairs.
    #[cfg(feature = "contact")]
    fn build_contact(&self, boundary: &[[u32; 2]], nbody: &[u16]) -> Contact {
        // Every node of the slave body is a slave, not only those of the initial boundary: OTM
        // nodes are convected and interior nodes reach the surface under large flow (the Taylor
        // bar's foot squeezes interior nodes through the first row within 10 us).
        let slaves =
            |b: usize| -> Vec<u32> { (0..nbody.len() as u32).filter(|&a| nbody[a as usize] as usize == b).collect() };
        let mut walls = Vec::new();
        let mut pairs = Vec::new();
        for (i, w) in self.wall.iter().enumerate() {
            walls.push(Wall {
                a: Vec2::new(w.from[0], w.from[1]),
                b: Vec2::new(w.to[0], w.to[1]),
                displacement: Vec2::new(w.displacement[0], w.displacement[1]),
                law: w.law,
                duration: w.duration,
                separation: w.separation,
            });
            let bodies: Vec<usize> = w.bodies.clone().unwrap_or_else(|| (0..=self.body.len()).collect());
            for b in bodies {
                pairs.push(ContactPair { master: Master::Wall(i), slaves: slaves(b), friction: w.friction });
            }
        }
        for c in &self.contact {
            let edges: Vec<[u32; 2]> =
                boundary.iter().copied().filter(|&[a, _]| nbody[a as usize] as usize == c.master).collect();
            pairs.push(ContactPair { master: Master::Body { edges }, slaves: slaves(c.slave), friction: c.friction });
        }
        Contact::new(walls, pairs, nbody.len())
    }
}

/// Largest side of the bounding box of a point set \[m\].
pub fn bbox_size(x: &[Vec2]) -> f64 {
    let (mut lo, mut hi) = (Vec2::repeat(f64::INFINITY), Vec2::repeat(f64::NEG_INFINITY));
    for p in x {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    (hi - lo).max()
}
