//! TactX harness: the command line and the stages after the physics.
//!
//! This crate owns what a researcher drives: loading the assets (gripper, indentors, sensor
//! parameter files), probing one sensor model with one indentor, generating and recording
//! paired datasets (the format is the `dataset` crate's), TactX training and evaluation, and
//! the representation study. It must not reach into the physics of contact or transduction:
//! it only composes `sim` (grasps -> `Contact`s) and `sensor_models` (`Contact` ->
//! `Observation`).
//!
//! Every preset section is a struct of [`config`], which depends on nothing else in the
//! crate. Read [`probe`] first: the smallest end-to-end path from an indentor to a signal.

#![warn(missing_docs)]

pub mod assets;
pub mod cli;
pub mod config;
pub mod dataset;
pub mod emulate;
pub mod eval;
pub mod experiment;
pub mod figures;
pub mod grasp;
pub mod imitation;
pub mod parallel;
pub mod policy;
pub mod probe;
pub mod record;
#[cfg(feature = "rerun")]
pub mod recording;
pub mod reproduce;
pub mod sensors;
pub mod train;
