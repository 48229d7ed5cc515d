//! The `[dataset]` section: the paired dataset `tactx generate` writes.

use anyhow::{Result, bail};
use serde::{Deserialize, Serialize};

/// The `[dataset]` section of an experiment preset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DatasetConfig {
    /// Trajectories per mounting configuration (the paper: about 445).
    pub trajectories_per_config: usize,
    /// Fraction of trajectories in the validation split (default: 0.2).
    #[serde(default = "default_val_fraction")]
    pub val_fraction: f64,
    /// Objects to use, cycled through in order (empty: the whole catalogue).
    #[serde(default)]
    pub indentors: Vec<String>,
}

fn default_val_fraction() -> f64 {
    0.2
}

impl DatasetConfig {
    /// Checks the values; the message names the field.
    pub fn validate(&self) -> Result<()> {
        if self.trajectories_per_config == 0 || self.trajectories_per_config > 1_000_000 {
            bail!(
                "field `dataset.trajectories_per_config`: expected 1 to 1000000, got {}",
                self.trajectories_per_config
            );
        }
        if !(0.0..1.0).contains(&self.val_fraction) {
            bail!(
                "field `dataset.val_fraction`: expected a fraction in [0, 1), got {}",
                self.val_fraction
            );
        }
        Ok(())
    }
}
