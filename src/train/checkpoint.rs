//! Model files: the whole model and each sensor's encoder as safetensors through burn-store,
//! with the architecture (and, for encoders, the sensor and its input normalization) in the
//! file's metadata, so a file loaded into the wrong sensor or architecture is refused with a
//! message instead of a panic.

use std::collections::HashMap;
use std::path::Path;

use anyhow::{Context, Result, bail};
use burn::prelude::*;
use burn::store::{ModuleSnapshot, SafetensorsStore};
use sensor_models::{Observation, SensorKind};

use super::data::{Normalization, inputs};
use super::model::{ModelConfig, Posterior, SensorEncoder, TactxModel, stable_ids};

/// `tactx.format` of a whole-model file.
pub const MODEL_FORMAT: &str = "tactx-model/1";
/// `tactx.format` of a one-sensor encoder file.
pub const ENCODER_FORMAT: &str = "tactx-encoder/1";

/// Writes `module` to `path` (atomically, readable by all) with `metadata` in the header.
pub(crate) fn save<M: ModuleSnapshot>(
    module: &M,
    path: &Path,
    metadata: &[(&str, String)],
) -> Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("{}: cannot create", dir.display()))?;
    }
    crate::dataset::atomic::write_with(path, |tmp| {
        let mut store = SafetensorsStore::from_file(tmp).overwrite(true);
        for (k, v) in metadata {
            store = store.metadata(*k, v.clone());
        }
        module.save_into(&mut store).map_err(|e| e.to_string())?;
        canonical_header(tmp).map_err(|e| e.to_string())
    })
    .map_err(|e| anyhow::anyhow!("{}: cannot write: {e}", path.display()))?;
    // The store may create its file owner-only; a model file is as readable as any other
    // output.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o644))
            .with_context(|| format!("{}: cannot set permissions", path.display()))?;
    }
    Ok(())
}

/// Rewrites the JSON header of the safetensors file `path` with its keys sorted. The store
/// hands its metadata to the writer as a hash map, whose order changes from one process to
/// the next, so two runs that train the same weights would write files that differ in their
/// header; sorted, the same weights and metadata are the same bytes. The sorted header has
/// the same length (the same compact JSON, reordered), so the tensors' offsets, which count
/// from the header's end, are unchanged.
fn canonical_header(path: &Path) -> Result<()> {
    use std::io::{Read, Seek, SeekFrom, Write};
    let mut f = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .open(path)?;
    let mut len = [0u8; 8];
    f.read_exact(&mut len)?;
    let n = usize::try_from(u64::from_le_bytes(len))?;
    let mut header = vec![0u8; n];
    f.read_exact(&mut header)?;
    // The header is JSON padded with spaces to an 8-byte boundary.
    let json = header.trim_ascii_end();
    // serde_json's map is ordered by key (the crate's `preserve_order` feature is off).
    let value: serde_json::Value = serde_json::from_slice(json)?;
    let sorted = serde_json::to_vec(&value)?;
    if sorted.len() != json.len() {
        bail!(
            "{}: the sorted header is {} bytes, the written one {}",
            path.display(),
            sorted.len(),
            json.len()
        );
    }
    f.seek(SeekFrom::Start(8))?;
    f.write_all(&sorted)?;
    Ok(())
}

/// The metadata of a safetensors file, read from its header alone.
pub fn read_metadata(path: &Path) -> Result<HashMap<String, String>> {
    let file =
        std::fs::File::open(path).with_context(|| format!("{}: cannot open", path.display()))?;
    // SAFETY: read-only map of a file we do not modify while it is mapped.
    let map = unsafe { memmap2::Mmap::map(&file) }
        .with_context(|| format!("{}: cannot map", path.display()))?;
    let (_, header) = safetensors::SafeTensors::read_metadata(&map)
        .map_err(|e| anyhow::anyhow!("{}: not a safetensors file: {e}", path.display()))?;
    Ok(header.metadata().clone().unwrap_or_default())
}

/// Metadata field `key`; its absence is an error naming the file.
pub(crate) fn field<'a>(
    meta: &'a HashMap<String, String>,
    path: &Path,
    key: &str,
) -> Result<&'a str> {
    meta.get(key).map(String::as_str).with_context(|| {
        format!(
            "{}: metadata has no `{key}`: not a file written by tactx",
            path.display()
        )
    })
}

