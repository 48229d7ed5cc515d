//! `tactx export-torch`: a finished run's three encoders in PyTorch's naming and layout, so
//! policies trained in PyTorch can use them (`python/tactx_torch.py` defines the modules).
//!
//! Each sensor gets `<sensor>.safetensors` (a `state_dict` that `load_state_dict(strict=True)`
//! accepts: Linear weights [out, in], BatchNorm `weight`/`bias`/`running_mean`/`running_var`/
//! `num_batches_tracked`, no enum variant names in the keys; metadata `tactx` =
//! `{"format": "tactx-torch/1", "sensor": ...}`) and `<sensor>.json` (the
//! architecture, the input normalization exactly as tactx applies it, the source run and the
//! sha256 of the encoder file it came from); `manifest.json` lists them and is written last.
//! The layout is described in `docs/export-torch.md`.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use burn::nn::BatchNormConfig;
use burn::store::{BurnToPyTorchAdapter, ModuleSnapshot, SafetensorsStore};
use dataset::writer::sha256_hex;
use safetensors::tensor::Dtype;
use sensor_models::SensorKind;
use sensor_models::observation::{DAIMON_SIZE, EFLESH_CHANNELS, FLEXITAC_COLS, FLEXITAC_ROWS};
use serde_json::{Value, json};

use super::checkpoint::DeployedEncoder;
use super::data::{Normalization, sensor_index};
use super::encode::load_encoders;
use super::model::ModelConfig;
use super::trainer::RunDir;
use crate::dataset::shard::{Column, serialize_columns};

/// `format` of every file of an export (in the weights' `tactx` metadata too).
pub const EXPORT_FORMAT: &str = "tactx-torch/1";

/// One entry of a PyTorch `state_dict`: its key and shape.
pub type StateEntry = (String, Vec<usize>);

/// The `state_dict` keys and shapes of `kind`'s encoder under `config`, as the module of
/// `python/tactx_torch.py` registers them (the order is registration order). Mirrors
/// [`super::model`] layer for layer; the export is checked against it.
pub fn state_dict_entries(config: &ModelConfig, kind: SensorKind) -> Vec<StateEntry> {
    let mut s = Entries(Vec::new());
    match kind {
        SensorKind::Daimon => {
            s.conv("backbone.stem", 3, config.daimon_stem, 7);
            s.bn("backbone.stem_bn", config.daimon_stem);
            let (mut cin, mut k) = (config.daimon_stem, 0);
            for (stage, (&w, &n)) in config
                .daimon_widths
                .iter()
                .zip(&config.daimon_blocks)
                .enumerate()
            {
                for b in 0..n {
                    let stride = if stage > 0 && b == 0 { 2 } else { 1 };
                    s.block(&format!("backbone.blocks.{k}"), cin, w, stride);
                    (cin, k) = (w, k + 1);
                }
            }
            if cin != config.feature_dim {
                s.linear("backbone.proj", cin, config.feature_dim);
            }
        }
        SensorKind::EFlesh => {
            let mut dims = vec![EFLESH_CHANNELS];
            dims.extend_from_slice(&config.eflesh_hidden);
            dims.push(config.feature_dim);
            for (k, w) in dims.windows(2).enumerate() {
                s.linear(&format!("backbone.layers.{k}"), w[0], w[1]);
            }
        }
        SensorKind::FlexiTac => {
            let w0 = config.flexitac_widths[0];
            s.conv("backbone.stem", 1, w0, 3);
            s.bn("backbone.stem_bn", w0);
            let mut cin = w0;
            for (k, &w) in config.flexitac_widths.iter().enumerate() {
                s.block(
                    &format!("backbone.blocks.{k}"),
                    cin,
                    w,
                    if k == 0 { 1 } else { 2 },
                );
                cin = w;
            }
            s.linear("backbone.proj", cin, config.feature_dim);
        }
    }
    s.linear("head.fc1", config.feature_dim, config.feature_dim);
    s.linear("head.fc2", config.feature_dim, 2 * config.latent_dim);
    s.0
}

struct Entries(Vec<StateEntry>);

