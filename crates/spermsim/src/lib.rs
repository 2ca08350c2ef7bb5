//! # spermsim
//!
//! Stokes-flow simulation of human sperm cells of normal and abnormal (WHO) morphology swimming
//! in 3D, implementing with real low-Reynolds-number physics the study of
//! *Prediction of Sperm Progression in Three Dimensions Using Rapid Optical Imaging and Dynamic
//! Mechanical Modeling* (Cells 2022, 11, 1319).
//!
//! The pipeline runs one way — morphology → geometry → beat → swim → analysis → predict → score
//! — and every stage is a pure function of the previous stage's output and its own parameters.
//! The library does no file I/O; the `spermsim` binary reads configs and writes results.
//!
//! Units are SI throughout (m, s, kg, Pa·s); parameter structs that face users carry the unit
//! in their field names (`length_um`) and convert at the boundary.

pub mod analysis;
pub mod beat;
pub mod error;
pub mod geometry;
pub mod hydro;
pub mod imaging;
pub mod limits;
pub mod mechanics;
pub mod morphology;
pub mod pose;
pub mod predict;
pub mod scenario;
pub mod special;
pub mod study;
pub mod swim;
pub mod units;

pub use error::{Error, Result};
pub use morphology::CellParams;
