//! `viewer.html`: a run or a study as an interactive 3D page — one self-contained file that
//! opens from disk with no server and no network.
//!
//! **Why a page.** A swimming cell is read in 3D: the roll of the head, the plane of the beat,
//! the path's helix. ParaView shows it but has to be installed and taught; a browser is on
//! every machine. The page carries three.js r147 (MIT, `assets/three/`, the last release with
//! a classic-script build, so the page needs no module loader and opens from `file://`) and the
//! data, and draws the cell's head mesh posed along its trajectory, the flagellum as a tube of
//! the cell's radii, the head path, the walls; play, pause, scrub, real time or slowed, orbit,
//! zoom and pan.
//!
//! **What it holds, and why it stays small.** Each model carries its head mesh (the body-frame
//! surface at a low mesh resolution), the head's pose at [`ViewerOptions::poses_per_period`]
//! instants of every beat period (position and orientation, interpolated by the page), and —
//! for a periodic beat — one period of the body-frame flagellum at
//! [`ViewerOptions::phases`] phases, which the page poses with the head: the beat in Stokes
//! flow is periodic in the body frame, so this is the run's own flagellum at every instant,
//! not a resampling. A run read back from its files (`spermsim view DIR`) has only the
//! lab-frame snapshots of `snapshots.csv`, drawn as they are at their own rate (the page says
//! so). Arrays are little-endian `f32` / `u32` in base64. A 17 s run is ≈ 1 MB of page
//! (three.js 0.6 MB of it), the 15-model study ≈ 3 MB.

use anyhow::{bail, Context, Result};
use base64::Engine;
use glam::{DQuat, DVec3};
use serde::Serialize;
use spermsim::geometry::{geodesic_sphere, CellGeometry, MeshOptions, PartKind, TriMesh};
use spermsim::scenario::{HeadBody, Scenario};
use spermsim::swim::Pose;
use std::path::Path;

const TEMPLATE: &str = include_str!("../../assets/viewer.html");
const THREE: &str = include_str!("../../assets/three/three.min.js");
const ORBIT: &str = include_str!("../../assets/three/OrbitControls.js");

/// Sampling of the page's data.
#[derive(Debug, Clone, Copy)]
pub struct ViewerOptions {
    /// Head poses per beat period (the page interpolates between them).
    pub poses_per_period: usize,
    /// Phases of the one body-frame period of the flagellum.
    pub phases: usize,
    /// Largest number of head poses per model (longer runs are sampled more coarsely).
    pub max_poses: usize,
    /// Points of the drawn head path per model.
    pub path_points: usize,
    /// Head mesh resolution (geodesic frequency; 6 gives 362 vertices).
    pub head_resolution: usize,
    /// Every this many flagellum nodes is drawn (the first and last always).
    pub node_stride: usize,
}

impl Default for ViewerOptions {
    fn default() -> Self {
        ViewerOptions {
            poses_per_period: 12,
            phases: 32,
            max_poses: 6000,
            path_points: 4000,
            head_resolution: 6,
            node_stride: 2,
        }
    }
}

/// One model on the page.
#[derive(Debug, Clone, Serialize)]
pub struct ViewerModel {
    /// Short id (a preset's letter, or the cell's name).
    pub id: String,
    /// Name shown in the list.
    pub name: String,
    head: Option<HeadMesh>,
    nodes: usize,
    radii: String,
    t: String,
    pos: String,
    quat: String,
    /// Beat period (s) when the flagellum is given over one body-frame period.
    period_s: Option<f64>,
    phases: usize,
    tail: String,
    path: String,
    /// Labelled values shown in the panel (value with its unit).
    pub measures: Vec<(String, String)>,
}

#[derive(Debug, Clone, Serialize)]
struct HeadMesh {
    v: String,
    i: String,
}

/// A page: its title, note, models and walls.
#[derive(Debug, Clone, Serialize)]
pub struct ViewerScene {
    /// Title of the page and panel.
    pub title: String,
    /// A line under the measures (how the frames were sampled, what is shown).
    pub note: String,
    /// Heights of the walls (µm, lab z).
    pub walls_z_um: Vec<f64>,
    /// Distance between the rows of a study's models (µm).
    pub spacing_um: f64,
    /// The models.
    pub models: Vec<ViewerModel>,
}

