//! Writing results: atomic file writes, CSV tables, ParaView files (`.vtp` + `.pvd`) and JSON.
//! Nothing here knows about SPH: callers hand over plain arrays.

use nalgebra::{Matrix2, Vector2};
use std::fmt::Write as _;
use std::io;
use std::path::{Path, PathBuf};

/// Writes `contents` to `path` atomically: a temporary file in the same folder, then a rename, so a
/// reader (or a crash) never sees a half-written file.
pub fn write_atomic(path: &Path, contents: &[u8]) -> io::Result<()> {
    let dir = path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)?;
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    let tmp = dir.join(format!(".{name}.tmp"));
    std::fs::write(&tmp, contents)?;
    std::fs::rename(&tmp, path)
}

/// Per-particle fields for one ParaView frame.
pub struct Frame<'a> {
    /// Positions \[m\].
    pub x: &'a [Vector2<f64>],
    /// Velocities \[m/s\].
    pub v: &'a [Vector2<f64>],
    /// Densities \[kg/m³\].
    pub rho: &'a [f64],
    /// Pressures \[Pa\].
    pub p: &'a [f64],
    /// Extra stress T \[Pa\].
    pub stress: &'a [Matrix2<f64>],
    /// Particle kind (0 fluid, 1 wall, 2 dummy).
    pub kind: &'a [u8],
}

/// A time series of `.vtp` frames under `dir/vtk/` indexed by `dir/particles.pvd`.
#[derive(Debug)]
pub struct VtkSeries {
    dir: PathBuf,
    frames: Vec<(f64, String)>,
}

impl VtkSeries {
    /// A new series in `dir`.
    pub fn new(dir: &Path) -> Self {
        VtkSeries {
            dir: dir.to_path_buf(),
            frames: vec![],
        }
    }

    /// A series in `dir` that already holds `frames` (time, file under `dir`), e.g. a run
    /// continued from a checkpoint: the next frame is numbered after them.
    pub fn with_frames(dir: &Path, frames: Vec<(f64, String)>) -> Self {
        VtkSeries {
            dir: dir.to_path_buf(),
            frames,
        }
    }

    /// The frames written so far: (time \[s\], file under the series' folder).
    pub fn frames(&self) -> &[(f64, String)] {
        &self.frames
    }

    /// Writes one frame at time `t` and rewrites the `.pvd` index.
    pub fn write(&mut self, t: f64, f: &Frame) -> io::Result<()> {
        let name = format!("vtk/particles_{:04}.vtp", self.frames.len());
        write_atomic(&self.dir.join(&name), vtp(f).as_bytes())?;
        self.frames.push((t, name));
        let mut pvd = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n<Collection>\n");
        for (t, n) in &self.frames {
            let _ = writeln!(
                pvd,
                "<DataSet timestep=\"{t:e}\" group=\"\" part=\"0\" file=\"{n}\"/>"
            );
        }
        pvd.push_str("</Collection>\n</VTKFile>\n");
        write_atomic(&self.dir.join("particles.pvd"), pvd.as_bytes())
    }
}

fn array_f64(out: &mut String, name: &str, comps: usize, values: impl Iterator<Item = f64>) {
    let _ = writeln!(out, "<DataArray type=\"Float64\" Name=\"{name}\" NumberOfComponents=\"{comps}\" format=\"ascii\">");
    for (k, v) in values.enumerate() {
        let _ = write!(
            out,
            "{v:e}{}",
            if (k + 1) % (3 * comps.max(1)) == 0 {
                '\n'
            } else {
                ' '
            }
        );
    }
    out.push_str("\n</DataArray>\n");
}

/// Serialises one frame as VTK XML PolyData (ASCII), one vertex per particle.
pub fn vtp(f: &Frame) -> String {
    let n = f.x.len();
    let mut s = String::with_capacity(n * 200);
    s.push_str("<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n<PolyData>\n");
    let _ = writeln!(
        s,
        "<Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"{n}\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">"
    );
    s.push_str("<Points>\n");
    array_f64(
        &mut s,
        "Points",
        3,
        f.x.iter().flat_map(|p| [p.x, p.y, 0.0]),
    );
    s.push_str(
        "</Points>\n<Verts>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n",
    );
    for k in 0..n {
        let _ = write!(s, "{k} ");
    }
    s.push_str("\n</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n");
    for k in 1..=n {
        let _ = write!(s, "{k} ");
    }
    s.push_str("\n</DataArray>\n</Verts>\n<PointData Scalars=\"pressure\" Vectors=\"velocity\">\n");
    array_f64(
        &mut s,
        "velocity",
        3,
        f.v.iter().flat_map(|v| [v.x, v.y, 0.0]),
    );
    array_f64(&mut s, "density", 1, f.rho.iter().copied());
    array_f64(&mut s, "pressure", 1, f.p.iter().copied());
    array_f64(&mut s, "txx", 1, f.stress.iter().map(|t| t[(0, 0)]));
    array_f64(&mut s, "tyy", 1, f.stress.iter().map(|t| t[(1, 1)]));
    array_f64(&mut s, "txy", 1, f.stress.iter().map(|t| t[(0, 1)]));
    array_f64(
        &mut s,
        "n1",
        1,
        f.stress.iter().map(|t| t[(0, 0)] - t[(1, 1)]),
    );
    s.push_str(
        "<DataArray type=\"UInt8\" Name=\"kind\" NumberOfComponents=\"1\" format=\"ascii\">\n",
    );
    for k in f.kind {
        let _ = write!(s, "{k} ");
    }
    s.push_str("\n</DataArray>\n</PointData>\n</Piece>\n</PolyData>\n</VTKFile>\n");
    s
}

/// A CSV table built in memory and written atomically. Serialises as its text.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(transparent)]
pub struct Csv {
    text: String,
}

impl Csv {
    /// A table with the given header columns.
    pub fn new(header: &[&str]) -> Self {
        Csv {
            text: format!("{}\n", header.join(",")),
        }
    }

    /// Appends a row of numbers (full precision, `{:e}`).
    pub fn row(&mut self, values: &[f64]) {
        let line: Vec<String> = values.iter().map(|v| format!("{v:e}")).collect();
        self.text.push_str(&line.join(","));
        self.text.push('\n');
    }

    /// The CSV text.
    pub fn as_str(&self) -> &str {
        &self.text
    }

    /// Writes the table atomically.
    pub fn write(&self, path: &Path) -> io::Result<()> {
        write_atomic(path, self.text.as_bytes())
    }
}
