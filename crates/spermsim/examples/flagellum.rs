//! Preset A as an active elastic flagellum: prints the sperm number, base and tip positions,
//! the beat frequency (from the mid-flagellum curvature) and the stepper's statistics.
//!
//! `cargo run --release --example flagellum -- [seconds] [travelling|curvature|sliding]
//! [viscosity_pa_s] [moment_n_m] [threshold_per_m] [time_constant_s]`; `curvature` is the
//! local-moment law with the given parameters, `sliding` the default curvature control
//! (`DEFAULT_SLIDING_CONTROL`, the moment arguments ignored); `BASE=clamped` clamps the head.

use spermsim::mechanics::{
    Base, Dynein, RodConfig, Simulation, StepOptions, DEFAULT_SLIDING_CONTROL,
};
use std::time::Instant;

fn main() -> spermsim::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let arg = |i: usize, default: f64| -> f64 {
        args.get(i).and_then(|s| s.parse().ok()).unwrap_or(default)
    };
    let secs = arg(1, 1.0);
    let law = args.get(2).map(String::as_str).unwrap_or("travelling");
    let control = law == "curvature";
    let mu = arg(3, 1.02e-3);
    let m0 = arg(4, 1.5e-16);
    let cell = spermsim::morphology::preset("A").unwrap().cell;
    let n = 100;
    let mut cfg = RodConfig::default_travelling(&cell, n, mu)?;
    if control {
        cfg.dynein = Dynein::CurvatureControl {
            moment_n_m: m0,
            threshold_per_m: arg(5, 4e4),
            time_constant_s: arg(6, 5e-4),
            steepness: 4.0,
        };
    } else if law == "sliding" {
        cfg.dynein = DEFAULT_SLIDING_CONTROL;
    } else if let Dynein::Travelling { moment_n_m, .. } = &mut cfg.dynein {
        *moment_n_m = m0;
    }
    if std::env::var("BASE").as_deref() == Ok("clamped") {
        cfg.base = Base::clamped();
    }
    println!("Sp(15 Hz) = {:.2}", cfg.filament.sperm_number(15.0));
    let angles: Vec<f64> = (0..n)
        .map(|k| 0.05 * (k as f64 / n as f64 * 6.0).sin())
        .collect();
    let act: Vec<f64> = (0..n).map(|k| if k < n / 2 { 0.9 } else { 0.1 }).collect();
    let mut sim = Simulation::new(&cfg, &angles, Some(&act), StepOptions::default())?;
    let clock = Instant::now();
    let dt = 1e-3;
    let mut t = 0.0;
    let mut prev_k = 0.0;
    let mut crossings = Vec::new();
    let mut samples = 0usize;
    while t < secs {
        t += dt;
        sim.advance_to(t)?;
        let st = sim.state_at(t);
        let k = st.curvature_per_m[n / 2];
        if prev_k < 0.0 && k >= 0.0 {
            crossings.push(t);
        }
        prev_k = k;
        samples += 1;
        if samples % ((secs / dt / 10.0) as usize).max(1) == 0 {
            let (b, tip) = (st.nodes_m[0], st.nodes_m[n]);
            println!(
                "t = {t:.3} s  base = ({:.2}, {:.2}) µm  tip − base = ({:.2}, {:.2}) µm",
                b[0] * 1e6,
                b[1] * 1e6,
                (tip[0] - b[0]) * 1e6,
                (tip[1] - b[1]) * 1e6
            );
        }
    }
    let nc = crossings.len();
    if nc > 3 {
        let f = (nc - 2) as f64 / (crossings[nc - 1] - crossings[1]);
        println!("frequency ≈ {f:.3} Hz");
    }
    println!(
        "wall {:.3} s for {secs} s simulated; {:?}",
        clock.elapsed().as_secs_f64(),
        sim.stats()
    );
    Ok(())
}
