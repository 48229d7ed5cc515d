//! `tactx encode`: the posterior mean of every frame of a dataset through the trained
//! per-sensor encoders, each loaded on its own as deployment loads it, written as one
//! safetensors file that Python reads with `safetensors.numpy`.

use std::collections::HashMap;
use std::path::Path;

use anyhow::{Context, Result, bail};
use safetensors::tensor::Dtype;
use sensor_models::SensorKind;

use super::checkpoint::DeployedEncoder;
use super::data::sensor_index;
use super::trainer::RunDir;
use crate::dataset::manifest::{Dataset, Split};
use crate::dataset::shard::{Column, f32_bytes, serialize_columns};

/// `format` in an encoded file's `tactx` metadata.
pub const LATENTS_FORMAT: &str = "tactx-latents/1";

/// The latents of a dataset, one row per (trajectory, frame, finger).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Latents {
    /// Latent dimension.
    pub dim: usize,
    /// Posterior means, row-major [n, dim].
    pub mu: Vec<f32>,
    /// Sensor of each row (0 Daimon, 1 eFlesh, 2 FlexiTac).
    pub sensor: Vec<u8>,
    /// Finger of each row (0 left, 1 right).
    pub side: Vec<u8>,
    /// Pair dataset of each row (0 D_DE, 1 D_EF, 2 D_FD).
    pub pair: Vec<u8>,
    /// Trajectory id of each row.
    pub trajectory: Vec<u64>,
    /// Frame index of each row.
    pub frame: Vec<u32>,
    /// Object id of each row.
    pub object: Vec<u32>,
    /// Split of each row (0 train, 1 val).
    pub split: Vec<u8>,
    /// Contact-gate label of each row's frame.
    pub contact: Vec<u8>,
}

impl Latents {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.sensor.len()
    }
    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.sensor.is_empty()
    }
}

/// Loads the three encoders of a run folder, each on its own.
pub fn load_encoders(run: &Path, device: &burn::tensor::Device) -> Result<Vec<DeployedEncoder>> {
    let dir = RunDir(run.to_path_buf());
    let encoders = SensorKind::ALL
        .iter()
        .map(|&k| DeployedEncoder::load(&dir.encoder(k), k, device))
        .collect::<Result<Vec<_>>>()?;
    if encoders.windows(2).any(|w| w[0].config != w[1].config) {
        bail!("{}: the encoders come from different models", run.display());
    }
    Ok(encoders)
}

/// Encodes every frame (or, with `contact_only`, every contact-gated frame) of every
/// trajectory of `dataset` (both fingers, the right one after the load-time rotation),
/// `batch` frames at a time.
pub fn encode_dataset(
    encoders: &[DeployedEncoder],
    dataset: &Dataset,
    batch: usize,
    contact_only: bool,
) -> Result<Latents> {
    let mut out = Latents {
        dim: encoders[0].config.latent_dim,
        ..Default::default()
    };
    let by_kind = |k: SensorKind| &encoders[sensor_index(k)];
    for (k, t) in dataset.manifest.trajectories.iter().enumerate() {
        let shard = dataset.shard(k)?;
        let frames: Vec<usize> = (0..t.time.len())
            .filter(|&f| !contact_only || t.contact[f] != 0)
            .collect();
        let pairs: Vec<_> = frames
            .iter()
            .map(|&f| dataset.aligned_pair(&shard, f))
            .collect();
        for (side, kind) in [t.left, t.right].into_iter().enumerate() {
            let enc = by_kind(kind);
            for start in (0..frames.len()).step_by(batch.max(1)) {
                let end = (start + batch.max(1)).min(frames.len());
                let obs: Vec<_> = pairs[start..end].iter().map(|p| &p[side]).collect();
                for (&f, row) in frames[start..end].iter().zip(enc.encode(&obs)?) {
                    out.mu.extend_from_slice(&row);
                    out.sensor.push(sensor_index(kind) as u8);
                    out.side.push(side as u8);
                    out.pair.push(t.pair as u8);
                    out.trajectory.push(t.id);
                    out.frame.push(f as u32);
                    out.object.push(t.object_id as u32);
                    out.split.push(matches!(t.split, Split::Val) as u8);
                    out.contact.push(t.contact[f]);
                }
            }
        }
    }
    Ok(out)
}

/// Writes the latents with their metadata (names of the codes, object names, the run).
pub fn write_latents(l: &Latents, objects: &[String], source: &str, path: &Path) -> Result<()> {
    let n = l.len();
    let cols: Vec<Column> = vec![
        ("mu".into(), Dtype::F32, vec![n, l.dim], f32_bytes(&l.mu)),
        ("sensor".into(), Dtype::U8, vec![n], l.sensor.clone()),
        ("side".into(), Dtype::U8, vec![n], l.side.clone()),
        ("pair".into(), Dtype::U8, vec![n], l.pair.clone()),
        (
            "trajectory".into(),
            Dtype::U64,
            vec![n],
            l.trajectory.iter().flat_map(|v| v.to_le_bytes()).collect(),
        ),
        (
            "frame".into(),
            Dtype::U32,
            vec![n],
            l.frame.iter().flat_map(|v| v.to_le_bytes()).collect(),
        ),
        (
            "object".into(),
            Dtype::U32,
            vec![n],
            l.object.iter().flat_map(|v| v.to_le_bytes()).collect(),
        ),
        ("split".into(), Dtype::U8, vec![n], l.split.clone()),
        ("contact".into(), Dtype::U8, vec![n], l.contact.clone()),
    ];
    // One metadata key (a JSON object, its keys in a fixed order): the file's bytes cannot
    // depend on the order of a hash map.
    let info = serde_json::json!({
        "format": LATENTS_FORMAT,
        "codes": {
            "sensor": ["daimon", "eflesh", "flexitac"],
            "side": ["left", "right"],
            "pair": ["D_DE", "D_EF", "D_FD"],
            "split": ["train", "val"],
        },
        "objects": objects,
        "source": source,
    });
    let meta = HashMap::from([("tactx".to_string(), info.to_string())]);
    let bytes =
        serialize_columns(&cols, meta).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("{}: cannot create", dir.display()))?;
    }
    crate::dataset::atomic::write(path, &bytes)
        .with_context(|| format!("{}: cannot write", path.display()))
}
