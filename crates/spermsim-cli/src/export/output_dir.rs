//! Safe outputs: `--out` is checked before any work, results are staged and committed at the
//! end, and nothing spermsim did not write is ever deleted.
//!
//! **The one rule.** spermsim replaces only the files it writes. Every other file and folder
//! in `--out` — the user's notes, a `sub/` folder, files left in spermsim's own subfolders —
//! is kept, with or without `--force`. `--force` only widens *which directories* may be
//! written into and lets spermsim's new files replace same-named files it did not write; it
//! never removes anything else, and never replaces a folder by a file or a file by a folder.
//!
//! **Directories** ([`OutputDir`]). A command calls [`OutputDir::prepare`] first, before it
//! computes anything. That checks `--out` and refuses, with a one-line error, anything it may
//! not write into:
//! * a path that does not exist is fine (its parent must);
//! * an existing directory is written into without `--force` only when it is empty or a
//!   previous output of the *same* command: it holds the marker [`MARKER`]
//!   (`.spermsim-output`, JSON naming the command and every file spermsim wrote), or — for
//!   outputs written before the marker existed — the command's signature files
//!   ([`legacy_signature`]: `summary.json` + `trajectory.csv` for `run`, `summary.json` +
//!   `report.md` for `study`, `beat.json` + `waveform.csv` for `beat`). The free-space study
//!   and the studies near a wall or in a channel are different commands here (`study`,
//!   `study --boundary wall`, `study --boundary channel`), so one never replaces the other;
//! * any other directory — the user's own files, another command's output — is refused
//!   without `--force`; with it, spermsim's files are added, and of the entries already there
//!   only the files the previous output of this command listed (none, for a foreign
//!   directory) and the files of the same name as a new one are replaced;
//! * a file, a symbolic link or a device at `--out` is always refused.
//!
//! The command then writes into the staging directory [`OutputDir::path`], a hidden sibling
//! `.NAME.spermsim-staging-PID`, and calls [`OutputDir::commit`], which writes the marker,
//! checks `--out` again and swaps the results in: the previous output is renamed aside, the
//! staging directory renamed to `--out`, every entry of the previous output that is not a
//! file the marker lists moved across (folders merged file by file), and what is left of the
//! previous output — only files spermsim wrote — removed. A guard dropped without commit (an error) removes its staging
//! directory.
//!
//! **Signals.** SIGINT, SIGTERM and SIGHUP remove every staging directory and partial file of
//! the process and then end it as the signal would (status 130/143 in a shell); a commit in
//! progress finishes first (both hold one lock), so an interrupted rerun leaves the previous
//! output intact. A process killed outright (SIGKILL, power loss) leaves its staging
//! directory behind: the next [`OutputDir::prepare`] or [`OutputFile::prepare`] in the same
//! parent removes the staging directories and partial files of processes that no longer run
//! (their pid is in the name), and finishes a swap that was cut short.
//!
//! **Files** ([`OutputFile`], `spermsim mesh`): the file is written to a partial sibling and
//! renamed into place. An existing regular file is replaced when spermsim wrote it (its first
//! 4 KiB name spermsim, as every mesh writer does) or with `--force`; a directory, symbolic
//! link, device node, FIFO or socket is never replaced.

use anyhow::{anyhow, bail, Context, Result};
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard, Once};

/// Name of the marker file in every output directory.
pub const MARKER: &str = ".spermsim-output";

const STAGING: &str = ".spermsim-staging-";
const OLD: &str = ".spermsim-old-";
const PARTIAL: &str = ".spermsim-partial-";

/// Contents of the marker.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Marker {
    /// The command that wrote the directory (`run`, `beat`, `study`, …).
    pub command: String,
    /// spermsim version.
    pub spermsim_version: String,
    /// Every file spermsim wrote, relative to the directory, `/`-separated, sorted.
    pub files: Vec<String>,
}

/// Signature files of outputs written before the marker existed, by command.
pub fn legacy_signature(command: &str) -> &'static [&'static str] {
    match command {
        "run" => &["summary.json", "trajectory.csv"],
        "study" => &["summary.json", "report.md"],
        "beat" => &["beat.json", "waveform.csv"],
        _ => &[],
    }
}

