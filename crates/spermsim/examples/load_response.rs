//! Load response of the active flagellum (`scenario::load_response`): for the 15 presets and
//! viscosity ×1, ×2, ×5, ×10 of saline, the emergent beat frequency, amplitudes, wavelength and
//! swimming speed, as a Markdown table, with the wall time.
//!
//! `cargo run --release --example load_response [-- prescribed | local]` — default: the
//! calibrated curvature control (sliding force); `prescribed`: the travelling switch at 15 Hz
//! (frequency imposed); `local`: the local-moment curvature control of the first calibration.

use spermsim::mechanics::{DEFAULT_LOCAL_CURVATURE_CONTROL, DEFAULT_TRAVELLING};
use spermsim::morphology::presets;
use spermsim::scenario::{load_response, markdown_table, LoadResponseOptions};
use std::time::Instant;

fn main() -> spermsim::Result<()> {
    let mut opts = LoadResponseOptions::default();
    match std::env::args().nth(1).as_deref() {
        Some("prescribed") => opts.dynein = DEFAULT_TRAVELLING,
        Some("local") => opts.dynein = DEFAULT_LOCAL_CURVATURE_CONTROL,
        _ => {}
    }
    let cells: Vec<_> = presets()
        .into_iter()
        .map(|p| (format!("{} {}", p.id, p.slug), p.cell))
        .collect();
    let clock = Instant::now();
    let rows = load_response(&cells, &[1.0, 2.0, 5.0, 10.0], &opts)?;
    let wall = clock.elapsed().as_secs_f64();
    print!("{}", markdown_table(&rows));
    println!(
        "\n{} runs in {wall:.1} s wall ({} rayon threads)",
        rows.len(),
        rayon::current_num_threads()
    );
    Ok(())
}
