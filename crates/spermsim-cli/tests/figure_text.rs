//! Every title, caption, label and legend entry of the study's figures and videos lies on its
//! canvas: nothing is cut off at an edge. (One test in its own binary: the text recorder is
//! global.)

use spermsim::study::{run_study, DirectScope, SensitivityScope, StudyConfig};
use spermsim_cli::commands::study::figures::{write_figures, write_videos};
use spermsim_cli::plot::record_texts;

#[test]
fn no_text_is_wider_than_its_canvas() {
    // A small study with everything that has a figure: population, direct check, sensitivity.
    let mut cfg = StudyConfig::default();
    cfg.cells
        .retain(|(id, _)| ["A", "B", "H", "N"].contains(&id.as_str()));
    cfg.run.duration_s = 1.0;
    cfg.prediction_s = 20.0;
    cfg.population = 6;
    cfg.direct = DirectScope::All;
    cfg.direct_horizon_s = Some(2.0);
    cfg.direct_options.steps_per_period = 16;
    cfg.sensitivity.scope = SensitivityScope::Cheap;
    cfg.sensitivity.seeds = 2;
    let study = run_study(&cfg, &|_| {}).unwrap();
    let dir = std::env::temp_dir().join(format!("spermsim-figure-text-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let (r, texts) = record_texts(|| {
        let figs = write_figures(&dir, &study, &cfg, &|| {})?;
        let videos = write_videos(&dir, &study, &|| {})?;
        anyhow::Ok((figs, videos))
    });
    let (figs, videos) = r.unwrap();
    assert!(figs.len() >= 10, "{figs:?}");
    assert!(videos.len() >= 2, "{videos:?}");
    // Titles, captions and legends were laid out (the recorder saw them) …
    assert!(texts.len() > 500, "{} texts recorded", texts.len());
    for needle in [
        "Fig. 6: head paths",
        "Fig. 12: which conclusions survive",
        "Fig. 10: progress along the normal axis",
    ] {
        assert!(
            texts.iter().any(|t| t.text.starts_with(needle)),
            "no text starting with {needle:?}"
        );
    }
    // … and every one of them lies on its canvas.
    let off: Vec<String> = texts
        .iter()
        .filter(|t| !t.fits())
        .map(|t| format!("{:?} at {:?} on {:?}", t.text, t.bounds, t.canvas))
        .collect();
    assert!(
        off.is_empty(),
        "{} texts off the canvas:\n{}",
        off.len(),
        off.join("\n")
    );
    let _ = std::fs::remove_dir_all(&dir);
}