/// What an existing `--out` directory is.
#[derive(Debug, Clone, PartialEq)]
enum Existing {
    /// Nothing there.
    Absent,
    /// A directory to write into. `owned`: the files (relative, `/`-separated) of a previous
    /// output of this command, which the new output replaces or removes; every other entry is
    /// kept. `legacy`: an old output without a marker, whose spermsim files are its signature
    /// files and the ones the new output writes.
    Into {
        owned: BTreeSet<String>,
        legacy: bool,
    },
}

/// Paths this process must clean up on a signal.
#[derive(Debug, Default)]
struct Registry {
    paths: Vec<PathBuf>,
}

static REGISTRY: Mutex<Registry> = Mutex::new(Registry { paths: Vec::new() });
static HANDLERS: Once = Once::new();

fn registry() -> MutexGuard<'static, Registry> {
    REGISTRY.lock().unwrap_or_else(|p| p.into_inner())
}

/// Remove a staging directory or partial file; a directory is first renamed so that nothing
/// can be created in it while it is removed.
fn remove_path(p: &Path) {
    let Ok(meta) = std::fs::symlink_metadata(p) else {
        return;
    };
    if meta.is_dir() {
        let doomed = p.with_file_name(format!(
            "{}.removing",
            p.file_name().unwrap_or_default().to_string_lossy()
        ));
        let target = if std::fs::rename(p, &doomed).is_ok() {
            doomed
        } else {
            p.to_path_buf()
        };
        for _ in 0..5 {
            if std::fs::remove_dir_all(&target).is_ok() || !target.exists() {
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
    } else {
        let _ = std::fs::remove_file(p);
    }
}

fn register(p: &Path) {
    install_signal_handlers();
    registry().paths.push(p.to_path_buf());
}

fn unregister(reg: &mut Registry, p: &Path) {
    reg.paths.retain(|q| q != p);
}

/// Install (once) the handlers that clean up on SIGINT, SIGTERM and SIGHUP.
pub fn install_signal_handlers() {
    HANDLERS.call_once(|| {
        #[cfg(unix)]
        {
            use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
            if let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP])
            {
                std::thread::spawn(move || {
                    if let Some(sig) = signals.forever().next() {
                        // Holding the lock: a commit in progress finishes first, and none
                        // starts after the clean-up.
                        let reg = registry();
                        for p in &reg.paths {
                            remove_path(p);
                        }
                        let _ = signal_hook::low_level::emulate_default_handler(sig);
                        std::process::exit(128 + sig);
                    }
                });
            }
        }
    });
}

/// True when a process with this pid runs (Linux: /proc; elsewhere assumed alive).
fn pid_alive(pid: u32) -> bool {
    if pid == std::process::id() {
        return true;
    }
    let proc_root = Path::new("/proc");
    if !proc_root.join("self").exists() {
        return true;
    }
    proc_root.join(pid.to_string()).exists()
}

/// The pid in a name `….<tag>PID` or `….<tag>PID.removing`.
fn pid_of(name: &str, tag: &str) -> Option<u32> {
    let rest = &name[name.rfind(tag)? + tag.len()..];
    rest.trim_end_matches(".removing").parse().ok()
}

/// Remove the staging directories and partial files of dead processes in `parent`, and finish
/// (or undo) a swap a dead process left half done.
pub fn sweep_stale(parent: &Path) {
    let Ok(entries) = std::fs::read_dir(parent) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if !name.starts_with('.') {
            continue;
        }
        let path = e.path();
        for tag in [STAGING, PARTIAL, ".tmp-"] {
            if let Some(pid) = pid_of(&name, tag) {
                if !pid_alive(pid) {
                    remove_path(&path);
                }
            }
        }
        if let Some(pid) = pid_of(&name, OLD) {
            if pid_alive(pid) {
                continue;
            }
            // `.NAME.spermsim-old-PID`: the previous output of NAME, renamed aside by a commit
            // that did not finish. Put it back if NAME is gone, else move the user's files
            // still in it across and remove it.
            let base = name[1..name.rfind(OLD).unwrap_or(1)].to_string();
            let out = parent.join(&base);
            if !out.exists() {
                let _ = std::fs::rename(&path, &out);
            } else {
                let owned: BTreeSet<String> = read_marker(&path)
                    .map(|m| m.files.into_iter().collect())
                    .unwrap_or_default();
                merge_kept_entries(&path, &out, "", &owned);
                remove_path(&path);
            }
        }
    }
}