impl Entries {
    fn push(&mut self, key: String, shape: Vec<usize>) {
        self.0.push((key, shape));
    }
    fn conv(&mut self, p: &str, cin: usize, cout: usize, k: usize) {
        self.push(format!("{p}.weight"), vec![cout, cin, k, k]);
    }
    fn bn(&mut self, p: &str, c: usize) {
        for name in ["weight", "bias", "running_mean", "running_var"] {
            self.push(format!("{p}.{name}"), vec![c]);
        }
        self.push(format!("{p}.num_batches_tracked"), vec![]);
    }
    fn linear(&mut self, p: &str, i: usize, o: usize) {
        self.push(format!("{p}.weight"), vec![o, i]);
        self.push(format!("{p}.bias"), vec![o]);
    }
    fn block(&mut self, p: &str, cin: usize, cout: usize, stride: usize) {
        self.conv(&format!("{p}.conv1"), cin, cout, 3);
        self.bn(&format!("{p}.bn1"), cout);
        self.conv(&format!("{p}.conv2"), cout, cout, 3);
        self.bn(&format!("{p}.bn2"), cout);
        if stride != 1 || cin != cout {
            self.conv(&format!("{p}.downsample.conv"), cin, cout, 1);
            self.bn(&format!("{p}.downsample.bn"), cout);
        }
    }
}

/// The encoder's tensors in PyTorch's naming and layout, through burn-store's
/// [`BurnToPyTorchAdapter`] (Linear weights transposed, BatchNorm gamma/beta renamed) with
/// the enum variant names left out of the keys, plus the `num_batches_tracked` counters
/// PyTorch's BatchNorm holds (0: burn does not count batches; PyTorch reads it only with
/// `momentum=None`). Checked against [`state_dict_entries`].
pub fn pytorch_tensors(enc: &DeployedEncoder) -> Result<Vec<Column>> {
    let who = format!("{} encoder", enc.kind.name());
    let mut store = SafetensorsStore::from_bytes(None)
        .with_to_adapter(BurnToPyTorchAdapter)
        .skip_enum_variants(true);
    enc.encoder
        .save_into(&mut store)
        .map_err(|e| anyhow::anyhow!("{who}: cannot convert: {e}"))?;
    let bytes = store
        .get_bytes()
        .map_err(|e| anyhow::anyhow!("{who}: cannot convert: {e}"))?;
    let st = safetensors::SafeTensors::deserialize(&bytes)?;
    let mut have: HashMap<String, safetensors::tensor::TensorView<'_>> =
        st.tensors().into_iter().collect();
    let mut cols = Vec::new();
    for (key, shape) in state_dict_entries(&enc.config, enc.kind) {
        if key.ends_with(".num_batches_tracked") {
            cols.push((key, Dtype::I64, vec![], 0i64.to_le_bytes().to_vec()));
            continue;
        }
        let Some(t) = have.remove(&key) else {
            bail!("{who}: burn-store wrote no `{key}`");
        };
        if t.dtype() != Dtype::F32 || t.shape() != shape {
            let (dt, got) = (t.dtype(), t.shape());
            bail!("{who}: `{key}` is {dt:?} {got:?}, PyTorch expects F32 {shape:?}");
        }
        cols.push((key, Dtype::F32, shape, t.data().to_vec()));
    }
    if let Some(extra) = have.keys().min() {
        bail!("{who}: unexpected tensor `{extra}` (not in the PyTorch module)");
    }
    Ok(cols)
}

/// The ModelConfig fields `kind`'s encoder is built from (named as in [`ModelConfig`]).
fn model_fields(c: &ModelConfig, kind: SensorKind) -> Value {
    let mut v = json!({ "latent_dim": c.latent_dim, "feature_dim": c.feature_dim });
    let extra = match kind {
        SensorKind::Daimon => json!({
            "daimon_resolution": c.daimon_resolution,
            "daimon_stem": c.daimon_stem,
            "daimon_widths": c.daimon_widths,
            "daimon_blocks": c.daimon_blocks,
        }),
        SensorKind::EFlesh => json!({ "eflesh_hidden": c.eflesh_hidden }),
        SensorKind::FlexiTac => json!({ "flexitac_widths": c.flexitac_widths }),
    };
    if let (Value::Object(a), Value::Object(b)) = (&mut v, extra) {
        a.extend(b);
    }
    v
}

