//! `[demos]`: the scripted demonstrations of the policy stage (`tactx demos`). The tasks
//! themselves are `[tasks]`, `sim::task::TasksConfig`.

use anyhow::{Result, bail};
use serde::{Deserialize, Serialize};

/// `[demos]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DemosConfig {
    /// Episodes per task (default: 50, the paper's per task and sensor).
    pub episodes: u64,
    /// The sensors every episode is observed through (default: all three). Daimon frames
    /// are 150 kB a finger and step, so small presets may leave it out.
    pub sensors: Vec<sensor_models::SensorKind>,
    /// The cameras (default: both at 56 x 77; the paper's are 224 x 308).
    pub cameras: sim::task::Cameras,
}

impl Default for DemosConfig {
    fn default() -> Self {
        Self {
            episodes: 50,
            sensors: crate::policy::demos::SENSORS.to_vec(),
            cameras: sim::task::Cameras::default(),
        }
    }
}

impl DemosConfig {
    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        if self.episodes == 0 || self.episodes >= sim::task::ROLLOUT_EPISODE_BASE {
            bail!(
                "field `demos.episodes`: expected 1 to {}, got {}",
                sim::task::ROLLOUT_EPISODE_BASE - 1,
                self.episodes
            );
        }
        self.cameras.validate()?;
        if self.sensors.is_empty() {
            bail!("field `demos.sensors`: expected at least one of daimon, eflesh, flexitac");
        }
        Ok(())
    }
}
