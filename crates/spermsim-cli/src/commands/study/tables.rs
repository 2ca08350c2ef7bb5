//! Tables of the study: `table1.md` / `table1.csv` (the paper's Table 1 analog), `models.csv`
//! (every outcome measure per model), and the paths behind the figures (`paths_17s.csv`,
//! `prediction_15min.csv`, `population.csv`) so every plotted number can be checked.

use crate::export::write_atomically;
use anyhow::Result;
use spermsim::study::{Category, StudyResult, Table1Row};
use std::path::Path;

/// The columns of `table1.csv`, in order: the ten of the Table 1 contract, then the rank range
/// the population resolves (`rank_best` = `rank_worst` when the rank is resolved).
pub const TABLE1_COLUMNS: [&str; 12] = [
    "id",
    "name",
    "category",
    "velocity_um_s",
    "velocity_class",
    "linearity_deg",
    "linearity_class",
    "lateral_momentum_kg_m_s",
    "lateral_momentum_rel",
    "rank",
    "rank_best",
    "rank_worst",
];

/// The paper's Table 1 per model id: velocity (µm/s) and class, linearity (° or circular),
/// lateral momentum (the paper's "g × µm/s") and class. Asymmetrical 1 is read as the
/// narrow-side head (H) and Asymmetrical 2 as the flat-side head (G), from §6.5's text
/// ("asymmetrical (narrow-side) … low chances", "asymmetrical (flat side) … faster").
pub fn paper_table1(id: &str) -> Option<(f64, &'static str, Option<f64>, f64, &'static str)> {
    Some(match id {
        "B" => (19.0, "low", Some(2.0), 81.0, "medium"),
        "C" => (26.0, "low", Some(2.2), 48.0, "medium"),
        "F" => (25.0, "low", Some(3.2), 95.0, "medium"),
        "O" => (19.0, "low", Some(4.5), 155.0, "medium"),
        "N" => (20.0, "low", Some(7.0), 124.0, "medium"),
        "M" => (23.0, "low", Some(10.0), 55.0, "medium"),
        "L" => (26.0, "low", Some(14.0), 155.0, "medium"),
        "A" => (31.0, "-", Some(0.0), 36.0, "minimum"),
        "H" => (32.0, "medium", None, 162.0, "high"),
        "J" => (32.0, "medium", None, 224.0, "high"),
        "K" => (33.0, "medium", None, 336.0, "high"),
        "G" => (40.0, "high", None, 539.0, "high"),
        "I" => (46.0, "high", None, 772.0, "high"),
        "D" => (36.0, "high", None, 424.0, "high"),
        "E" => (54.0, "high", None, 994.0, "high"),
        _ => return None,
    })
}

