//! TactX harness: the command line and the stages after the physics.
//!
//! This crate owns what a researcher drives: loading the assets (gripper, indentors, sensor
//! parameter files), probing one sensor model with one indentor, and (as the pipeline grows)
//! the paired dataset, TactX training and evaluation. It must not reach into the physics of
//! contact or transduction: it only composes `sim` (grasps -> `Contact`s) and
//! `sensor_models` (`Contact` -> `Observation`).
//!
//! Read [`probe`] first: the smallest end-to-end path from an indentor to a signal.

#![warn(missing_docs)]

pub mod assets;
pub mod dataset;
pub mod emulate;
pub mod eval;
pub mod experiment;
pub mod figures;
pub mod grasp;
pub mod probe;
pub mod record;
#[cfg(feature = "rerun")]
pub mod recording;
pub mod reproduce;
pub mod sensors;
pub mod train;