fn read_marker(dir: &Path) -> Option<Marker> {
    let text = std::fs::read_to_string(dir.join(MARKER)).ok()?;
    serde_json::from_str(&text).ok()
}

fn join_rel(rel: &str, name: &str) -> String {
    if rel.is_empty() {
        name.to_string()
    } else {
        format!("{rel}/{name}")
    }
}

/// True when a file of `owned` lies under the folder `rel`.
fn owns_under(owned: &BTreeSet<String>, rel: &str) -> bool {
    let prefix = format!("{rel}/");
    owned
        .range(prefix.clone()..)
        .next()
        .is_some_and(|f| f.starts_with(&prefix))
}

/// Move every entry of the previous output `from` that is not a file spermsim wrote (`owned`,
/// relative to the output's root; `rel` is `from`'s place in it) into the new output `to`.
/// Folders present in both are merged entry by entry; a folder spermsim made is kept only for
/// the user's files in it; a file the new output also writes stays behind (it was checked,
/// before the swap, to be spermsim's or replaceable under `--force`).
fn merge_kept_entries(from: &Path, to: &Path, rel: &str, owned: &BTreeSet<String>) {
    let Ok(entries) = std::fs::read_dir(from) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if rel.is_empty() && name == MARKER {
            continue;
        }
        let relp = join_rel(rel, &name);
        let dest = to.join(&name);
        let is_dir = std::fs::symlink_metadata(e.path()).is_ok_and(|m| m.is_dir());
        let dest_meta = std::fs::symlink_metadata(&dest);
        if is_dir {
            match dest_meta {
                Ok(d) if d.is_dir() => merge_kept_entries(&e.path(), &dest, &relp, owned),
                Ok(_) => {}
                Err(_) if owns_under(owned, &relp) => {
                    if std::fs::create_dir(&dest).is_ok() {
                        merge_kept_entries(&e.path(), &dest, &relp, owned);
                        // Nothing of the user's in it: spermsim's old folder goes.
                        let _ = std::fs::remove_dir(&dest);
                    }
                }
                Err(_) => {
                    let _ = std::fs::rename(e.path(), dest);
                }
            }
        } else if !owned.contains(&relp) && dest_meta.is_err() {
            let _ = std::fs::rename(e.path(), dest);
        }
    }
}

/// Before a swap: every entry the new output `new` writes that `old` already holds must be
/// replaceable — a file spermsim wrote (`owned`), or under `force` any file of the same name.
/// A folder where spermsim writes a file, or a file or link where it writes a folder, is never
/// replaced.
fn check_replaceable(
    old: &Path,
    new: &Path,
    rel: &str,
    owned: &BTreeSet<String>,
    force: bool,
    out: &Path,
) -> Result<()> {
    for e in std::fs::read_dir(new).with_context(|| format!("cannot read {}", new.display()))? {
        let e = e.with_context(|| format!("cannot read {}", new.display()))?;
        let name = e.file_name().to_string_lossy().into_owned();
        if rel.is_empty() && name == MARKER {
            continue;
        }
        let relp = join_rel(rel, &name);
        let Ok(old_meta) = std::fs::symlink_metadata(old.join(&name)) else {
            continue;
        };
        let new_is_dir = e.file_type().is_ok_and(|t| t.is_dir());
        match (old_meta.is_dir(), new_is_dir) {
            (true, true) => {
                check_replaceable(&old.join(&name), &e.path(), &relp, owned, force, out)?
            }
            (false, false) if owned.contains(&relp) || (force && old_meta.is_file()) => {}
            (false, false) if old_meta.is_file() => bail!(
                "--out {}: holds `{relp}`, which spermsim did not write but now would; move it \
                 away (or --force to replace that file)",
                out.display()
            ),
            (false, true) if owned.contains(&relp) => {}
            (old_dir, _) => {
                bail!(
                "--out {}: holds `{relp}` ({}), where spermsim now writes a {}; spermsim never \
                 replaces a folder, link or special file it did not write, even with --force: \
                 move it away",
                out.display(),
                if old_dir { "a folder" } else { kind_of(&old_meta) },
                if new_is_dir { "folder" } else { "file" }
            )
            }
        }
    }
    Ok(())
}

