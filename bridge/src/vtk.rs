//! VTK for ParaView: two `.pvd` series (`points.pvd`, the material points as vertices, and
//! `nodes.pvd`, the nodes with the background cells) of XML `.vtu` files (ASCII), one pair per
//! field step, binary inline (base64) data arrays.
//!
//! Written by hand rather than with `vtkio`: its only stable line (0.6) dates from 2021 and the 0.7
//! line is still a release candidate whose default features build the lz4 and xz C libraries; the
//! two XML files needed here take a page. meshio reads them back in the tests. The `.pvd` index is
//! rewritten (atomically) after every step written, so a run that stops early leaves a valid series.

use crate::frame::{Fields, Sample};
use crate::outputs::Sink;
use crate::BridgeError;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The VTK series writer.
pub struct VtkSink {
    dir: PathBuf,
    /// (time, points file, nodes file) written so far.
    written: Vec<(f64, String, String)>,
}

fn write_atomic(path: &Path, text: &str) -> Result<(), BridgeError> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, text).map_err(BridgeError::io("writing", &tmp))?;
    std::fs::rename(&tmp, path).map_err(BridgeError::io("renaming to", path))
}

/// Inline binary data array: base64 of a UInt32 byte count followed by the little-endian values.
fn data_array(out: &mut String, ty: &str, name: &str, comps: usize, bytes: &[u8]) {
    use base64::Engine;
    let _ = write!(
        out,
        "        <DataArray type=\"{ty}\" Name=\"{name}\" NumberOfComponents=\"{comps}\" format=\"binary\">\n          "
    );
    let mut b = Vec::with_capacity(4 + bytes.len());
    b.extend_from_slice(&(bytes.len() as u32).to_le_bytes());
    b.extend_from_slice(bytes);
    base64::engine::general_purpose::STANDARD.encode_string(&b, out);
    out.push_str("\n        </DataArray>\n");
}

fn f64s(v: impl Iterator<Item = f64>) -> Vec<u8> {
    v.flat_map(f64::to_le_bytes).collect()
}

/// One `.vtu` text (binary inline, base64): `x` the points (z = 0), `cells` their connectivity
/// (vertices when empty), point data as (name, components, values).
pub fn vtu(x: &[[f64; 2]], cells: &[Vec<u32>], point_data: &[(&str, usize, Vec<f64>)]) -> String {
    let vertex_cells: Vec<Vec<u32>>;
    let cells = if cells.is_empty() {
        vertex_cells = (0..x.len() as u32).map(|i| vec![i]).collect();
        &vertex_cells
    } else {
        cells
    };
    let mut s = String::with_capacity(64 * x.len());
    s.push_str("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt32\">\n");
    let _ = writeln!(
        s,
        "  <UnstructuredGrid>\n    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">",
        x.len(),
        cells.len()
    );
    s.push_str("      <PointData>\n");
    for (name, comps, v) in point_data {
        data_array(&mut s, "Float64", name, *comps, &f64s(v.iter().copied()));
    }
    s.push_str("      </PointData>\n      <Points>\n");
    data_array(&mut s, "Float64", "Points", 3, &f64s(x.iter().flat_map(|p| [p[0], p[1], 0.0])));
    s.push_str("      </Points>\n      <Cells>\n");
    let conn: Vec<u8> = cells.iter().flatten().flat_map(|&i| (i as i64).to_le_bytes()).collect();
    data_array(&mut s, "Int64", "connectivity", 1, &conn);
    let mut off = 0i64;
    let offs: Vec<u8> = cells
        .iter()
        .flat_map(|c| {
            off += c.len() as i64;
            off.to_le_bytes()
        })
        .collect();
    data_array(&mut s, "Int64", "offsets", 1, &offs);
    // VTK_VERTEX 1, VTK_LINE 3, VTK_TRIANGLE 5, VTK_QUAD 9, else VTK_POLYGON 7.
    let types: Vec<u8> = cells
        .iter()
        .map(|c| match c.len() {
            1 => 1,
            2 => 3,
            3 => 5,
            4 => 9,
            _ => 7,
        })
        .collect();
    data_array(&mut s, "UInt8", "types", 1, &types);
    s.push_str("      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n");
    s
}

impl VtkSink {
    pub fn create(dir: &Path) -> Result<Self, BridgeError> {
        std::fs::create_dir_all(dir).map_err(BridgeError::io("creating", dir))?;
        Ok(Self { dir: dir.to_path_buf(), written: Vec::new() })
    }

    fn write_pvd(&self) -> Result<(), BridgeError> {
        for (series, pick) in [("points", 0), ("nodes", 1)] {
            let mut s = String::from(
                "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">\n  <Collection>\n",
            );
            for (t, p, n) in &self.written {
                let f = if pick == 0 { p } else { n };
                let _ = writeln!(s, "    <DataSet timestep=\"{t:e}\" group=\"\" part=\"0\" file=\"{f}\"/>");
            }
            s.push_str("  </Collection>\n</VTKFile>\n");
            write_atomic(&self.dir.join(format!("{series}.pvd")), &s)?;
        }
        Ok(())
    }
}

impl Sink for VtkSink {
    fn name(&self) -> &'static str {
        "vtk"
    }

    fn sample(&mut self, _: &Sample) -> Result<(), BridgeError> {
        Ok(())
    }

    fn fields(&mut self, f: &Fields) -> Result<(), BridgeError> {
        let pf = format!("points_{:06}.vtu", f.step);
        let nf = format!("nodes_{:06}.vtu", f.step);
        let points = vtu(
            &f.points,
            &[],
            &[
                ("pressure", 1, f.pressure.clone()),
                ("plastic_strain", 1, f.plastic_strain.clone()),
                ("volume", 1, f.volume.clone()),
            ],
        );
        write_atomic(&self.dir.join(&pf), &points)?;
        let v3 = |v: &[[f64; 2]]| v.iter().flat_map(|p| [p[0], p[1], 0.0]).collect::<Vec<f64>>();
        let nodes = vtu(
            &f.nodes,
            &f.cells,
            &[("displacement", 3, v3(&f.node_displacement)), ("velocity", 3, v3(&f.node_velocity))],
        );
        write_atomic(&self.dir.join(&nf), &nodes)?;
        self.written.push((f.time, pf, nf));
        self.write_pvd()
    }

    fn finish(&mut self) -> Result<(), BridgeError> {
        self.write_pvd()
    }
}
