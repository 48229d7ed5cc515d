//! Experiment presets (`experiments/*.toml`): one file fixes everything a run depends on.
//!
//! Every section is a struct of this module, which depends on nothing else in the
//! crate; each stage takes its own section.

use std::path::Path;

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};
use sim::ProtocolConfig;

pub mod dataset;
pub mod evaluate;
pub mod policy;
pub mod reproduce;
pub mod tasks;
pub mod train;

pub use dataset::DatasetConfig;
pub use evaluate::EvalConfig;
pub use policy::PolicyConfig;
pub use reproduce::ReproduceConfig;
pub use tasks::DemosConfig;
pub use train::TrainConfig;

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
    pub dataset: Option<DatasetConfig>,
    /// TactX training (`tactx train`).
    #[serde(default)]
    pub train: Option<TrainConfig>,
    /// Representation evaluation (`tactx evaluate`, `tactx reproduce`); defaults when absent.
    #[serde(default)]
    pub evaluate: Option<EvalConfig>,
    /// The representation study (`tactx reproduce`); defaults when absent.
    #[serde(default)]
    pub reproduce: Option<ReproduceConfig>,
    /// The manipulation tasks (`tactx demos`, `tactx rollout`): the arm and each task's
    /// section (fields of `sim::task::TasksConfig`); defaults when absent.
    #[serde(default)]
    pub tasks: Option<sim::task::TasksConfig>,
    /// The scripted demonstrations (`tactx demos`); defaults when absent.
    #[serde(default)]
    pub demos: Option<DemosConfig>,
    /// ACT policies on the demonstrations (`tactx policy`) and the transfer study; defaults
    /// when absent.
    #[serde(default)]
    pub policy: Option<PolicyConfig>,
}

/// What every stage that simulates grasps takes from a preset: the seed of every draw and
/// the grasp protocol (the sections `tactx generate`, `tactx grasp`, `tactx emulate` and
/// the task demonstrations share).
#[derive(Debug, Clone, Copy)]
pub struct Grasping<'a> {
    /// The preset's seed.
    pub seed: u64,
    /// The scripted grasp and its randomization.
    pub protocol: &'a ProtocolConfig,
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
    /// The seed and protocol the grasp-simulating stages take.
    pub fn grasping(&self) -> Grasping<'_> {
        Grasping {
            seed: self.seed,
            protocol: &self.protocol,
        }
    }

    /// Loads and checks a preset; errors name the file and the field.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("{}: cannot read", path.display()))?;
        Self::from_text(&text, path)
    }

    /// Parses and checks a preset's `text` (read from `path`, which errors name).
    pub fn from_text(text: &str, path: &Path) -> Result<Self> {
        let exp: Self = toml::from_str(text).map_err(|e| {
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
            d.validate()
                .with_context(|| format!("{}: [dataset]", path.display()))?;
        }
        if let Some(t) = &exp.train {
            t.validate()
                .with_context(|| format!("{}: [train]", path.display()))?;
        }
        if let Some(s) = exp.reproduce.as_ref().and_then(|r| r.scaling.as_ref()) {
            s.validate()
                .with_context(|| format!("{}: [reproduce.scaling]", path.display()))?;
        }
        if let Some(t) = &exp.tasks {
            t.validate()
                .with_context(|| format!("{}: [tasks]", path.display()))?;
        }
        if let Some(d) = &exp.demos {
            d.validate()
                .with_context(|| format!("{}: [demos]", path.display()))?;
        }
        if let Some(p) = &exp.policy {
            p.validate()
                .with_context(|| format!("{}: [policy]", path.display()))?;
        }
        if let Some(e) = &exp.evaluate {
            e.validate()
                .with_context(|| format!("{}: [evaluate]", path.display()))?;
        }
        Ok(exp)
    }
}
