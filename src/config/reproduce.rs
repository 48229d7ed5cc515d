//! The `[reproduce]` section: which variants and seeds the representation study runs.

use serde::{Deserialize, Serialize};

use super::train::Objective;

/// The `[reproduce]` section of a preset; every field has a default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReproduceConfig {
    /// Objective variants trained on all three pair datasets.
    #[serde(default = "all_variants")]
    pub variants: Vec<Objective>,
    /// Objective variants trained on D_DE and D_EF only, for the transitive D-F test.
    #[serde(default = "all_variants")]
    pub transitive_variants: Vec<Objective>,
    /// Training seeds (empty: `train.seed`, else the preset's seed). Several give each
    /// number as a mean and a spread.
    #[serde(default)]
    pub seeds: Vec<u64>,
    /// Scaling curves (absent: none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scaling: Option<ScalingConfig>,
}

/// The `[reproduce.scaling]` section: the study's metrics against the amount of training
/// data at fixed compute, and against compute at fixed (all) data, for one objective at the
/// first seed. The schedule keeps the preset's epochs (so the warm-ups keep their share of
/// training); only the steps per epoch change.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScalingConfig {
    /// Training trajectories per pair dataset at each point of the data curve.
    #[serde(default)]
    pub trajectories: Vec<usize>,
    /// Total training steps of every run of the data curve (default: the preset's training
    /// length on all data, measured from the dataset).
    #[serde(default)]
    pub fixed_steps: Option<usize>,
    /// Total training steps at each point of the compute curve (all training data).
    #[serde(default)]
    pub steps: Vec<usize>,
    /// The objective trained (default: TactX).
    #[serde(default = "tactx")]
    pub variant: Objective,
}

fn tactx() -> Objective {
    Objective::Tactx
}

impl ScalingConfig {
    /// Checks the values; the message names the field.
    pub fn validate(&self) -> anyhow::Result<()> {
        if self.trajectories.contains(&0) || self.steps.contains(&0) || self.fixed_steps == Some(0)
        {
            anyhow::bail!(
                "field `reproduce.scaling`: trajectories, steps and fixed_steps must be at least 1"
            );
        }
        if self.trajectories.is_empty() && self.steps.is_empty() {
            anyhow::bail!("field `reproduce.scaling`: give `trajectories`, `steps` or both");
        }
        Ok(())
    }
}

fn all_variants() -> Vec<Objective> {
    vec![
        Objective::Tactx,
        Objective::ReconOnly,
        Objective::ContrastiveOnly,
        Objective::L2Align,
    ]
}

impl Default for ReproduceConfig {
    fn default() -> Self {
        Self {
            variants: all_variants(),
            transitive_variants: all_variants(),
            seeds: Vec::new(),
            scaling: None,
        }
    }
}
