//! Experiment presets (`experiments/*.toml`): one file fixes everything a run depends on.

use std::path::Path;

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};
use sim::ProtocolConfig;

/// An experiment preset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Experiment {
    /// Seed of every random draw of the run (trajectories and sensor noise).
    pub seed: u64,
    /// The grasp protocol and its randomization (fields of `sim::ProtocolConfig`; each has a
    /// default).
    #[serde(default)]
    pub protocol: ProtocolConfig,
    /// The grasp survey: how many trajectories per indentor and mounting configuration.
    pub grasp: GraspSurvey,
    /// The paired dataset (`tactx generate`).
    #[serde(default)]
    pub dataset: Option<crate::dataset::generate::DatasetConfig>,
    /// TactX training (`tactx train`).
    #[serde(default)]
    pub train: Option<crate::train::TrainConfig>,
    /// Representation evaluation (`tactx evaluate`, `tactx reproduce`); defaults when absent.
    #[serde(default)]
    pub evaluate: Option<crate::eval::EvalConfig>,
    /// The representation study (`tactx reproduce`); defaults when absent.
    #[serde(default)]
    pub reproduce: Option<crate::reproduce::ReproduceConfig>,
}

/// The extent of the grasp survey.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GraspSurvey {
    /// Trajectories per (indentor, mounting configuration).
    pub episodes_per_indentor: usize,
    /// Indentors to use (empty: the whole catalogue).
    #[serde(default)]
    pub indentors: Vec<String>,
}

impl Experiment {
    /// Loads and checks a preset; errors name the file and the field.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("{}: cannot read", path.display()))?;
        let exp: Self = toml::from_str(&text).map_err(|e| {
            let msg = e
                .to_string()
                .lines()
                .filter(|l| !l.trim().is_empty() && !l.contains('|'))
                .collect::<Vec<_>>()
                .join(": ");
            anyhow::anyhow!("{}: {msg}", path.display())
        })?;
        exp.protocol
            .validate()
            .with_context(|| format!("{}: [protocol]", path.display()))?;
        if exp.grasp.episodes_per_indentor == 0 || exp.grasp.episodes_per_indentor > 100_000 {
            bail!(
                "{}: field `grasp.episodes_per_indentor`: expected 1 to 100000, got {}",
                path.display(),
                exp.grasp.episodes_per_indentor
            );
        }
        if let Some(d) = &exp.dataset {
            if d.trajectories_per_config == 0 || d.trajectories_per_config > 1_000_000 {
                bail!(
                    "{}: field `dataset.trajectories_per_config`: expected 1 to 1000000, got {}",
                    path.display(),
                    d.trajectories_per_config
                );
            }
            if !(0.0..1.0).contains(&d.val_fraction) {
                bail!(
                    "{}: field `dataset.val_fraction`: expected a fraction in [0, 1), got {}",
                    path.display(),
                    d.val_fraction
                );
            }
        }
        if let Some(t) = &exp.train {
            t.validate()
                .with_context(|| format!("{}: [train]", path.display()))?;
        }
        if let Some(e) = &exp.evaluate {
            e.validate()
                .with_context(|| format!("{}: [evaluate]", path.display()))?;
        }
        Ok(exp)
    }
}