fn entry_names(dir: &Path) -> Result<BTreeSet<String>> {
    let mut s = BTreeSet::new();
    for e in std::fs::read_dir(dir).with_context(|| format!("cannot read {}", dir.display()))? {
        let e = e.with_context(|| format!("cannot read {}", dir.display()))?;
        s.insert(e.file_name().to_string_lossy().into_owned());
    }
    Ok(s)
}

/// Every file under `dir`, relative, `/`-separated, sorted.
fn list_files(dir: &Path) -> Result<Vec<String>> {
    fn walk(root: &Path, dir: &Path, out: &mut Vec<String>) -> Result<()> {
        for e in std::fs::read_dir(dir).with_context(|| format!("cannot read {}", dir.display()))? {
            let e = e?;
            let p = e.path();
            if e.file_type()?.is_dir() {
                walk(root, &p, out)?;
            } else {
                let rel = p.strip_prefix(root).unwrap_or(&p);
                out.push(
                    rel.components()
                        .map(|c| c.as_os_str().to_string_lossy().into_owned())
                        .collect::<Vec<_>>()
                        .join("/"),
                );
            }
        }
        Ok(())
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out)?;
    out.sort();
    Ok(out)
}

/// `--out`'s parent directory and file name, or an error naming the option.
fn split_out(out: &Path, option: &str) -> Result<(PathBuf, String)> {
    let name = match out.file_name() {
        Some(n) if !out.ends_with("..") => n.to_string_lossy().into_owned(),
        _ => bail!(
            "{option} {}: give a directory or file name (not `.`, `..` or `/`)",
            out.display()
        ),
    };
    let parent = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
        .to_path_buf();
    match std::fs::metadata(&parent) {
        Ok(m) if m.is_dir() => Ok((parent, name)),
        Ok(_) => bail!(
            "{option} {}: {} is not a directory",
            out.display(),
            parent.display()
        ),
        Err(_) => bail!(
            "{option} {}: parent directory {} does not exist",
            out.display(),
            parent.display()
        ),
    }
}

fn kind_of(meta: &std::fs::Metadata) -> &'static str {
    let ft = meta.file_type();
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if ft.is_block_device() || ft.is_char_device() {
            return "a device";
        }
        if ft.is_fifo() {
            return "a FIFO";
        }
        if ft.is_socket() {
            return "a socket";
        }
    }
    if ft.is_symlink() {
        "a symbolic link"
    } else if ft.is_dir() {
        "a directory"
    } else if ft.is_file() {
        "a file"
    } else {
        "not a regular file"
    }
}

/// Classify an existing `--out` for `command`; refuse what may not be written into (module
/// docs: the one rule).
fn classify(out: &Path, command: &str, force: bool) -> Result<Existing> {
    let meta = match std::fs::symlink_metadata(out) {
        Ok(m) => m,
        Err(_) => return Ok(Existing::Absent),
    };
    if !meta.is_dir() {
        bail!(
            "--out {}: exists and is {}, not a directory; spermsim writes a directory here and \
             never replaces {} (not even with --force): choose another path",
            out.display(),
            kind_of(&meta),
            kind_of(&meta)
        );
    }
    let names = entry_names(out)?;
    let foreign = Existing::Into {
        owned: BTreeSet::new(),
        legacy: false,
    };
    if names.is_empty() {
        return Ok(foreign);
    }
    let refuse = |why: String| -> Result<Existing> {
        if force {
            // Written into; nothing in it is spermsim's, so nothing of it is removed.
            return Ok(Existing::Into {
                owned: BTreeSet::new(),
                legacy: false,
            });
        }
        bail!(
            "--out {}: {why}; choose another directory (or --force to add spermsim's files to \
             it; every file spermsim did not write is kept)",
            out.display()
        )
    };
    if names.contains(MARKER) {
        return match read_marker(out) {
            Some(m) if m.command == command => Ok(Existing::Into {
                owned: m.files.into_iter().collect(),
                legacy: false,
            }),
            Some(m) => refuse(format!(
                "holds the output of `spermsim {}`, not of `spermsim {command}`",
                m.command
            )),
            None => refuse(format!("its {MARKER} marker is unreadable")),
        };
    }
    let sig = legacy_signature(command);
    if !sig.is_empty() && sig.iter().all(|f| out.join(f).is_file()) {
        return Ok(Existing::Into {
            owned: sig.iter().map(|s| s.to_string()).collect(),
            legacy: true,
        });
    }
    for other in ["run", "study", "beat"] {
        let s = legacy_signature(other);
        if other != command && s.iter().all(|f| out.join(f).is_file()) {
            return refuse(format!(
                "holds the output of `spermsim {other}`, not of `spermsim {command}`"
            ));
        }
    }
    refuse(format!(
        "exists and is not a previous `spermsim {command}` output ({} entries spermsim did not write)",
        names.len()
    ))
}

