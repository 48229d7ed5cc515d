//! Policy files: the ACT weights as safetensors (through burn-store) with, in the header,
//! everything deployment needs besides the tactile encoder: the variant, the sensor trained
//! with, the architecture, the normalization, the demonstrations' preset (task, cameras,
//! seed), and for TactX the latent space it expects, for binary contact every sensor's
//! fitted detector.

use std::path::{Path, PathBuf};

use act::{Act, ActConfig};
use anyhow::{Context, Result, bail};
use burn::prelude::*;
use burn::store::ModuleSnapshot;
use sensor_models::SensorKind;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::contact::ContactDetector;
use super::data::PolicyNorm;
use super::variant::Variant;
use crate::train::checkpoint::{expect_format, field, load, read_metadata, save};

/// `tactx.format` of a policy file.
pub const POLICY_FORMAT: &str = "tactx-act/1";

/// A policy's header.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolicyMeta {
    /// Its tactile variant.
    pub variant: Variant,
    /// The sensor whose demonstrations it was trained on (a vision-only policy reads none;
    /// this names the demonstrations' sensor all the same).
    pub sensor: SensorKind,
    /// The task (`sim::task::TaskKind` name).
    pub task: String,
    /// The ACT architecture.
    pub act: ActConfig,
    /// State, action and tactile statistics of the training demonstrations.
    pub norm: PolicyNorm,
    /// The raw-Daimon composite's size (height, width).
    pub daimon_composite: [usize; 2],
    /// For TactX, the latent space its encoders must map into (`tactx.latent_space` of the
    /// encoder files).
    pub latent_space: Option<String>,
    /// For TactX, the run folder whose encoders it was trained with (the default at
    /// deployment).
    pub tactx_run: Option<PathBuf>,
    /// For binary contact, each sensor's detector, fitted on the training demonstrations.
    pub contact: Vec<ContactDetector>,
    /// The demonstrations' preset (their `demos.json` config): the task sections, the
    /// cameras and the seed the policy is evaluated with.
    pub preset: String,
    /// SHA-256 of that preset.
    pub preset_sha256: String,
    /// Training steps done.
    pub steps: usize,
}

/// SHA-256 over the policy's weights (every float parameter and buffer, by its path), hex:
/// what a swap of the tactile encoder must leave unchanged.
pub fn weights_sha256(model: &Act) -> String {
    let mut tensors = model.collect(None, None, false);
    tensors.sort_by(|a, b| a.name.cmp(&b.name));
    let mut h = Sha256::new();
    for t in tensors {
        h.update(t.name.as_bytes());
        h.update(&t.to_bytes().expect("a module's own tensors are readable")[..]);
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// Writes the policy to `path`.
pub fn save_policy(model: &Act, meta: &PolicyMeta, path: &Path) -> Result<()> {
    save(
        model,
        path,
        &[
            ("tactx.format", POLICY_FORMAT.to_string()),
            ("tactx.policy", serde_json::to_string(meta)?),
        ],
    )
}

/// Reads a policy file's header alone.
pub fn read_policy_meta(path: &Path) -> Result<PolicyMeta> {
    let meta = read_metadata(path)?;
    expect_format(&meta, path, POLICY_FORMAT, "an ACT policy")?;
    serde_json::from_str(field(&meta, path, "tactx.policy")?)
        .with_context(|| format!("{}: metadata `tactx.policy` is malformed", path.display()))
}

/// Loads a policy onto `device` (inference mode).
pub fn load_policy(path: &Path, device: &Device) -> Result<(Act, PolicyMeta)> {
    let meta = read_policy_meta(path)?;
    meta.act
        .validate()
        .map_err(|e| anyhow::anyhow!("{}: its architecture: {e}", path.display()))?;
    let mut model = meta.act.init(device);
    load(&mut model, path)?;
    Ok((model.valid(), meta))
}

/// Checks that `meta`'s policy may be given `encoder_space` (the latent space of the TactX
/// encoder a deployment would use).
pub fn check_latent_space(meta: &PolicyMeta, encoder: &Path, space: Option<&str>) -> Result<()> {
    let want = meta.latent_space.as_deref().unwrap_or("?");
    match space {
        Some(s) if s == want => Ok(()),
        Some(s) => bail!(
            "{}: maps into latent space {s}, the policy was trained in {want} (an encoder of \
             another TactX run)",
            encoder.display()
        ),
        None => bail!(
            "{}: carries no latent-space identity (written before encoders had one); retrain \
             the TactX run",
            encoder.display()
        ),
    }
}