/// Checks the file's `tactx.format` is `want` (`what` names it in the message).
pub(crate) fn expect_format(
    meta: &HashMap<String, String>,
    path: &Path,
    want: &str,
    what: &str,
) -> Result<()> {
    let format = field(meta, path, "tactx.format")?;
    if format != want {
        bail!(
            "{}: is a `{format}` file, expected {what} (`{want}`)",
            path.display()
        );
    }
    Ok(())
}

fn model_config(meta: &HashMap<String, String>, path: &Path) -> Result<ModelConfig> {
    serde_json::from_str(field(meta, path, "tactx.model")?).with_context(|| {
        format!(
            "{}: metadata `tactx.model` is not a model config",
            path.display()
        )
    })
}

/// Loads `path` into `module`; a file of another architecture is one clear error.
pub(crate) fn load<M: ModuleSnapshot>(module: &mut M, path: &Path) -> Result<()> {
    let mut store = SafetensorsStore::from_file(path);
    let result = module.load_from(&mut store).map_err(|e| {
        let text = e.to_string();
        let shapes = text.matches("ShapeMismatch").count();
        if shapes > 0 {
            let first = &text[text.find("ShapeMismatch").unwrap_or(0)..];
            let first: String = first.chars().take_while(|c| *c != ']').collect();
            anyhow::anyhow!(
                "{}: does not fit the architecture ({shapes} tensors of another shape, first: \
                 {first}])",
                path.display()
            )
        } else {
            let short: String = text.chars().take(300).collect();
            anyhow::anyhow!("{}: cannot load: {short}", path.display())
        }
    })?;
    if !result.errors.is_empty() || !result.missing.is_empty() {
        let first: Vec<String> = result
            .errors
            .iter()
            .map(|e| format!("{e:?}"))
            .chain(result.missing.iter().map(|(k, _)| format!("missing {k}")))
            .take(3)
            .collect();
        bail!(
            "{}: does not fit the architecture ({} problems, first: {})",
            path.display(),
            result.errors.len() + result.missing.len(),
            first.join("; ")
        );
    }
    Ok(())
}

/// Writes the whole model (all encoders and decoders).
pub fn save_model(model: &TactxModel, config: &ModelConfig, path: &Path) -> Result<()> {
    save(
        model,
        path,
        &[
            ("tactx.format", MODEL_FORMAT.to_string()),
            ("tactx.model", serde_json::to_string(config)?),
        ],
    )
}

/// Reads a whole-model file written by [`save_model`] onto `device`; `expected`, when given,
/// must be the architecture stored in the file.
pub fn load_model(
    path: &Path,
    expected: Option<&ModelConfig>,
    device: &Device,
) -> Result<(TactxModel, ModelConfig)> {
    let meta = read_metadata(path)?;
    expect_format(&meta, path, MODEL_FORMAT, "a whole model")?;
    let config = model_config(&meta, path)?;
    if let Some(e) = expected
        && e != &config
    {
        bail!(
            "{}: was trained with another architecture than the config asks for",
            path.display()
        );
    }
    let mut model = config.init(device);
    load(&mut model, path)?;
    Ok((model, config))
}

/// Writes one sensor's encoder with its architecture, input normalization and the identity
/// of the latent space it maps into (`latent_space`, shared by the three encoders of one
/// run, see [`latent_space_id`]): everything deployment needs to turn that sensor's
/// observations into latents, and to tell them from another run's.
pub fn save_encoder(
    model: &TactxModel,
    kind: SensorKind,
    config: &ModelConfig,
    norm: &Normalization,
    latent_space: &str,
    path: &Path,
) -> Result<()> {
    save(
        &model.branch(kind).encoder,
        path,
        &[
            ("tactx.format", ENCODER_FORMAT.to_string()),
            ("tactx.sensor", kind.name().to_string()),
            ("tactx.model", serde_json::to_string(config)?),
            ("tactx.normalization", serde_json::to_string(norm)?),
            ("tactx.latent_space", latent_space.to_string()),
        ],
    )
}