fn b64_f32(v: impl IntoIterator<Item = f64>) -> String {
    let mut bytes = Vec::new();
    for x in v {
        bytes.extend_from_slice(&(x as f32).to_le_bytes());
    }
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

fn b64_u32(v: impl IntoIterator<Item = u32>) -> String {
    let mut bytes = Vec::new();
    for x in v {
        bytes.extend_from_slice(&x.to_le_bytes());
    }
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

fn head_mesh(mesh: &TriMesh) -> HeadMesh {
    HeadMesh {
        v: b64_f32(mesh.vertices.iter().flat_map(|p| (*p * 1e6).to_array())),
        i: b64_u32(mesh.triangles.iter().flatten().copied()),
    }
}

/// The head surface of `body` for the cell (body frame, m): the cell's own head, an ellipsoid
/// standing in for it, or none.
fn head_surface(
    cell: &spermsim::CellParams,
    body: HeadBody,
    resolution: usize,
) -> Result<Option<TriMesh>> {
    Ok(match body {
        HeadBody::Surface => {
            let opts = MeshOptions {
                resolution,
                axoneme: false,
            };
            let geom = CellGeometry::build(cell, None, &opts)?;
            geom.parts
                .into_iter()
                .find(|p| p.kind == PartKind::Head)
                .map(|p| p.mesh)
        }
        HeadBody::Ellipsoid { axes, centre } => {
            let mut m = geodesic_sphere(resolution);
            m.map_vertices(|u| centre + u * axes);
            Some(m)
        }
        HeadBody::None => None,
    })
}

/// Indices of the drawn flagellum nodes: every `stride`-th, the last always.
fn node_indices(n: usize, stride: usize) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..n).step_by(stride.max(1)).collect();
    if n > 0 && idx.last() != Some(&(n - 1)) {
        idx.push(n - 1);
    }
    idx
}

/// Indices of the uniformly spaced samples `t` every `stride` samples, the stride the nearest
/// to `dt` and large enough for at most `max` samples: the page interpolates on a uniform grid.
fn sample_indices(t: &[f64], dt: f64, max: usize) -> Vec<usize> {
    let n = t.len();
    if n < 2 {
        return (0..n).collect();
    }
    let h = t[1] - t[0];
    let stride = ((dt / h).round() as usize)
        .max(n.div_ceil(max.max(2)))
        .max(1);
    (0..n).step_by(stride).collect()
}

fn poses_b64(t: &[f64], poses: &[Pose], idx: &[usize]) -> (String, String, String) {
    (
        b64_f32(idx.iter().map(|&k| t[k])),
        b64_f32(
            idx.iter()
                .flat_map(|&k| (poses[k].position * 1e6).to_array()),
        ),
        b64_f32(idx.iter().flat_map(|&k| {
            let q = poses[k].orientation;
            [q.x, q.y, q.z, q.w]
        })),
    )
}

fn path_b64(poses: &[Pose], points: usize) -> String {
    let stride = (poses.len() / points.max(1)).max(1);
    let mut pts: Vec<DVec3> = poses.iter().step_by(stride).map(|p| p.position).collect();
    if let Some(last) = poses.last() {
        pts.push(last.position);
    }
    b64_f32(pts.iter().flat_map(|p| (*p * 1e6).to_array()))
}

impl ViewerModel {
    /// A model swum in memory: the scenario's head and flagellum radii, its beat over one
    /// body-frame period, the head's poses `poses` at times `t` (s, m).
    pub fn from_swim(
        id: &str,
        name: &str,
        scenario: &Scenario,
        t: &[f64],
        poses: &[Pose],
        measures: Vec<(String, String)>,
        opts: &ViewerOptions,
    ) -> Result<ViewerModel> {
        if t.len() != poses.len() || t.is_empty() {
            bail!("viewer: {} poses for {} times", poses.len(), t.len());
        }
        let head = head_surface(&scenario.cell, scenario.head_body, opts.head_resolution)?;
        let beat = scenario.beat.as_ref();
        let s = beat.arclengths();
        let nodes = node_indices(s.len(), opts.node_stride);
        let length = beat.length();
        let radii = b64_f32(
            nodes
                .iter()
                .map(|&i| scenario.radius_at(s[i], length) * 1e6),
        );
        let period = beat.period();
        let step = period.map_or(t[t.len() - 1] / opts.max_poses as f64, |p| {
            p / opts.poses_per_period as f64
        });
        let idx = sample_indices(t, step, opts.max_poses);
        let (tt, pos, quat) = poses_b64(t, poses, &idx);
        let mut st = beat.new_state();
        let (tail, phases) = match period {
            Some(p) => {
                let mut v = Vec::with_capacity(opts.phases * nodes.len() * 3);
                for k in 0..opts.phases {
                    beat.evaluate(p * k as f64 / opts.phases as f64, &mut st);
                    for &i in &nodes {
                        v.extend(((st.r[i] + scenario.offset) * 1e6).to_array());
                    }
                }
                (b64_f32(v), opts.phases)
            }
            None => {
                // A beat without a period is drawn lab frame at the sampled poses.
                let mut v = Vec::with_capacity(idx.len() * nodes.len() * 3);
                for &k in &idx {
                    beat.evaluate(t[k], &mut st);
                    for &i in &nodes {
                        v.extend((poses[k].apply(st.r[i] + scenario.offset) * 1e6).to_array());
                    }
                }
                (b64_f32(v), 0)
            }
        };
        Ok(ViewerModel {
            id: id.into(),
            name: name.into(),
            head: head.as_ref().map(head_mesh),
            nodes: nodes.len(),
            radii,
            t: tt,
            pos,
            quat,
            period_s: period,
            phases,
            tail,
            path: path_b64(poses, opts.path_points),
            measures,
        })
    }

