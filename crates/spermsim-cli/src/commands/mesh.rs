//! `spermsim mesh`: export a cell's surface mesh.
//!
//! The output path is checked before anything is meshed ([`OutputFile`]): an existing file is
//! replaced only when spermsim wrote it (or with `--force`), and a directory, symbolic link,
//! device node, FIFO or socket is never replaced. Without `--out` the file is named after the
//! cell, in the current directory, with the name made safe ([`safe_file_stem`]: no path
//! separators, no `..`, no hidden or empty names, no control characters). The triangle count
//! is computed up front and checked against [`spermsim::limits::MESH_TRIANGLES`].

use crate::export::output_dir::OutputFile;
use crate::export::{write_mesh_to, MeshFormat};
use crate::input::cell_from_args;
use anyhow::{anyhow, Result};
use spermsim::geometry::{CellGeometry, MeshOptions};
use std::path::PathBuf;

/// Arguments of `spermsim mesh`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Preset id (A–O) or slug.
    #[arg(long, conflicts_with = "cell")]
    pub preset: Option<String>,
    /// A TOML cell file.
    #[arg(long)]
    pub cell: Option<PathBuf>,
    /// Output format.
    #[arg(long, value_enum, default_value = "stl")]
    pub format: MeshFormat,
    /// Output file (default: `<cell name>.<format extension>` in the current directory, the
    /// name made safe for a file name). An existing file is replaced only when spermsim wrote
    /// it; no other file or folder is touched.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace the file `--out` names even when spermsim did not write it (the one file
    /// spermsim writes; nothing else is touched). Never replaces a directory, a symbolic link
    /// or a device.
    #[arg(long)]
    pub force: bool,
    /// Include the 9+2 axonemal filaments as inner shells.
    #[arg(long)]
    pub axoneme: bool,
    /// Resolution R, 2 … 256 (head from a geodesic sphere of frequency R; tubes 2R segments
    /// around); the mesh may have at most 10⁷ triangles.
    #[arg(long, default_value_t = MeshOptions::default().resolution)]
    pub resolution: usize,
}

/// A file stem from a cell name: ASCII letters, digits, `-`, `_` and `.` kept, every other
/// character (path separators, spaces, control characters, non-ASCII) replaced by `_`, leading
/// dots dropped (no hidden files, no `..`), at most 100 characters, `cell` if nothing is left.
pub fn safe_file_stem(name: &str) -> String {
    let mapped: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.') {
                c
            } else {
                '_'
            }
        })
        .collect();
    let stem: String = mapped
        .trim_start_matches('.')
        .trim_end_matches('.')
        .chars()
        .take(100)
        .collect();
    if stem.is_empty() || stem.chars().all(|c| c == '_') {
        "cell".to_string()
    } else {
        stem
    }
}

/// Run `spermsim mesh`.
pub fn run(args: Args) -> Result<()> {
    if !(2..=256).contains(&args.resolution) {
        return Err(anyhow!(
            "--resolution {} is out of range: use 2 … 256",
            args.resolution
        ));
    }
    if let Some(out) = &args.out {
        // --out first: a refused path costs nothing.
        OutputFile::prepare(out, args.force)?;
    }
    let cell = cell_from_args(args.preset.as_deref(), args.cell.as_deref())?;
    let opts = MeshOptions {
        resolution: args.resolution,
        axoneme: args.axoneme,
    };
    CellGeometry::check_size(&cell, &opts).map_err(|e| {
        anyhow!(
            "{}",
            e.to_string().replace("`resolution`", "`--resolution`")
        )
    })?;
    let out = args.out.clone().unwrap_or_else(|| {
        PathBuf::from(format!(
            "{}.{}",
            safe_file_stem(&cell.name),
            args.format.extension()
        ))
    });
    let target = OutputFile::prepare(&out, args.force)?;
    let g = CellGeometry::build(&cell, None, &opts).map_err(|e| anyhow!("{e}"))?;
    write_mesh_to(&g.parts, args.format, target)?;
    let tris: usize = g.parts.iter().map(|p| p.mesh.triangles.len()).sum();
    let mp = g.mass_properties();
    eprintln!(
        "wrote {} ({} parts, {} triangles, cell volume {:.3} µm³, mass {:.3e} kg; units µm)",
        out.display(),
        g.parts.len(),
        tris,
        mp.volume * 1e18,
        mp.mass
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::safe_file_stem;

    #[test]
    fn names_from_cell_files_are_made_safe() {
        assert_eq!(safe_file_stem("normal"), "normal");
        assert_eq!(safe_file_stem("../../etc/passwd"), "_.._etc_passwd");
        assert_eq!(safe_file_stem("/abs/path"), "_abs_path");
        assert_eq!(safe_file_stem(""), "cell");
        assert_eq!(safe_file_stem(".hidden"), "hidden");
        assert_eq!(safe_file_stem(".."), "cell");
        assert_eq!(safe_file_stem("a\u{1b}[31mred"), "a__31mred");
        assert_eq!(safe_file_stem("tête"), "t_te");
        assert_eq!(safe_file_stem(&"x".repeat(500)).len(), 100);
    }
}
