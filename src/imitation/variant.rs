//! The paper's tactile variants of ACT (Appendix D, "Tactile-specific ACT settings"), and
//! what each turns a finger's observation into.
//!
//! | variant | per-finger input | tactile encoder in ACT | lambda_KL | transfers |
//! |---|---|---|---|---|
//! | `vision` | none | none | 10 | yes (nothing to swap) |
//! | `raw` D | 240 x 320 x 3 composite | a second ResNet-18 (lr 1e-4), spatial tokens | 10 | no |
//! | `raw` F / E | 192-D grid / 15-D field | MLP 192 or 15 -> 64 -> 128 -> 512, one token | 10 | no |
//! | `tactx` | 16-D posterior mean of a frozen TactX encoder | MLP 16 -> 64 -> 128 -> 512 | 1 | the encoder is swapped |
//! | `contact` | one bit, mean abs deviation from a baseline above a threshold | MLP 1 -> 64 -> 128 -> 512 | 1 | (baseline, threshold) swapped |

use anyhow::{Result, bail};
use sensor_models::observation::{EFLESH_CHANNELS, FLEXITAC_COLS, FLEXITAC_ROWS};
use sensor_models::{Observation, SensorKind};
use serde::{Deserialize, Serialize};

use crate::config::PolicyConfig;

/// A tactile variant of ACT.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Variant {
    /// Cameras and proprioception only.
    Vision,
    /// The sensor's native signal.
    Raw,
    /// The 16-D latent of a frozen TactX encoder.
    Tactx,
    /// One contact bit per finger.
    Contact,
}

impl Variant {
    /// Every variant, in the paper's table order.
    pub const ALL: [Variant; 4] = [
        Variant::Vision,
        Variant::Raw,
        Variant::Tactx,
        Variant::Contact,
    ];

    /// Its name in presets, folders and tables.
    pub fn name(self) -> &'static str {
        match self {
            Variant::Vision => "vision",
            Variant::Raw => "raw",
            Variant::Tactx => "tactx",
            Variant::Contact => "contact",
        }
    }

    /// The variant named `s`; the error lists the known ones.
    pub fn parse(s: &str) -> Result<Self> {
        Self::ALL
            .into_iter()
            .find(|v| v.name() == s)
            .ok_or_else(|| {
                anyhow::anyhow!(
                    "unknown variant \"{s}\"; known: {}",
                    Self::ALL.map(Variant::name).join(", ")
                )
            })
    }

    /// The paper's lambda_KL of the variant.
    pub fn kl_weight(self, cfg: &PolicyConfig) -> f64 {
        match self {
            Variant::Vision | Variant::Raw => cfg.kl_weight_raw,
            Variant::Tactx | Variant::Contact => cfg.kl_weight_latent,
        }
    }

    /// Whether a policy of this variant may be deployed with another sensor than it was
    /// trained with (a raw policy's input layer is its sensor's).
    pub fn transfers(self) -> bool {
        self != Variant::Raw
    }

    /// The per-finger vector width the policy reads, or `None` for no tactile input or an
    /// image (raw Daimon).
    pub fn vector_dim(self, sensor: SensorKind, latent_dim: usize) -> Option<usize> {
        match (self, sensor) {
            (Variant::Vision, _) | (Variant::Raw, SensorKind::Daimon) => None,
            (Variant::Raw, SensorKind::EFlesh) => Some(EFLESH_CHANNELS),
            (Variant::Raw, SensorKind::FlexiTac) => Some(FLEXITAC_ROWS * FLEXITAC_COLS),
            (Variant::Tactx, _) => Some(latent_dim),
            (Variant::Contact, _) => Some(1),
        }
    }

    /// Checks that a policy of this variant trained with `trained` may run with `deployed`.
    pub fn check_deployment(self, trained: SensorKind, deployed: SensorKind) -> Result<()> {
        if !self.transfers() && trained != deployed {
            bail!(
                "a raw-{} policy reads {} signals only; it cannot be deployed with {} (raw \
                 policies do not transfer: use vision, tactx or contact)",
                trained.name(),
                trained.name(),
                deployed.name()
            );
        }
        Ok(())
    }
}

impl std::fmt::Display for Variant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The raw vector of an eFlesh (15-D field, uT) or FlexiTac (192-D pressure grid)
/// observation; `None` for Daimon, whose raw input is an image.
pub fn raw_vector(obs: &Observation) -> Option<Vec<f32>> {
    match obs {
        Observation::EFlesh(e) => Some(e.field_ut.to_vec()),
        Observation::FlexiTac(f) => Some(f.pressure.clone()),
        Observation::Daimon(_) => None,
    }
}

/// The signal the contact bit scores (the paper's x in mean(|x - x_baseline|)): the raw
/// vector of eFlesh and FlexiTac, and Daimon's depth and shear channels (the observation's
/// three channels, in mm).
pub fn contact_signal(obs: &Observation) -> Vec<f32> {
    match obs {
        Observation::Daimon(d) => d.image.clone(),
        other => raw_vector(other).expect("eFlesh and FlexiTac have raw vectors"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_unknown_ones_are_listed() {
        for v in Variant::ALL {
            assert_eq!(Variant::parse(v.name()).unwrap(), v);
        }
        let e = Variant::parse("latent").unwrap_err().to_string();
        assert!(e.contains("vision, raw, tactx, contact"), "{e}");
    }

    #[test]
    fn the_paper_kl_weights_and_widths() {
        let cfg = PolicyConfig::default();
        assert_eq!(Variant::Raw.kl_weight(&cfg), 10.0);
        assert_eq!(Variant::Vision.kl_weight(&cfg), 10.0);
        assert_eq!(Variant::Tactx.kl_weight(&cfg), 1.0);
        assert_eq!(Variant::Contact.kl_weight(&cfg), 1.0);
        assert_eq!(Variant::Raw.vector_dim(SensorKind::FlexiTac, 16), Some(192));
        assert_eq!(Variant::Raw.vector_dim(SensorKind::EFlesh, 16), Some(15));
        assert_eq!(Variant::Raw.vector_dim(SensorKind::Daimon, 16), None);
        assert_eq!(Variant::Tactx.vector_dim(SensorKind::Daimon, 16), Some(16));
        assert_eq!(Variant::Contact.vector_dim(SensorKind::EFlesh, 16), Some(1));
    }

    #[test]
    fn raw_policies_refuse_another_sensor() {
        let e = Variant::Raw
            .check_deployment(SensorKind::EFlesh, SensorKind::FlexiTac)
            .unwrap_err()
            .to_string();
        assert!(e.contains("cannot be deployed with flexitac"), "{e}");
        assert!(
            Variant::Raw
                .check_deployment(SensorKind::EFlesh, SensorKind::EFlesh)
                .is_ok()
        );
        assert!(
            Variant::Tactx
                .check_deployment(SensorKind::EFlesh, SensorKind::Daimon)
                .is_ok()
        );
    }
}