/// A staged output directory: see the module docs.
#[derive(Debug)]
pub struct OutputDir {
    out: PathBuf,
    staging: PathBuf,
    command: String,
    force: bool,
    committed: bool,
}

impl OutputDir {
    /// Check `out` for `command` (refusing what may not be written into; `force` writes into
    /// any directory, keeping every file spermsim did not write), sweep stale staging directories beside it, and create the
    /// staging directory. Call it before any computation.
    pub fn prepare(out: &Path, command: &str, force: bool) -> Result<OutputDir> {
        let (parent, name) = split_out(out, "--out")?;
        classify(out, command, force)?;
        sweep_stale(&parent);
        let staging = parent.join(format!(".{name}{STAGING}{}", std::process::id()));
        if std::fs::symlink_metadata(&staging).is_ok() {
            remove_path(&staging);
        }
        // Registered (and the signal handlers installed) before it exists: a signal can never
        // find a staging directory it does not know.
        register(&staging);
        if let Err(e) = std::fs::create_dir(&staging) {
            unregister(&mut registry(), &staging);
            return Err(anyhow!(e)).with_context(|| {
                format!(
                    "--out {}: cannot create {}",
                    out.display(),
                    staging.display()
                )
            });
        }
        Ok(OutputDir {
            out: out.to_path_buf(),
            staging,
            command: command.to_string(),
            force,
            committed: false,
        })
    }

    /// Where to write the results.
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// The final directory.
    pub fn out(&self) -> &Path {
        &self.out
    }

    /// Write the marker and swap the results into `--out` (module docs).
    pub fn commit(mut self) -> Result<()> {
        let files = list_files(&self.staging)?;
        let marker = Marker {
            command: self.command.clone(),
            spermsim_version: env!("CARGO_PKG_VERSION").to_string(),
            files,
        };
        std::fs::write(
            self.staging.join(MARKER),
            serde_json::to_string_pretty(&marker)? + "\n",
        )
        .with_context(|| format!("cannot write {}", self.staging.join(MARKER).display()))?;
        let mut reg = registry();
        let result = self.swap(&marker);
        if result.is_ok() {
            self.committed = true;
        }
        unregister(&mut reg, &self.staging);
        if result.is_err() {
            remove_path(&self.staging);
        }
        result
    }

    fn swap(&self, marker: &Marker) -> Result<()> {
        let out = &self.out;
        let (mut owned, legacy) = match classify(out, &self.command, self.force)? {
            Existing::Absent => {
                return std::fs::rename(&self.staging, out)
                    .with_context(|| format!("cannot move the results to {}", out.display()));
            }
            Existing::Into { owned, legacy } => (owned, legacy),
        };
        if legacy {
            // An old output without a marker: its spermsim files are those the new one writes.
            owned.extend(marker.files.iter().cloned());
        }
        check_replaceable(out, &self.staging, "", &owned, self.force, out)?;
        let (parent, name) = split_out(out, "--out")?;
        let old = parent.join(format!(".{name}{OLD}{}", std::process::id()));
        std::fs::rename(out, &old)
            .with_context(|| format!("cannot move the previous {} aside", out.display()))?;
        if let Err(e) = std::fs::rename(&self.staging, out) {
            let _ = std::fs::rename(&old, out);
            return Err(anyhow!(e))
                .with_context(|| format!("cannot move the results to {}", out.display()));
        }
        merge_kept_entries(&old, out, "", &owned);
        remove_path(&old);
        Ok(())
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        if !self.committed {
            let mut reg = registry();
            unregister(&mut reg, &self.staging);
            remove_path(&self.staging);
        }
    }
}

/// A single output file written through a partial sibling (module docs).
#[derive(Debug)]
pub struct OutputFile {
    path: PathBuf,
    partial: PathBuf,
    force: bool,
    committed: bool,
}