fn csv_field(s: &str) -> String {
    if s.contains(',') || s.contains('"') {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The rows of `table1.csv` (without the header).
pub fn table1_csv_rows(rows: &[Table1Row]) -> Vec<String> {
    rows.iter()
        .map(|r| {
            [
                r.id.clone(),
                csv_field(&r.name),
                r.category.label().replace(' ', "_").replace('&', "and"),
                format!("{:.3}", r.velocity_um_s),
                r.velocity_class.as_str().to_string(),
                r.linearity_deg
                    .map(|d| format!("{d:.3}"))
                    .unwrap_or_default(),
                r.linearity_class.as_str().to_string(),
                format!("{:.6e}", r.lateral_momentum_kg_m_s),
                format!("{:.4}", r.lateral_momentum_rel),
                r.rank.to_string(),
                r.rank_range[0].to_string(),
                r.rank_range[1].to_string(),
            ]
            .join(",")
        })
        .collect()
}

fn fmt_time(t: Option<f64>) -> String {
    t.map(|t| format!("{t:.0} s")).unwrap_or_else(|| "—".into())
}

/// Write `table1.md` and `table1.csv`.
pub fn write_table1(dir: &Path, study: &StudyResult) -> Result<()> {
    write_atomically(&dir.join("table1.csv"), |w| {
        writeln!(w, "{}", TABLE1_COLUMNS.join(","))?;
        for line in table1_csv_rows(&study.table1) {
            writeln!(w, "{line}")?;
        }
        Ok(())
    })?;
    let md = table1_markdown(study);
    write_atomically(&dir.join("table1.md"), |w| {
        w.write_all(md.as_bytes())?;
        Ok(())
    })
}

/// pg·µm/s per kg·m/s: momenta are shown to a biologist in picogram micrometres per second
/// (the paper's "g × µm/s" read as picograms), 1 pg·µm/s = 1e-21 kg·m/s.
pub const PG_UM_S_PER_KG_M_S: f64 = 1e21;

/// The Table 1 analog as markdown, grouped by the paper's categories.
pub fn table1_markdown(study: &StudyResult) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let normal = &study.table1[study.normal];
    let _ = writeln!(
        s,
        "| Category | Model | Velocity (µm/s) | Linearity (° from normal) | Lateral momentum (pg·µm/s) | × normal | Dissipated power (fW) | Lighthill efficiency | Reach: first passage at any time (95 % CI) | Median time | Rank (tied range) | Paper: velocity (µm/s) · linearity · lateral momentum (pg·µm/s) |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|---|");
    for cat in Category::TABLE_ORDER {
        for r in study.table1.iter().filter(|r| r.category == cat) {
            let lin = match r.linearity_deg {
                Some(d) => format!("linear ({d:.1}°)"),
                None => "circular".to_string(),
            };
            let paper = paper_table1(&r.id)
                .map(|(v, vc, l, p, pc)| {
                    format!(
                        "{v:.0} ({vc}) · {} · {p:.0} ({pc})",
                        l.map(|d| format!("linear ({d}°)"))
                            .unwrap_or_else(|| "circular".into())
                    )
                })
                .unwrap_or_else(|| "—".into());
            let vclass = if r.id == normal.id {
                "reference".to_string()
            } else {
                r.velocity_class.as_str().to_string()
            };
            let pclass = if r.id == normal.id {
                "reference".to_string()
            } else {
                r.lateral_momentum_class.as_str().to_string()
            };
            let _ = writeln!(
                s,
                "| {} | {} {} | {:.1} ({}) | {} | {:.2} ({}) | {:.2} | {:.1} | {:.4} | {:.0} % ({:.0}–{:.0}) | {} | {} | {} |",
                cat.label(),
                r.id,
                r.name,
                r.velocity_um_s,
                vclass,
                lin,
                r.lateral_momentum_kg_m_s * PG_UM_S_PER_KG_M_S,
                pclass,
                r.lateral_momentum_rel,
                r.dissipated_power_w * 1e15,
                r.lighthill_efficiency,
                100.0 * r.reach.fraction,
                100.0 * r.reach.fraction_ci95[0],
                100.0 * r.reach.fraction_ci95[1],
                fmt_time(r.reach.median_time_s),
                r.rank_label(),
                paper
            );
        }
    }
    s
}

/// Write `models.csv`, `paths_17s.csv`, `prediction_15min.csv` and (with a population)
/// `population.csv`.
pub fn write_csvs(dir: &Path, study: &StudyResult) -> Result<()> {
    write_atomically(&dir.join("models.csv"), |w| {
        writeln!(
            w,
            "id,name,mass_kg,linear_velocity_um_s,distance_um,max_amplitude_um,max_amplitude_swimming_frame_um,side_to_side_um,beat_frequency_hz,head_rotation_frequency_hz,flagellar_wavelength_um,wavelength_v_over_head_rotation_um,v_over_beat_frequency_um,paper_angular_velocity_v_over_r_rad_s,momentum_forward_kg_m_s,momentum_lateral_kg_m_s,dissipated_power_w,lighthill_efficiency,vcl_um_s,vsl_um_s,vap_um_s,lin,alh_mean_um,bcf_hz,helix_radius_um,helix_pitch_per_turn_um,progression_speed_um_s,rotation_rate_rad_s"
        )?;
        for m in &study.models {
            let s = &m.measures;
            let casa = m
                .casa
                .measured()
                .map(|c| {
                    format!(
                        "{:.3},{:.3},{:.3},{:.4},{:.4},{:.3}",
                        c.vcl_um_s, c.vsl_um_s, c.vap_um_s, c.lin, c.alh_mean_um, c.bcf_hz
                    )
                })
                .unwrap_or_else(|| ",,,,,".into());
            let h = &m.helix;
            writeln!(
                w,
                "{},{},{:.6e},{:.4},{:.3},{:.4},{:.4},{:.4},{:.4},{:.4},{:.3},{:.4},{:.4},{:.4},{:.6e},{:.6e},{:.6e},{:.6e},{},{:.4},{:.4},{:.4},{:.5}",
                m.id,
                csv_field(&m.name),
                s.mass_kg,
                s.linear_velocity_um_s,
                s.distance_um,
                s.max_amplitude_um,
                s.max_amplitude_swimming_frame_um,
                s.side_to_side_um,
                s.beat_frequency_hz,
                s.head_rotation_frequency_hz,
                s.flagellar_wavelength_um,
                // The paper's λ = v/f with the paper's f, the head's rotation rate (§6.1), and
                // v over the body-frame beat frequency (a distance per beat).
                s.linear_velocity_um_s / s.head_rotation_frequency_hz,
                s.linear_velocity_um_s / s.beat_frequency_hz,
                s.paper_angular_velocity_v_over_r_rad_s,
                s.momentum_forward_kg_m_s,
                s.momentum_lateral_kg_m_s,
                s.dissipated_power_w,
                s.lighthill_efficiency,
                casa,
                h.radius_um,
                h.pitch_per_turn_um,
                h.progression_speed_um_s,
                h.rotation_rate_rad_s
            )?;
        }
        Ok(())
    })?;
    write_atomically(&dir.join("paths_17s.csv"), |w| {
        writeln!(w, "id,t_s,x_um,y_um,z_um")?;
        for m in &study.models {
            let tr = &m.trajectory;
            // 200 samples per second: 10 per beat period at 20 Hz.
            let stride = ((0.005 / tr.step_s).round() as usize).max(1);
            for k in (0..tr.poses.len()).step_by(stride) {
                let p = tr.poses[k].position * 1e6;
                writeln!(
                    w,
                    "{},{:.5},{:.4},{:.4},{:.4}",
                    m.id, tr.t[k], p.x, p.y, p.z
                )?;
            }
        }
        Ok(())
    })?;
    write_atomically(&dir.join("prediction_15min.csv"), |w| {
        writeln!(
            w,
            "id,t_s,screw_x_um,screw_y_um,screw_z_um,poly_x_um,poly_y_um,poly_z_um,direct_x_um,direct_y_um,direct_z_um"
        )?;
        for m in &study.models {
            let p = &m.prediction;
            for (k, t) in p.t_s.iter().enumerate() {
                let s = p.screw_m[k];
                let q = p.poly_m[k];
                let d = m
                    .direct
                    .as_ref()
                    .and_then(|d| {
                        d.t_s
                            .iter()
                            .position(|td| (td - t).abs() < 1e-9 * t.max(1.0))
                            .map(|i| d.direct_m[i])
                    })
                    .map(|d| format!("{:.4},{:.4},{:.4}", d[0] * 1e6, d[1] * 1e6, d[2] * 1e6))
                    .unwrap_or_else(|| ",,".into());
                writeln!(
                    w,
                    "{},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{}",
                    m.id,
                    t,
                    s[0] * 1e6,
                    s[1] * 1e6,
                    s[2] * 1e6,
                    q[0] * 1e6,
                    q[1] * 1e6,
                    q[2] * 1e6,
                    d
                )?;
            }
        }
        Ok(())
    })?;
    if study.models.iter().any(|m| m.population.is_some()) {
        write_atomically(&dir.join("population.csv"), |w| {
            writeln!(
                w,
                "id,cell,amplitude_factor,asymmetry_offset,progress_um,first_passage_s,end_x_um,end_y_um,end_z_um"
            )?;
            for m in &study.models {
                let Some(pop) = &m.population else { continue };
                for (i, c) in pop.paths.iter().enumerate() {
                    let e = c.positions_m.last().copied().unwrap_or([0.0; 3]);
                    writeln!(
                        w,
                        "{},{},{:.5},{:.5},{:.3},{},{:.3},{:.3},{:.3}",
                        m.id,
                        c.index,
                        c.amplitude_factor,
                        c.asymmetry_offset,
                        pop.progress_m[i] * 1e6,
                        pop.first_passage_s[i]
                            .map(|t| format!("{t:.2}"))
                            .unwrap_or_default(),
                        e[0] * 1e6,
                        e[1] * 1e6,
                        e[2] * 1e6
                    )?;
                }
            }
            Ok(())
        })?;
    }
    Ok(())
}
