//! One problem → one solve: [`Scenario::simulate`] swims a built scenario with the integrator
//! its fluid calls for and returns the path, its measures and every warning about it.
//!
//! **Why here.** The choice of integrator is physics, not presentation: in unbounded Stokes
//! flow a periodic beat moves the body by the same rigid displacement every period, so one
//! period is integrated and composed ([`crate::swim::Swimmer::run`], free or clamped); near a
//! wall or in a channel the displacement depends on the cell's height and attitude, so the free
//! swimmer is integrated by the error-controlled Dormand–Prince driver
//! ([`crate::swim::bounded::simulate`]). Every front end (the command line, a sweep point, a
//! binding) asks the scenario, so the same config gives the same path whoever runs it, with
//! the same loud warnings ([`crate::swim::sanity`]).

use super::Scenario;
use crate::beat::{beat_measures, sample_period, WaveformSamples};
use crate::error::{Error, Result};
use crate::swim::bounded::{simulate as bounded_simulate, BoundedOptions, BoundedRun};
use crate::swim::{
    sanity, swim_measures, swimming_frame_amplitude_m, MeasureInputs, Mode, Pose, SwimMeasures,
    Trajectory,
};
use glam::DVec3;

/// Phases of one beat period sampled for the beat measures and the beat's sanity checks.
pub const BEAT_SAMPLES: usize = 128;

/// The path of a simulation, by the integrator that produced it.
#[derive(Debug)]
pub enum SwimPath {
    /// Unbounded fluid: one period integrated and composed (free or clamped). The poses and
    /// the screw axis are already shifted to `run.initial_position_um`.
    Periodic(Trajectory),
    /// Near walls: the Dormand–Prince 5(4) driver on the free swimmer.
    Bounded {
        /// The run.
        run: BoundedRun,
        /// The options it ran with (its local error tolerance, samples per period).
        options: BoundedOptions,
        /// The beat period (s).
        period_s: f64,
    },
}

/// What [`Scenario::simulate`] found.
#[derive(Debug)]
pub struct Outcome {
    /// The path.
    pub path: SwimPath,
    /// Outcome measures (paper §5; free space only: near walls there is no periodic swimming
    /// state they describe).
    pub measures: Option<SwimMeasures>,
    /// One period of the beat, sampled at [`BEAT_SAMPLES`] phases.
    pub beat_samples: WaveformSamples,
    /// The discretisation the run used (from `[hydro] tolerance`, or given) and the error
    /// estimate it rests on.
    pub discretisation: super::discretisation::Record,
    /// Warnings about the input and the result: the scenario's own, the beat's sanity, the
    /// run's (non-finite values, implausible speeds, a beat frequency off the configured one,
    /// an error estimate above the tolerance).
    pub warnings: Vec<String>,
}

impl Outcome {
    /// Sample times (s).
    pub fn t(&self) -> &[f64] {
        match &self.path {
            SwimPath::Periodic(traj) => &traj.t,
            SwimPath::Bounded { run, .. } => &run.t,
        }
    }

    /// Poses of the body frame in the lab, one per sample.
    pub fn poses(&self) -> &[Pose] {
        match &self.path {
            SwimPath::Periodic(traj) => &traj.poses,
            SwimPath::Bounded { run, .. } => &run.poses,
        }
    }

    /// Beat period (s).
    pub fn period_s(&self) -> f64 {
        match &self.path {
            SwimPath::Periodic(traj) => traj.period_s,
            SwimPath::Bounded { period_s, .. } => *period_s,
        }
    }

    /// Time step (s): the period cache's step, or the bounded run's output spacing.
    pub fn step_s(&self) -> f64 {
        match &self.path {
            SwimPath::Periodic(traj) => traj.step_s,
            SwimPath::Bounded {
                options, period_s, ..
            } => period_s / options.samples_per_period as f64,
        }
    }

    /// Duration simulated (s).
    pub fn duration_s(&self) -> f64 {
        match &self.path {
            SwimPath::Periodic(traj) => traj.duration_s(),
            SwimPath::Bounded { run, .. } => run.t.last().copied().unwrap_or(0.0),
        }
    }
}