/// True when the first 4 KiB of the file at `path` name spermsim (every mesh writer puts its
/// name in the header: STL's 80 bytes, OBJ's first comment, VTU's comment, glTF's generator).
pub fn written_by_spermsim(path: &Path) -> bool {
    let Ok(f) = std::fs::File::open(path) else {
        return false;
    };
    let mut head = Vec::with_capacity(4096);
    if f.take(4096).read_to_end(&mut head).is_err() {
        return false;
    }
    head.windows(8).any(|w| w == b"spermsim")
}

fn check_file_target(path: &Path, force: bool) -> Result<()> {
    let Ok(meta) = std::fs::symlink_metadata(path) else {
        return Ok(());
    };
    if meta.is_file() {
        if force || written_by_spermsim(path) {
            return Ok(());
        }
        bail!(
            "--out {}: exists and was not written by spermsim; choose another name (or --force to replace it)",
            path.display()
        );
    }
    bail!(
        "--out {}: exists and is {}; spermsim writes only regular files and never replaces {}",
        path.display(),
        kind_of(&meta),
        kind_of(&meta)
    )
}

impl OutputFile {
    /// Check `path` (module docs) and sweep stale partial files beside it. Call it before any
    /// computation.
    pub fn prepare(path: &Path, force: bool) -> Result<OutputFile> {
        let (parent, name) = split_out(path, "--out")?;
        check_file_target(path, force)?;
        sweep_stale(&parent);
        let partial = parent.join(format!(".{name}{PARTIAL}{}", std::process::id()));
        register(&partial);
        Ok(OutputFile {
            path: path.to_path_buf(),
            partial,
            force,
            committed: false,
        })
    }

    /// The final path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Write the file with `f` and move it into place.
    pub fn write(mut self, f: impl FnOnce(&mut dyn std::io::Write) -> Result<()>) -> Result<()> {
        let result = (|| -> Result<()> {
            let file = std::fs::File::create_new(&self.partial)
                .with_context(|| format!("cannot create {}", self.partial.display()))?;
            let mut w = std::io::BufWriter::new(file);
            f(&mut w)?;
            std::io::Write::flush(&mut w)
                .with_context(|| format!("cannot write {}", self.partial.display()))?;
            drop(w);
            let mut reg = registry();
            let r = check_file_target(&self.path, self.force).and_then(|()| {
                std::fs::rename(&self.partial, &self.path)
                    .with_context(|| format!("cannot write {}", self.path.display()))
            });
            unregister(&mut reg, &self.partial);
            r
        })();
        if result.is_ok() {
            self.committed = true;
        }
        result
    }
}

impl Drop for OutputFile {
    fn drop(&mut self) {
        let mut reg = registry();
        unregister(&mut reg, &self.partial);
        if !self.committed {
            let _ = std::fs::remove_file(&self.partial);
        }
    }
}

/// A staging directory for `out`, created and registered for clean-up on a signal;
/// [`replace_dir`] commits it. For a command that checks `--out` by its own rules before it
/// stages (`sweep`, whose directory is resumed rather than replaced); every other command
/// calls [`OutputDir::prepare`] before computing.
pub fn temp_dir_for(out: &Path) -> Result<PathBuf> {
    let (parent, name) = split_out(out, "--out")?;
    sweep_stale(&parent);
    let tmp = parent.join(format!(".{name}{STAGING}{}", std::process::id()));
    if std::fs::symlink_metadata(&tmp).is_ok() {
        remove_path(&tmp);
    }
    register(&tmp);
    std::fs::create_dir(&tmp).with_context(|| format!("cannot create {}", tmp.display()))?;
    Ok(tmp)
}