/// The input normalization of `kind` as tactx applies it ([`super::data::normalized`]):
/// the raw observation (`raw_shape`, the right finger's after the dataset's load-time
/// rotation) area-averaged by `area_average` (Daimon only), put channels first as `shape`,
/// then `(x - mean[c]) / std[c]` along the channel axis (axis 0 of `shape`).
pub fn input_spec(kind: SensorKind, c: &ModelConfig, n: &Normalization) -> Value {
    let (raw_shape, raw_layout, area, shape, mean, std): (Vec<usize>, &str, usize, _, _, _) =
        match kind {
            SensorKind::Daimon => (
                vec![DAIMON_SIZE, DAIMON_SIZE, 3],
                "height, width, channel (depth, shear x, shear y; mm)",
                DAIMON_SIZE / c.daimon_resolution,
                vec![3, c.daimon_resolution, c.daimon_resolution],
                n.daimon_mean.to_vec(),
                n.daimon_std.to_vec(),
            ),
            SensorKind::EFlesh => (
                vec![EFLESH_CHANNELS],
                "channel (5 magnetometers x (bx, by, bz); uT)",
                1,
                vec![EFLESH_CHANNELS],
                n.eflesh_mean.to_vec(),
                n.eflesh_std.to_vec(),
            ),
            SensorKind::FlexiTac => (
                vec![FLEXITAC_ROWS, FLEXITAC_COLS],
                "row, column (processed pressure in [0, 1])",
                1,
                vec![1, FLEXITAC_ROWS, FLEXITAC_COLS],
                vec![n.flexitac_mean],
                vec![n.flexitac_std],
            ),
        };
    json!({
        "raw_shape": raw_shape,
        "raw_layout": raw_layout,
        "area_average": area,
        "shape": shape,
        "mean": mean,
        "std": std,
        "statistics_frames": n.frames[sensor_index(kind)],
        "rule": "x = channels_first(area_average(raw)); x[c] = (x[c] - mean[c]) / std[c]",
    })
}

/// What [`export_run`] wrote for one sensor.
#[derive(Debug, Clone)]
pub struct SensorExport {
    /// The sensor.
    pub kind: SensorKind,
    /// `DIR/<sensor>.safetensors`.
    pub weights: PathBuf,
    /// `DIR/<sensor>.json`.
    pub config: PathBuf,
    /// Tensors in the state dict.
    pub tensors: usize,
}

fn write(path: &Path, bytes: &[u8]) -> Result<()> {
    crate::dataset::atomic::write(path, bytes)
        .with_context(|| format!("{}: cannot write", path.display()))
}