impl Scenario {
    /// Swim this scenario for `run.duration_s` (module docs: the period cache in unbounded
    /// fluid, free or clamped as `[run]` says; the bounded driver near walls). `observer` is
    /// called now and then with the fraction done, in [0, 1].
    pub fn simulate(&self, observer: &mut dyn FnMut(f64)) -> Result<Outcome> {
        let beat_samples = sample_period(self.beat.as_ref(), BEAT_SAMPLES)?;
        let mut warnings = self.warnings.clone();
        warnings.extend(sanity::check_samples(&beat_samples));
        if self.boundary.is_unbounded() {
            let swimmer = self.swimmer(self.mode)?;
            let mut traj = swimmer.run(&self.params, observer)?;
            // The period cache starts at the origin; `run.initial_position_um` shifts the
            // whole path.
            let p0 = self.initial_position;
            if p0 != DVec3::ZERO {
                for p in &mut traj.poses {
                    p.position += p0;
                }
                let a = DVec3::from_array(traj.screw.axis_point_m) + p0;
                traj.screw.axis_point_m = a.to_array();
            }
            let bm = beat_measures(&beat_samples)?;
            let measures = swim_measures(
                &traj,
                &MeasureInputs {
                    beat: bm,
                    mass_kg: self.mass_kg,
                    swimming_frame_amplitude_m: swimming_frame_amplitude_m(&swimmer, &traj),
                },
            );
            warnings.extend(sanity::check_run(
                &traj,
                &measures,
                self.configured_frequency_hz,
            ));
            let discretisation = super::discretisation::Record::of(self, Some(&traj));
            warnings.extend(discretisation.warning());
            return Ok(Outcome {
                path: SwimPath::Periodic(traj),
                measures: Some(measures),
                beat_samples,
                discretisation,
                warnings,
            });
        }
        let body = self.contact_body.as_ref().ok_or_else(|| {
            Error::Unsupported("a run near walls needs the head's contact body".into())
        })?;
        let swimmer = self.swimmer(Mode::Free)?;
        let period_s = self.beat.period().ok_or_else(|| {
            Error::param(
                "beat",
                self.beat.name(),
                "near walls the beat must be periodic",
            )
        })?;
        let options = BoundedOptions {
            duration_s: self.params.duration_s,
            samples_per_period: self.params.steps_per_period,
            // The driver's local tolerance follows `[hydro] tolerance` (scenario::discretisation).
            tolerance_m: self
                .discretisation
                .step_tolerance_m
                .unwrap_or(BoundedOptions::default().tolerance_m),
            ..Default::default()
        };
        let start = Pose {
            position: self.initial_position,
            orientation: self.params.initial_orientation.normalize(),
        };
        let run = with_sequential_linear_algebra(|| {
            bounded_simulate(&swimmer, body, &start, &options, observer)
        })?;
        warnings.extend(sanity::check_bounded_run(&run));
        let discretisation = super::discretisation::Record::of(self, None);
        warnings.extend(discretisation.warning());
        Ok(Outcome {
            path: SwimPath::Bounded {
                run,
                options,
                period_s,
            },
            measures: None,
            beat_samples,
            discretisation,
            warnings,
        })
    }
}

/// Callers inside [`with_sequential_linear_algebra`], and faer's setting before the first.
static SEQUENTIAL: std::sync::Mutex<(usize, Option<faer::Par>)> = std::sync::Mutex::new((0, None));

/// Run `f` with faer's dense linear algebra (LU, products) on one thread; the setting before is
/// restored when the last concurrent caller leaves.
///
/// **Why.** Near a wall every step solves a dense mobility problem of a few hundred unknowns;
/// split over threads, its LU and products spend more in hand-offs than they gain. 17 s of
/// preset A 8 µm above a wall at the defaults on the 2-core machine: 80 s wall and 96 s of CPU
/// with faer on both cores, 47 s and 47 s on one (the columns filled sequentially too, see
/// [`crate::hydro::fast::PARALLEL_FILL_UNKNOWNS`]; docs/benchmarks.md). The trajectory files
/// of the two are identical. faer's setting is global, so a concurrent large solve elsewhere in
/// the process runs sequentially meanwhile: slower, not different.
fn with_sequential_linear_algebra<T>(f: impl FnOnce() -> T) -> T {
    struct Leave;
    impl Drop for Leave {
        fn drop(&mut self) {
            let mut g = SEQUENTIAL.lock().unwrap_or_else(|e| e.into_inner());
            g.0 -= 1;
            if g.0 == 0 {
                if let Some(par) = g.1.take() {
                    faer::set_global_parallelism(par);
                }
            }
        }
    }
    {
        let mut g = SEQUENTIAL.lock().unwrap_or_else(|e| e.into_inner());
        if g.0 == 0 {
            g.1 = Some(faer::get_global_parallelism());
            faer::set_global_parallelism(faer::Par::Seq);
        }
        g.0 += 1;
    }
    let _leave = Leave;
    f()
}
