//! Mesh writers: STL, OBJ, VTU (ParaView) and glTF (Blender).
//!
//! Coordinates are written in micrometres (1 file unit = 1 µm): the cell is 60 µm long, a
//! comfortable size in ParaView and Blender, where metres would make it vanish. Each format
//! keeps the parts apart in its own way: OBJ objects, VTU cell data `part_id` (with the part
//! names as field data), glTF one node and mesh per part, and STL as one solid whose parts are
//! its connected components.
//!
//! Writers go through [`write_atomically`]: the file appears under its name only once complete.

mod gltf;
mod obj;
pub mod output_dir;
pub mod pvd;
mod stl;
pub mod viewer;
mod vtu;

use anyhow::{Context, Result};
use clap::ValueEnum;
use spermsim::geometry::Part;
use std::io::Write;
use std::path::Path;

pub use self::gltf::write_gltf;
pub use self::obj::write_obj;
pub use self::stl::write_stl;
pub use self::vtu::{write_vtu, write_vtu_parts};

/// Mesh file formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MeshFormat {
    /// Binary STL (one solid; parts are its connected components).
    Stl,
    /// Wavefront OBJ, one object per part.
    Obj,
    /// VTK XML unstructured grid, `part_id` as cell data.
    Vtu,
    /// glTF 2.0: `.glb` binary, or `.gltf` JSON with an embedded buffer; one node per part.
    Gltf,
}

impl MeshFormat {
    /// Default file extension.
    pub fn extension(self) -> &'static str {
        match self {
            MeshFormat::Stl => "stl",
            MeshFormat::Obj => "obj",
            MeshFormat::Vtu => "vtu",
            MeshFormat::Gltf => "glb",
        }
    }
}

/// Metres to file units (µm).
pub(crate) const SCALE: f64 = 1e6;

/// The triangles of all parts with vertex indices into the concatenated vertex list
/// (0-based), in part order: the numbering OBJ (plus one) and VTU use.
pub(crate) fn global_triangles(parts: &[Part]) -> impl Iterator<Item = [usize; 3]> + '_ {
    let mut base = 0usize;
    parts.iter().flat_map(move |p| {
        let b = base;
        base += p.mesh.vertices.len();
        p.mesh
            .triangles
            .iter()
            .map(move |t| t.map(|i| i as usize + b))
    })
}

/// Write `parts` to `path` in `format`.
pub fn write_mesh(parts: &[Part], format: MeshFormat, path: &Path) -> Result<()> {
    write_atomically(path, |w| match format {
        MeshFormat::Stl => write_stl(parts, w),
        MeshFormat::Obj => write_obj(parts, w),
        MeshFormat::Vtu => write_vtu(parts, w),
        MeshFormat::Gltf => {
            let json = path
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("gltf"));
            write_gltf(parts, json, w)
        }
    })
}

/// Write `parts` in `format` through a checked output file (`spermsim mesh`).
pub fn write_mesh_to(
    parts: &[Part],
    format: MeshFormat,
    target: output_dir::OutputFile,
) -> Result<()> {
    let json = target
        .path()
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gltf"));
    target.write(|w| match format {
        MeshFormat::Stl => write_stl(parts, w),
        MeshFormat::Obj => write_obj(parts, w),
        MeshFormat::Vtu => write_vtu(parts, w),
        MeshFormat::Gltf => write_gltf(parts, json, w),
    })
}

/// Write through a temporary file beside `path`, renamed into place only on success, so that an
/// interrupted or failed write never leaves a complete-looking file.
pub fn write_atomically(path: &Path, f: impl FnOnce(&mut dyn Write) -> Result<()>) -> Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .context("output path has no file name")?
        .to_string_lossy();
    let tmp = dir.join(format!(".{name}.partial"));
    let result = (|| -> Result<()> {
        let file = std::fs::File::create(&tmp)
            .with_context(|| format!("cannot create {}", tmp.display()))?;
        let mut w = std::io::BufWriter::new(file);
        f(&mut w)?;
        w.flush()?;
        drop(w);
        std::fs::rename(&tmp, path).with_context(|| format!("cannot write {}", path.display()))?;
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}