    /// A model read back from a run's files: the head's poses (`trajectory.csv`), the lab-frame
    /// flagellum at the snapshot times (`snapshots.csv`, `snap_t` × nodes), the head body of the
    /// run's cell and the radii at the snapshot nodes (m).
    #[allow(clippy::too_many_arguments)]
    pub fn from_files(
        id: &str,
        name: &str,
        head: Option<&TriMesh>,
        t: &[f64],
        poses: &[Pose],
        snap_t: &[f64],
        snapshots: &[Vec<DVec3>],
        radii_m: &[f64],
        measures: Vec<(String, String)>,
        opts: &ViewerOptions,
    ) -> Result<ViewerModel> {
        if snapshots.is_empty() || snap_t.len() != snapshots.len() {
            bail!("viewer: no flagellum snapshots");
        }
        let n = snapshots[0].len();
        if snapshots.iter().any(|s| s.len() != n) || radii_m.len() != n || n < 2 {
            bail!("viewer: every snapshot needs the same ≥ 2 nodes");
        }
        // Head poses at the snapshot times (nearest trajectory sample), so both share frames.
        let idx: Vec<usize> = snap_t
            .iter()
            .map(|&ts| match t.binary_search_by(|x| x.total_cmp(&ts)) {
                Ok(k) => k,
                Err(0) => 0,
                Err(k) if k >= t.len() => t.len() - 1,
                Err(k) => {
                    if ts - t[k - 1] <= t[k] - ts {
                        k - 1
                    } else {
                        k
                    }
                }
            })
            .collect();
        let nodes = node_indices(n, opts.node_stride);
        let pos = b64_f32(
            idx.iter()
                .flat_map(|&k| (poses[k].position * 1e6).to_array()),
        );
        let quat = b64_f32(idx.iter().flat_map(|&k| {
            let q: DQuat = poses[k].orientation;
            [q.x, q.y, q.z, q.w]
        }));
        let tail = b64_f32(
            snapshots
                .iter()
                .flat_map(|s| nodes.iter().flat_map(move |&i| (s[i] * 1e6).to_array())),
        );
        Ok(ViewerModel {
            id: id.into(),
            name: name.into(),
            head: head.map(head_mesh),
            nodes: nodes.len(),
            radii: b64_f32(nodes.iter().map(|&i| radii_m[i] * 1e6)),
            t: b64_f32(snap_t.iter().copied()),
            pos,
            quat,
            period_s: None,
            phases: 0,
            tail,
            path: path_b64(poses, opts.path_points),
            measures,
        })
    }
}

/// The head surface of a run's cell, as `[head]` of its resolved config describes it (the
/// scenario's own rule, [`spermsim::scenario::head_body`]).
pub fn head_of(
    cell: &spermsim::CellParams,
    head: &spermsim::scenario::HeadSection,
    opts: &ViewerOptions,
) -> Result<Option<TriMesh>> {
    let body = spermsim::scenario::head_body(cell, head)?;
    head_surface(cell, body, opts.head_resolution)
}

/// The panel's measures of a swim: its speed and beat (in unbounded fluid; near walls there
/// are none), and the CASA of its projected path.
pub fn swim_measures(
    m: Option<&spermsim::swim::SwimMeasures>,
    casa: Option<&spermsim::analysis::casa::CasaMeasures>,
) -> Vec<(String, String)> {
    let mut out = Vec::new();
    if let Some(m) = m {
        out.push((
            "progression speed".to_string(),
            format!("{:.1} µm/s", m.linear_velocity_um_s),
        ));
        out.push((
            "beat frequency".to_string(),
            format!("{:.1} Hz", m.beat_frequency_hz),
        ));
        out.push((
            "head roll".to_string(),
            format!("{:.2} Hz", m.head_rotation_frequency_hz),
        ));
    }
    if let Some(c) = casa {
        for (k, v) in [
            ("VCL", format!("{:.1} µm/s", c.vcl_um_s)),
            ("VSL", format!("{:.1} µm/s", c.vsl_um_s)),
            ("VAP", format!("{:.1} µm/s", c.vap_um_s)),
            ("LIN", format!("{:.2}", c.lin)),
            ("ALH", format!("{:.2} µm", c.alh_mean_um)),
            ("BCF", format!("{:.1} Hz", c.bcf_hz)),
        ] {
            out.push((k.to_string(), v));
        }
    }
    out
}

