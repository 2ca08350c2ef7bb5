//! Reading user input: cell files and preset names, with errors that name the file, line and key.

use anyhow::{anyhow, Context, Result};
use spermsim::morphology::{preset, PRESET_SLUGS};
use spermsim::CellParams;
use std::path::Path;

/// A piece of user input as it may appear in a message: control characters and other
/// non-printing characters escaped (`\u{1b}`), at most 40 characters (then `…`), so that raw
/// binary or terminal escapes are never echoed to the terminal.
pub fn shown(text: &str) -> String {
    let mut out = String::new();
    for (i, c) in text.chars().enumerate() {
        if i == 40 {
            out.push('…');
            break;
        }
        if c.is_control() || c == '\u{fffd}' || c == '\u{feff}' {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

/// Parse TOML text into `T`, turning serde's message into one line naming file, line and the
/// dotted key (the table header above the line, plus the key on it) where the error sits.
pub fn parse_toml<T: serde::de::DeserializeOwned>(text: &str, path: &Path) -> Result<T> {
    toml::from_str::<T>(text).map_err(|e| {
        let msg = e.message().replace('\n', " ");
        let Some(span) = e.span() else {
            return anyhow!("{}: {}", path.display(), msg.trim());
        };
        let start = span.start.min(text.len());
        let line_no = text[..start].matches('\n').count() + 1;
        let line = text.lines().nth(line_no - 1).unwrap_or("").trim();
        let table = text[..start]
            .lines()
            .rev()
            .map(str::trim)
            .find(|l| l.starts_with('[') && l.ends_with(']'))
            .map(|l| l.trim_matches(|c| c == '[' || c == ']').trim().to_string());
        let key = line
            .split_once('=')
            .map(|(k, _)| k.trim().trim_matches('"').to_string())
            .filter(|k| !k.is_empty() && !k.starts_with('['));
        let dotted = match (table, key) {
            (Some(t), Some(k)) => format!(", key `{t}.{k}`"),
            (None, Some(k)) => format!(", key `{k}`"),
            _ => String::new(),
        };
        anyhow!("{}, line {line_no}{dotted}: {}", path.display(), msg.trim())
    })
}

/// Read an input file of at most `limit` bytes: only a regular file (a directory, FIFO or
/// device such as /dev/zero would block or never end), read through a bound so that a file
/// growing while it is read cannot exhaust memory. `what` names the file in errors
/// ("cell file").
pub fn read_bounded(path: &Path, what: &str, limit: &spermsim::limits::Limit) -> Result<Vec<u8>> {
    use std::io::Read;
    let meta = std::fs::metadata(path)
        .with_context(|| format!("cannot read {what} {}", path.display()))?;
    if !meta.is_file() {
        return Err(anyhow!(
            "{what} {}: not a regular file (a directory, device or pipe)",
            path.display()
        ));
    }
    let max = limit.max as u64;
    if meta.len() > max {
        return Err(anyhow!(
            "{what} {}: {} bytes; {}",
            path.display(),
            meta.len(),
            limit.describe(meta.len() as f64)
        ));
    }
    let f = std::fs::File::open(path)
        .with_context(|| format!("cannot read {what} {}", path.display()))?;
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    f.take(max + 1)
        .read_to_end(&mut bytes)
        .with_context(|| format!("cannot read {what} {}", path.display()))?;
    if bytes.len() as u64 > max {
        return Err(anyhow!(
            "{what} {}: grew past the limit while read; {}",
            path.display(),
            limit.describe(bytes.len() as f64)
        ));
    }
    Ok(bytes)
}

/// [`read_bounded`] for UTF-8 text (configuration files).
pub fn read_config_text(path: &Path, what: &str) -> Result<String> {
    let bytes = read_bounded(path, what, &spermsim::limits::CONFIG_FILE_BYTES)?;
    String::from_utf8(bytes).map_err(|e| {
        anyhow!(
            "{what} {}: not UTF-8 text (invalid byte at offset {})",
            path.display(),
            e.utf8_error().valid_up_to()
        )
    })
}

/// Load and validate a cell file.
pub fn load_cell_file(path: &Path) -> Result<CellParams> {
    let text = read_config_text(path, "cell file")?;
    cell_from_text(&text, path)
}

/// Parse and validate the text of a cell file read from `path` (errors located in it).
pub fn cell_from_text(text: &str, path: &Path) -> Result<CellParams> {
    let cell: CellParams = parse_toml(text, path)?;
    cell.validate()
        .map_err(|e| located(blame_changed_fraction(e, &cell), text, path))?;
    refuse_unusable_cell(&cell).map_err(|e| located(e, text, path))?;
    Ok(cell)
}

/// The library reports fractions that do not sum to 1 on `head.membrane_fraction`; a user who
/// changed `nucleus_fraction` (or `acrosome_fraction`) is pointed at the key they changed —
/// the fraction(s) that differ from the normal cell's — with all three values.
fn blame_changed_fraction(e: spermsim::Error, cell: &CellParams) -> spermsim::Error {
    let spermsim::Error::InvalidParameter { field, why, .. } = &e else {
        return e;
    };
    if field != "head.membrane_fraction" || !why.contains("sum to") {
        return e;
    }
    let (h, n) = (&cell.head, CellParams::normal().head);
    let values = [
        (
            "head.nucleus_fraction",
            h.nucleus_fraction,
            n.nucleus_fraction,
        ),
        (
            "head.acrosome_fraction",
            h.acrosome_fraction,
            n.acrosome_fraction,
        ),
        (
            "head.membrane_fraction",
            h.membrane_fraction,
            n.membrane_fraction,
        ),
    ];
    let Some((key, v, _)) = values.iter().find(|(_, v, normal)| v != normal) else {
        return e;
    };
    spermsim::Error::param(
        *key,
        v,
        format!(
            "{why} (nucleus {} + acrosome {} + membrane {}; the normal cell's: {} + {} + {})",
            h.nucleus_fraction,
            h.acrosome_fraction,
            h.membrane_fraction,
            n.nucleus_fraction,
            n.acrosome_fraction,
            n.membrane_fraction
        ),
    )
}

/// What the library's `validate` allows but no run can use, refused where a cell file is read
/// (so `spermsim cell show` and every command agree): an empty name (the label of every
/// output) and an `axoneme.group_three` that produces no bending moment (the switch-point
/// beat's active group; a symmetric one such as 1, 4, 7 cancels).
fn refuse_unusable_cell(cell: &CellParams) -> std::result::Result<(), spermsim::Error> {
    if cell.name.trim().is_empty() {
        return Err(spermsim::Error::param(
            "name",
            format!("{:?}", cell.name),
            "a cell needs a name (it labels every output)",
        ));
    }
    // The library's own check of the switch-point beat (its lever arm), made here already.
    let (m3, _) = spermsim::beat::switch_point::group_moments(cell, 1.0, 1.0);
    if m3.length() < 1e-9 * cell.axoneme_doublet_ring_radius_m() {
        return Err(spermsim::Error::param(
            "axoneme.group_three",
            format!("{:?}", cell.axoneme.group_three),
            "these doublets are spaced evenly round the axoneme, so their pull cancels and \
             the switch-point beat gets no bending moment; choose an adjacent group such as \
             [2, 3, 4]",
        ));
    }
    Ok(())
}

/// 1-based line of the header `[table]` in TOML `text`.
pub fn locate_table(text: &str, table: &str) -> Option<usize> {
    if table.is_empty() {
        return None;
    }
    text.lines()
        .position(|l| {
            let l = l.trim();
            l.starts_with('[')
                && l.ends_with(']')
                && l.trim_matches(|c| c == '[' || c == ']').trim() == table
        })
        .map(|i| i + 1)
}

/// Prefix a library error with the file and, for a parameter error, the line of its key.
pub fn located(e: spermsim::Error, text: &str, path: &Path) -> anyhow::Error {
    let line = match &e {
        spermsim::Error::InvalidParameter { field, .. } => locate_key(text, field),
        _ => None,
    };
    match line {
        Some(l) => anyhow!("{}, line {l}: {e}", path.display()),
        None => anyhow!("{}: {e}", path.display()),
    }
}

/// 1-based line of the dotted key `table.key` (or a top-level `key`) in TOML `text`.
pub fn locate_key(text: &str, dotted: &str) -> Option<usize> {
    let (table, key) = match dotted.rsplit_once('.') {
        Some((t, k)) => (t, k),
        None => ("", dotted),
    };
    let mut current = String::new();
    for (i, raw) in text.lines().enumerate() {
        let l = raw.trim();
        if l.starts_with('[') && l.ends_with(']') {
            current = l.trim_matches(|c| c == '[' || c == ']').trim().to_string();
            continue;
        }
        if let Some((k, _)) = l.split_once('=') {
            let k = k.trim().trim_matches('"');
            if current == table && k == key {
                return Some(i + 1);
            }
            if current.is_empty() && table.is_empty() && k == key {
                return Some(i + 1);
            }
        }
    }
    None
}

/// Resolve a preset by id (A–O) or slug.
pub fn load_preset(key: &str) -> Result<CellParams> {
    let p = preset(key).ok_or_else(|| {
        anyhow!(
            "unknown preset `{key}`: use an id A–O or one of {}",
            PRESET_SLUGS.join(", ")
        )
    })?;
    Ok(p.cell)
}

/// Exactly one of `--preset` / `--cell`.
pub fn cell_from_args(preset: Option<&str>, cell: Option<&Path>) -> Result<CellParams> {
    match (preset, cell) {
        (Some(p), None) => load_preset(p),
        (None, Some(f)) => load_cell_file(f),
        (None, None) => Err(anyhow!("give a cell: --preset <id|slug> or --cell FILE")),
        (Some(_), Some(_)) => Err(anyhow!("give either --preset or --cell, not both")),
    }
}
