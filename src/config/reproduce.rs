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
        }
    }
}