/// Commit a staging directory from [`temp_dir_for`] as the output of `command`, with the
/// rules of [`OutputDir::commit`]. On refusal the staging directory is removed.
pub fn replace_dir(tmp: &Path, out: &Path, command: &str) -> Result<()> {
    OutputDir {
        out: out.to_path_buf(),
        staging: tmp.to_path_buf(),
        command: command.to_string(),
        force: false,
        committed: false,
    }
    .commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("spermsim-outdir-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn write_out(out: &Path, command: &str, files: &[(&str, &str)]) -> Result<()> {
        let g = OutputDir::prepare(out, command, false)?;
        for (f, text) in files {
            std::fs::write(g.path().join(f), text).unwrap();
        }
        g.commit()
    }

    #[test]
    fn replaces_own_output_and_keeps_user_files() {
        let d = scratch("own");
        let out = d.join("o");
        write_out(&out, "beat", &[("beat.json", "1"), ("old.csv", "x")]).unwrap();
        std::fs::write(out.join("notes.txt"), "mine").unwrap();
        write_out(&out, "beat", &[("beat.json", "2")]).unwrap();
        assert_eq!(std::fs::read_to_string(out.join("beat.json")).unwrap(), "2");
        assert!(!out.join("old.csv").exists(), "spermsim's old file removed");
        assert_eq!(
            std::fs::read_to_string(out.join("notes.txt")).unwrap(),
            "mine"
        );
        let m = read_marker(&out).unwrap();
        assert_eq!(m.command, "beat");
        assert_eq!(m.files, vec!["beat.json".to_string()]);
        // No staging or old directories are left.
        let left: Vec<String> = entry_names(&d).unwrap().into_iter().collect();
        assert_eq!(left, vec!["o".to_string()]);
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn refuses_foreign_directories_before_work() {
        let d = scratch("foreign");
        let mine = d.join("mine");
        std::fs::create_dir(&mine).unwrap();
        std::fs::write(mine.join("data.csv"), "precious").unwrap();
        let e = OutputDir::prepare(&mine, "beat", false)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("is not a previous `spermsim beat` output"),
            "{e}"
        );
        assert_eq!(
            std::fs::read_to_string(mine.join("data.csv")).unwrap(),
            "precious"
        );
        // Another command's output.
        let study = d.join("study");
        write_out(
            &study,
            "study",
            &[("summary.json", "{}"), ("report.md", "#")],
        )
        .unwrap();
        let e = OutputDir::prepare(&study, "run", false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("holds the output of `spermsim study`"), "{e}");
        // A legacy run output (no marker) is refused by study and accepted by run.
        let legacy = d.join("legacy");
        std::fs::create_dir(&legacy).unwrap();
        std::fs::write(legacy.join("summary.json"), "{}").unwrap();
        std::fs::write(legacy.join("trajectory.csv"), "t").unwrap();
        std::fs::write(legacy.join("mine.txt"), "keep").unwrap();
        assert!(OutputDir::prepare(&legacy, "study", false).is_err());
        write_out(&legacy, "run", &[("summary.json", "{\"new\":1}")]).unwrap();
        assert_eq!(
            std::fs::read_to_string(legacy.join("mine.txt")).unwrap(),
            "keep"
        );
        assert!(legacy.join(MARKER).is_file());
        // --force writes into a foreign directory and keeps every file in it.
        let g = OutputDir::prepare(&mine, "beat", true).unwrap();
        std::fs::write(g.path().join("beat.json"), "{}").unwrap();
        g.commit().unwrap();
        assert_eq!(
            std::fs::read_to_string(mine.join("data.csv")).unwrap(),
            "precious"
        );
        assert_eq!(
            std::fs::read_to_string(mine.join("beat.json")).unwrap(),
            "{}"
        );
        // A file at --out is never replaced by a directory.
        let file = d.join("file");
        std::fs::write(&file, "keep").unwrap();
        let e = OutputDir::prepare(&file, "beat", true)
            .unwrap_err()
            .to_string();
        assert!(e.contains("never replaces a file"), "{e}");
        assert_eq!(std::fs::read_to_string(&file).unwrap(), "keep");
        let _ = std::fs::remove_dir_all(&d);
    }

    /// Nested: user files inside spermsim's own folders survive a rerun; spermsim's old files
    /// and emptied folders go; a user folder where spermsim now writes a file is refused even
    /// with --force, and nothing is lost.
    #[test]
    fn keeps_user_files_at_every_depth() {
        let d = scratch("nested");
        let out = d.join("o");
        let mk = |files: &[(&str, &str)], force: bool| -> Result<()> {
            let g = OutputDir::prepare(&out, "beat", force)?;
            for (f, text) in files {
                let p = g.path().join(f);
                std::fs::create_dir_all(p.parent().unwrap()).unwrap();
                std::fs::write(p, text).unwrap();
            }
            g.commit()
        };
        mk(
            &[("a.json", "1"), ("figs/f1.png", "1"), ("old/o.csv", "1")],
            false,
        )
        .unwrap();
        std::fs::write(out.join("figs/mine.txt"), "mine").unwrap();
        std::fs::create_dir_all(out.join("sub/deeper")).unwrap();
        std::fs::write(out.join("sub/deeper/x.txt"), "x").unwrap();
        mk(&[("a.json", "2"), ("figs/f2.png", "2")], false).unwrap();
        let files = list_files(&out).unwrap();
        assert_eq!(
            files,
            vec![
                MARKER.to_string(),
                "a.json".into(),
                "figs/f2.png".into(),
                "figs/mine.txt".into(),
                "sub/deeper/x.txt".into()
            ]
        );
        assert!(
            !out.join("old").exists(),
            "spermsim's emptied folder removed"
        );
        // The marker lists only spermsim's files.
        assert_eq!(
            read_marker(&out).unwrap().files,
            vec!["a.json".to_string(), "figs/f2.png".into()]
        );
        // A user folder where spermsim would write a file: refused, with and without --force.
        for force in [false, true] {
            let e = mk(&[("sub", "file")], force).unwrap_err().to_string();
            assert!(e.contains("holds `sub` (a folder)"), "{e}");
            assert_eq!(
                std::fs::read_to_string(out.join("sub/deeper/x.txt")).unwrap(),
                "x"
            );
        }
        // A user file where spermsim would write one: refused, replaced only with --force.
        std::fs::write(out.join("b.json"), "user").unwrap();
        let e = mk(&[("b.json", "new")], false).unwrap_err().to_string();
        assert!(e.contains("did not write but now would"), "{e}");
        assert_eq!(std::fs::read_to_string(out.join("b.json")).unwrap(), "user");
        mk(&[("b.json", "new")], true).unwrap();
        assert_eq!(std::fs::read_to_string(out.join("b.json")).unwrap(), "new");
        assert_eq!(
            std::fs::read_to_string(out.join("figs/mine.txt")).unwrap(),
            "mine"
        );
        let left: Vec<String> = entry_names(&d).unwrap().into_iter().collect();
        assert_eq!(left, vec!["o".to_string()]);
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn dropped_guards_and_dead_processes_leave_nothing() {
        let d = scratch("stale");
        let out = d.join("o");
        {
            let g = OutputDir::prepare(&out, "beat", false).unwrap();
            std::fs::write(g.path().join("x"), "1").unwrap();
        }
        assert_eq!(entry_names(&d).unwrap().len(), 0);
        // A staging directory of a pid that does not run is swept by the next prepare.
        let dead = d.join(format!(".o{STAGING}4000000000"));
        std::fs::create_dir(&dead).unwrap();
        let g = OutputDir::prepare(&out, "beat", false).unwrap();
        assert!(!dead.exists());
        drop(g);
        // A half-done swap (previous output renamed aside, no result) is undone.
        write_out(&out, "beat", &[("beat.json", "1")]).unwrap();
        let aside = d.join(format!(".o{OLD}4000000000"));
        std::fs::rename(&out, &aside).unwrap();
        sweep_stale(&d);
        assert_eq!(std::fs::read_to_string(out.join("beat.json")).unwrap(), "1");
        assert!(!aside.exists());
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn files_refuse_foreign_and_special_targets() {
        let d = scratch("file");
        let f = d.join("cell.stl");
        std::fs::write(&f, "not a mesh").unwrap();
        let e = OutputFile::prepare(&f, false).unwrap_err().to_string();
        assert!(e.contains("was not written by spermsim"), "{e}");
        OutputFile::prepare(&f, true)
            .unwrap()
            .write(|w| Ok(w.write_all(b"solid spermsim")?))
            .unwrap();
        // Now it is spermsim's and is replaced without --force.
        OutputFile::prepare(&f, false)
            .unwrap()
            .write(|w| Ok(w.write_all(b"solid spermsim 2")?))
            .unwrap();
        #[cfg(unix)]
        {
            let link = d.join("link.stl");
            std::os::unix::fs::symlink(&f, &link).unwrap();
            let e = OutputFile::prepare(&link, true).unwrap_err().to_string();
            assert!(e.contains("is a symbolic link"), "{e}");
            let e = OutputFile::prepare(Path::new("/dev/null"), true)
                .unwrap_err()
                .to_string();
            assert!(e.contains("is a device"), "{e}");
        }
        assert!(OutputFile::prepare(&d, true).is_err(), "a directory");
        let _ = std::fs::remove_dir_all(&d);
    }
}