/// Rows between a study's models (µm): a tail length and a half apart.
pub const STUDY_SPACING_UM: f64 = 80.0;

/// The page of a study: its models side by side, each from its own start, chosen from a list.
pub fn study_scene(
    result: &spermsim::study::StudyResult,
    opts: &ViewerOptions,
) -> Result<ViewerScene> {
    let models = result
        .models
        .iter()
        .map(|m| {
            ViewerModel::from_swim(
                &m.id,
                &m.name,
                &m.model,
                &m.trajectory.t,
                &m.trajectory.poses,
                swim_measures(Some(&m.measures), m.casa.measured()),
                opts,
            )
        })
        .collect::<Result<Vec<_>>>()?;
    let duration = result
        .models
        .first()
        .and_then(|m| m.trajectory.t.last().copied())
        .unwrap_or(0.0);
    Ok(ViewerScene {
        title: format!(
            "The study's {} models: {:.1} s of free swimming",
            models.len(),
            duration
        ),
        note: format!(
            "Each model from its own start, rows {STUDY_SPACING_UM:.0} µm apart; the flagellum \
             over one body-frame beat period posed by the head ({} poses per period).",
            opts.poses_per_period
        ),
        walls_z_um: Vec::new(),
        spacing_um: STUDY_SPACING_UM,
        models,
    })
}

/// The page's HTML for `scene`.
pub fn render(scene: &ViewerScene) -> Result<String> {
    // `</` cannot appear inside a script element; JSON allows `<\/` for it.
    let data = serde_json::to_string(scene)?.replace("</", "<\\/");
    let title = html_escape(&scene.title);
    Ok(TEMPLATE
        .replacen("{{VERSION}}", env!("CARGO_PKG_VERSION"), 1)
        .replacen("{{TITLE}}", &title, 1)
        .replacen("{{THREE}}", THREE, 1)
        .replacen("{{ORBIT}}", ORBIT, 1)
        .replacen("{{DATA}}", &data, 1))
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Write the page of `scene` to `path` (atomically).
pub fn write(path: &Path, scene: &ViewerScene) -> Result<()> {
    let html = render(scene)?;
    super::write_atomically(path, |w| {
        w.write_all(html.as_bytes())?;
        Ok(())
    })
    .with_context(|| format!("cannot write {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_are_uniform_and_respect_the_cap() {
        let t: Vec<f64> = (0..=1000).map(|k| k as f64 * 1e-3).collect();
        let idx = sample_indices(&t, 0.01, 10_000);
        assert_eq!(idx[0], 0);
        assert_eq!(*idx.last().unwrap(), 1000);
        assert_eq!(idx.len(), 101);
        assert!(idx.windows(2).all(|w| w[1] - w[0] == 10));
        // A cap on the count coarsens the spacing.
        let capped = sample_indices(&t, 0.001, 50);
        assert!(capped.len() <= 50, "{}", capped.len());
        assert_eq!(node_indices(101, 2).len(), 51);
        assert_eq!(*node_indices(100, 2).last().unwrap(), 99);
    }

    #[test]
    fn base64_round_trips_f32() {
        let s = b64_f32([1.5, -2.25, 1e-3]);
        let b = base64::engine::general_purpose::STANDARD.decode(s).unwrap();
        let v: Vec<f32> = b
            .chunks(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        assert_eq!(v, vec![1.5, -2.25, 1e-3_f32]);
    }

    #[test]
    fn script_end_tags_in_names_cannot_close_the_data() {
        let scene = ViewerScene {
            title: "a </script> <b>".into(),
            note: String::new(),
            walls_z_um: vec![],
            spacing_um: 0.0,
            models: vec![],
        };
        let html = render(&scene).unwrap();
        let data_start = html.find("id=\"data\">").unwrap();
        let data_end = data_start + html[data_start..].find("</script>").unwrap();
        assert!(html[data_start..data_end].contains("<\\/script>"));
        assert!(html.contains("<title>a &lt;/script&gt; &lt;b&gt;</title>"));
    }
}
