//! Experiment presets: see [`crate::config`], where the preset and its sections live.

pub use crate::config::{Experiment, GraspSurvey};
