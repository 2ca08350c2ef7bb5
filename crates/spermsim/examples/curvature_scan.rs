//! Calibration scan of the curvature-controlled dynein for preset A, free swimming in saline:
//! for each (m₀, κ_c, τ_a, β) the emergent frequency, head-frame amplitude (max over nodes and
//! at the tip), swimming-frame tip amplitude, wavelength, wave direction and speed.
//!
//! `cargo run --release --example curvature_scan -- m0,m0,… kc,kc,… tau,tau,… beta,beta,… [viscosity factor]`
//! (`PRESET=M` scans another preset, `SEGMENTS=200` another N; `FEEDBACK=sliding` scans [`Dynein::SlidingControl`], m0 then being f₀ in N m/m).

use rayon::prelude::*;
use spermsim::mechanics::{limit_cycle, CycleOptions, Dynein, HeadDrag, RodConfig};
use spermsim::units::SALINE_VISCOSITY_PA_S;

fn list(a: Option<&String>, d: f64) -> Vec<f64> {
    a.map(|s| s.split(',').map(|x| x.parse().unwrap()).collect())
        .unwrap_or(vec![d])
}

fn main() -> spermsim::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let m0s = list(args.get(1), 3e-16);
    let kcs = list(args.get(2), 4e4);
    let taus = list(args.get(3), 5e-4);
    let betas = list(args.get(4), 4.0);
    let factor = args.get(5).and_then(|s| s.parse().ok()).unwrap_or(1.0);
    // FEEDBACK=sliding: Dynein::SlidingControl (m0 is then f₀, N m/m); default the local one.
    let sliding = std::env::var("FEEDBACK").as_deref() == Ok("sliding");
    let mu = SALINE_VISCOSITY_PA_S * factor;
    // PRESET=M: scan another preset (default A).
    let id = std::env::var("PRESET").unwrap_or("A".into());
    let cell = spermsim::morphology::preset(&id).unwrap().cell;
    let head = HeadDrag::from_head_surface(&cell, mu)?;
    // SEGMENTS=200: another rod resolution (default N = 100).
    let n: usize = std::env::var("SEGMENTS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(100);
    let mut jobs = Vec::new();
    for &m0 in &m0s {
        for &kc in &kcs {
            for &tau in &taus {
                for &beta in &betas {
                    jobs.push((m0, kc, tau, beta));
                }
            }
        }
    }
    let rows: Vec<String> = jobs
        .par_iter()
        .map(|&(m0, kc, tau, beta)| {
            let dynein = if sliding {
                Dynein::SlidingControl {
                    moment_per_length_n: m0,
                    threshold_per_m: kc,
                    time_constant_s: tau,
                    steepness: beta,
                }
            } else {
                Dynein::CurvatureControl {
                    moment_n_m: m0,
                    threshold_per_m: kc,
                    time_constant_s: tau,
                    steepness: beta,
                }
            };
            let cfg = RodConfig::for_cell(&cell, n, mu, head, dynein).unwrap();
            let (angles, act) = spermsim::mechanics::config::initial_perturbation(n);
            let clock = std::time::Instant::now();
            match limit_cycle(&cfg, &angles, Some(&act), &CycleOptions::default()) {
                Ok(c) => format!(
                    "m0 {m0:.2e} kc {kc:.2e} tau {tau:.1e} beta {beta}: f {:.2} Hz amp {:.2} tip {:.2} swim-tip {:.2} µm λ {:.1} µm slope {:+.3e} speed {:.1} µm/s b2t {} spread {:.1e} rot {:.2e} [{:.1} s] {:?}",
                    c.frequency_hz(), c.amplitude_m * 1e6, c.tip_amplitude_m * 1e6, c.swimming_tip_amplitude_m * 1e6,
                    c.wavelength_m * 1e6, c.phase_slope_rad_per_m, c.speed_m_s * 1e6, c.travels_base_to_tip(), c.period_spread, c.rotation_per_period_rad,
                    clock.elapsed().as_secs_f64(), c.warnings
                ),
                Err(e) => format!("m0 {m0:.2e} kc {kc:.2e} tau {tau:.1e} beta {beta}: {e}"),
            }
        })
        .collect();
    for r in rows {
        println!("{r}");
    }
    Ok(())
}