/// Exports the three encoders of the finished run `run` into `out` (created; files of an
/// earlier export there are replaced, each atomically, `manifest.json` last).
pub fn export_run(run: &Path, out: &Path) -> Result<Vec<SensorExport>> {
    let rd = RunDir(run.to_path_buf());
    if !run.is_dir() {
        bail!("{}: not a run folder (no such folder)", run.display());
    }
    if !rd.run_json().is_file() {
        bail!(
            "{}: not a run folder (no run.json; `tactx train --out` writes one)",
            run.display()
        );
    }
    for kind in SensorKind::ALL {
        let p = rd.encoder(kind);
        if !p.is_file() {
            bail!(
                "{}: missing: the run has no {} encoder (`tactx train` writes encoders/ when it \
                 finishes)",
                p.display(),
                kind.name()
            );
        }
    }
    if out.exists() && !out.is_dir() {
        bail!("{}: exists and is not a folder", out.display());
    }
    std::fs::create_dir_all(out).with_context(|| format!("{}: cannot create", out.display()))?;
    let source = std::fs::canonicalize(run).unwrap_or_else(|_| run.to_path_buf());
    let encoders = load_encoders(run, &burn::tensor::Device::flex())?;
    let bn = BatchNormConfig::new(1);
    let mut done = Vec::new();
    let mut listed = Vec::new();
    for enc in &encoders {
        let name = enc.kind.name();
        let enc_path = rd.encoder(enc.kind);
        let enc_bytes = std::fs::read(&enc_path)
            .with_context(|| format!("{}: cannot read", enc_path.display()))?;
        let cols = pytorch_tensors(enc)?;
        // One metadata key (a JSON object): the file's bytes cannot depend on the order of a
        // hash map, so the same run always exports to the same bytes.
        let tag = json!({ "format": EXPORT_FORMAT, "sensor": name });
        let meta = HashMap::from([("tactx".to_string(), tag.to_string())]);
        let bytes = serialize_columns(&cols, meta)?;
        let weights = out.join(format!("{name}.safetensors"));
        write(&weights, &bytes)?;
        let info = json!({
            "format": EXPORT_FORMAT,
            "sensor": name,
            "weights": format!("{name}.safetensors"),
            "weights_sha256": sha256_hex(&bytes),
            "latent_dim": enc.config.latent_dim,
            "latent_space": enc.latent_space,
            "model": model_fields(&enc.config, enc.kind),
            "batch_norm": { "eps": bn.epsilon, "momentum": bn.momentum },
            "input": input_spec(enc.kind, &enc.config, &enc.norm),
            "output": "head output [batch, 2 * latent_dim]: mu = [:, :latent_dim], \
                       log_var = [:, latent_dim:]; tactx uses mu as the latent",
            "source": {
                "run": source.display().to_string(),
                "encoder": format!("encoders/{name}.safetensors"),
                "encoder_sha256": sha256_hex(&enc_bytes),
                "tactx_version": env!("CARGO_PKG_VERSION"),
            },
        });
        let config = out.join(format!("{name}.json"));
        write(&config, serde_json::to_string_pretty(&info)?.as_bytes())?;
        listed.push(json!({
            "sensor": name,
            "weights": format!("{name}.safetensors"),
            "weights_sha256": sha256_hex(&bytes),
            "config": format!("{name}.json"),
            "tensors": cols.len(),
        }));
        done.push(SensorExport {
            kind: enc.kind,
            weights,
            config,
            tensors: cols.len(),
        });
    }
    let manifest = json!({
        "format": EXPORT_FORMAT,
        "source_run": source.display().to_string(),
        "tactx_version": env!("CARGO_PKG_VERSION"),
        "latent_dim": encoders[0].config.latent_dim,
        "latent_space": encoders[0].latent_space,
        "sensors": listed,
    });
    write(
        &out.join("manifest.json"),
        serde_json::to_string_pretty(&manifest)?.as_bytes(),
    )?;
    Ok(done)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::train::checkpoint::tests::tiny;

    fn norm() -> Normalization {
        Normalization {
            daimon_mean: [0.01, 0.0, 0.0],
            daimon_std: [0.02, 0.01, 0.01],
            eflesh_mean: [5.0; 15],
            eflesh_std: [100.0; 15],
            flexitac_mean: 0.1,
            flexitac_std: 0.2,
            frames: [1, 2, 3],
        }
    }

    #[test]
    fn every_encoder_converts_to_exactly_the_pytorch_state_dict() {
        let device = burn::tensor::Device::flex();
        // The ci shapes (a Daimon projection), and a last width equal to the feature (none).
        let same = ModelConfig {
            daimon_widths: vec![4, 32],
            ..tiny()
        };
        for cfg in [tiny(), same] {
            let model = cfg.init(&device);
            for kind in SensorKind::ALL {
                let enc = DeployedEncoder::from_parts(
                    kind,
                    cfg.clone(),
                    norm(),
                    model.branch(kind).encoder.clone(),
                    &device,
                );
                let cols = pytorch_tensors(&enc).unwrap();
                let got: Vec<StateEntry> =
                    cols.iter().map(|c| (c.0.clone(), c.2.clone())).collect();
                assert_eq!(got, state_dict_entries(&cfg, kind), "{kind}");
                for (k, _) in &got {
                    assert!(!k.contains("Daimon") && !k.contains("gamma"), "{k}");
                }
            }
        }
        let keys = |c: &ModelConfig| state_dict_entries(c, SensorKind::Daimon);
        assert!(keys(&tiny()).iter().any(|k| k.0 == "backbone.proj.weight"));
        let same = ModelConfig {
            daimon_widths: vec![4, 32],
            ..tiny()
        };
        assert!(!keys(&same).iter().any(|k| k.0.starts_with("backbone.proj")));
    }
}