/// The identity of a training run's latent space: the first 16 hex digits of the SHA-256 of
/// `run_json` (the training config, its seed, the dataset's preset hash and the backend), so
/// two runs share it only if they trained the same model on the same data.
pub fn latent_space_id(run_json: &[u8]) -> String {
    use sha2::{Digest, Sha256};
    Sha256::digest(run_json)
        .iter()
        .take(8)
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// One sensor's trained encoder, loaded on its own.
#[derive(Debug)]
pub struct DeployedEncoder {
    /// The sensor it encodes.
    pub kind: SensorKind,
    /// The architecture it belongs to.
    pub config: ModelConfig,
    /// The input normalization it was trained with.
    pub norm: Normalization,
    /// The network, in inference mode.
    pub encoder: SensorEncoder,
    /// The latent space it maps into ([`latent_space_id`]); `None` for a file written before
    /// encoders carried it, or for one held in memory only.
    pub latent_space: Option<String>,
    device: Device,
}

impl DeployedEncoder {
    /// Loads the encoder file `path` for sensor `kind` onto `device`. A file of another sensor,
    /// a whole-model file, or weights that do not fit the stored architecture are errors.
    pub fn load(path: &Path, kind: SensorKind, device: &Device) -> Result<Self> {
        let meta = read_metadata(path)?;
        expect_format(&meta, path, ENCODER_FORMAT, "a one-sensor encoder")?;
        let sensor = field(&meta, path, "tactx.sensor")?;
        if sensor != kind.name() {
            bail!(
                "{}: is the {sensor} encoder; it cannot encode {} observations",
                path.display(),
                kind.name()
            );
        }
        let config = model_config(&meta, path)?;
        let norm: Normalization = serde_json::from_str(field(&meta, path, "tactx.normalization")?)
            .with_context(|| format!("{}: bad `tactx.normalization`", path.display()))?;
        let mut encoder = stable_ids(config.init_encoder(kind, device));
        load(&mut encoder, path)?;
        Ok(Self {
            kind,
            config,
            norm,
            encoder: encoder.valid(),
            latent_space: meta.get("tactx.latent_space").cloned(),
            device: device.clone(),
        })
    }

    /// An encoder held in memory (e.g. an untrained model's) with its architecture and
    /// normalization, as deployment would load it.
    pub fn from_parts(
        kind: SensorKind,
        config: ModelConfig,
        norm: Normalization,
        encoder: SensorEncoder,
        device: &Device,
    ) -> Self {
        Self {
            kind,
            config,
            norm,
            encoder,
            latent_space: None,
            device: device.clone(),
        }
    }

    /// Posterior means (the deterministic latent used downstream), one row per observation.
    /// An observation of another sensor is an error.
    pub fn encode(&self, obs: &[&Observation]) -> Result<Vec<Vec<f32>>> {
        if let Some(o) = obs.iter().find(|o| o.kind() != self.kind) {
            bail!(
                "the {} encoder was given a {} observation",
                self.kind.name(),
                o.kind().name()
            );
        }
        if obs.is_empty() {
            return Ok(Vec::new());
        }
        let x = inputs(
            self.kind,
            obs,
            &self.norm,
            self.config.daimon_resolution,
            &self.device,
        );
        let Posterior { mu, .. } = self.encoder.forward(x);
        Ok(rows(mu))
    }
}

/// A [n, d] tensor as rows.
pub fn rows(t: Tensor<2>) -> Vec<Vec<f32>> {
    let [_, d] = t.dims();
    let v: Vec<f32> = t.into_data().try_to_vec().expect("float tensor");
    v.chunks(d).map(<[f32]>::to_vec).collect()
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The smallest architecture of the ci shapes.
    pub(crate) fn tiny() -> ModelConfig {
        ModelConfig {
            feature_dim: 32,
            daimon_resolution: 28,
            daimon_stem: 4,
            daimon_widths: vec![4, 8],
            daimon_blocks: vec![1, 1],
            daimon_decoder: vec![4, 4],
            eflesh_hidden: vec![8],
            flexitac_widths: vec![4, 8],
            ..ModelConfig::default()
        }
    }

    fn norm() -> Normalization {
        Normalization {
            daimon_mean: [0.01, 0.0, 0.0],
            daimon_std: [0.02, 0.01, 0.01],
            eflesh_mean: [5.0; 15],
            eflesh_std: [100.0; 15],
            flexitac_mean: 0.1,
            flexitac_std: 0.2,
            frames: [1, 1, 1],
        }
    }

    fn eflesh(k: usize) -> Observation {
        Observation::EFlesh(sensor_models::EFleshObservation {
            field_ut: std::array::from_fn(|c| (c * 37 + k * 11) as f32 - 200.0),
        })
    }

    #[test]
    fn a_saved_model_loads_to_the_same_outputs_and_refuses_another_shape() {
        let dir = tempfile::tempdir().unwrap();
        let device = Device::flex();
        let cfg = tiny();
        device.seed(3);
        let model = cfg.init(&device);
        let path = dir.path().join("model.safetensors");
        save_model(&model, &cfg, &path).unwrap();
        let (back, got) = load_model(&path, Some(&cfg), &device).unwrap();
        assert_eq!(got, cfg);
        let x = Tensor::<4>::from_data(
            TensorData::new(
                (0..30).map(|v| v as f32 * 0.1).collect::<Vec<_>>(),
                [2, 15, 1, 1],
            ),
            &device,
        );
        let (a, b) = (
            model.branch(SensorKind::EFlesh).encoder.forward(x.clone()),
            back.branch(SensorKind::EFlesh).encoder.forward(x),
        );
        assert_eq!(rows(a.mu), rows(b.mu));
        // The same weights are the same bytes, whatever order the store's metadata map
        // takes (a fresh map, with a fresh hash seed, every save).
        let first = std::fs::read(&path).unwrap();
        for _ in 0..4 {
            save_model(&model, &cfg, &path).unwrap();
            assert!(std::fs::read(&path).unwrap() == first, "the bytes changed");
        }
        let other = ModelConfig {
            latent_dim: 8,
            ..tiny()
        };
        let e = load_model(&path, Some(&other), &device)
            .unwrap_err()
            .to_string();
        assert!(e.contains(&path.display().to_string()), "{e}");
    }

    #[test]
    fn a_deployed_encoder_encodes_its_sensor_alone_as_the_whole_model_does() {
        let dir = tempfile::tempdir().unwrap();
        let device = Device::flex();
        let cfg = tiny();
        device.seed(5);
        let model = cfg.init(&device);
        let path = dir.path().join("eflesh.safetensors");
        save_encoder(&model, SensorKind::EFlesh, &cfg, &norm(), "0123", &path).unwrap();
        let enc = DeployedEncoder::load(&path, SensorKind::EFlesh, &device).unwrap();
        assert_eq!(enc.norm, norm());
        let obs = [eflesh(0), eflesh(1), eflesh(2)];
        let refs: Vec<&Observation> = obs.iter().collect();
        let got = enc.encode(&refs).unwrap();
        let x = inputs(SensorKind::EFlesh, &refs, &norm(), 28, &device);
        let want = rows(model.branch(SensorKind::EFlesh).encoder.forward(x).mu);
        assert_eq!(got, want);
        // Another sensor's file, or another sensor's observations: one line each.
        let e = DeployedEncoder::load(&path, SensorKind::Daimon, &device)
            .unwrap_err()
            .to_string();
        assert!(e.contains("eflesh encoder"), "{e}");
        let ft = Observation::FlexiTac(sensor_models::FlexiTacObservation {
            raw: vec![0; 192],
            pressure: vec![0.0; 192],
        });
        let e = enc.encode(&[&ft]).unwrap_err().to_string();
        assert!(e.contains("flexitac observation"), "{e}");
        let e = load_model(&path, None, &device).unwrap_err().to_string();
        assert!(e.contains("whole model"), "{e}");
    }

    #[test]
    fn a_seeded_model_is_drawn_whole_and_saving_or_loading_draws_nothing() {
        use burn::tensor::Distribution;
        let dir = tempfile::tempdir().unwrap();
        let device = Device::flex();
        let cfg = tiny();
        let (a, b) = (
            dir.path().join("a.safetensors"),
            dir.path().join("b.safetensors"),
        );
        let model = crate::train::seeded_init(&device, 5, || cfg.init(&device));
        let draw = || {
            Tensor::<1>::random([16], Distribution::Normal(0.0, 1.0), &device)
                .into_data()
                .try_to_vec::<f32>()
                .unwrap()
        };
        let plain = crate::train::seeded(&device, 9, draw);
        // Another thread reseeding and drawing between these steps would shift nothing: the
        // model's parameters were drawn under the lock, and a model built to load a file into
        // is never drawn (burn's lazy parameters, `stable_ids` keeping them lazy).
        let around = crate::train::seeded(&device, 9, || {
            save_model(&model, &cfg, &a).unwrap();
            save_encoder(&model, SensorKind::EFlesh, &cfg, &norm(), "0123", &b).unwrap();
            load_model(&a, Some(&cfg), &device).unwrap();
            DeployedEncoder::load(&b, SensorKind::EFlesh, &device).unwrap();
            draw()
        });
        assert_eq!(
            plain, around,
            "a save or a load drew from the device's generator"
        );
        let again = crate::train::seeded_init(&device, 5, || cfg.init(&device));
        save_model(&again, &cfg, &b).unwrap();
        assert!(std::fs::read(&a).unwrap() == std::fs::read(&b).unwrap());
    }
}
