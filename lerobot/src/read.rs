//! The exported features and one episode's columns, read from its safetensors file.

use std::path::Path;

use safetensors::SafeTensors;
use safetensors::tensor::Dtype;
use serde_json::{Value, json};

use dataset::episodes::{CameraEntry, EpisodeEntry, PADDED};
use sensor_models::SensorKind;
use sensor_models::observation::{DAIMON_SIZE, EFLESH_CHANNELS, FLEXITAC_COLS, FLEXITAC_ROWS};

use crate::{ExportError, STATE_DIM};

/// How a feature is stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// float32 values.
    F32,
    /// int64 values.
    I64,
    /// An RGB frame, PNG in the parquet.
    Image,
}

/// One exported feature.
#[derive(Debug, Clone)]
pub struct Feature {
    /// Its key (column name).
    pub key: String,
    /// Its storage.
    pub kind: Kind,
    /// Its shape per frame (`[1]` for a scalar, `[H, W, 3]` for an image).
    pub shape: Vec<usize>,
    /// `info.json`'s `names`.
    pub names: Value,
    /// `info.json`'s `info`, if any.
    pub info: Option<Value>,
}

impl Feature {
    pub(crate) fn new(key: &str, kind: Kind, shape: Vec<usize>, names: Value) -> Self {
        Self {
            key: key.into(),
            kind,
            shape,
            names,
            info: None,
        }
    }

    /// Values per frame.
    pub fn width(&self) -> usize {
        self.shape.iter().product()
    }

    /// `info.json`'s entry.
    pub fn to_json(&self) -> Value {
        let dtype = match self.kind {
            Kind::F32 => "float32",
            Kind::I64 => "int64",
            Kind::Image => "image",
        };
        let mut v = json!({"dtype": dtype, "shape": self.shape, "names": self.names});
        if let Some(info) = &self.info {
            v["info"] = info.clone();
        }
        v
    }
}

/// One episode's values of one feature, frames first.
#[derive(Debug, Clone)]
pub enum Column {
    /// `T x width` floats.
    F32(Vec<f32>),
    /// `T` integers.
    I64(Vec<i64>),
    /// `T` RGB frames of `width x height x 3` bytes.
    Image(Vec<Vec<u8>>),
}

/// The features of an export, in column order, and where each comes from.
#[derive(Debug, Clone)]
pub struct Layout {
    /// The features.
    pub features: Vec<Feature>,
    sensor: SensorKind,
    cameras: Vec<CameraEntry>,
    daimon_resolution: usize,
}

/// The index columns LeRobot adds to every dataset (`DEFAULT_FEATURES` in
/// `lerobot/utils/constants.py`), after the recorded ones.
pub const INDEX_KEYS: [&str; 4] = ["frame_index", "episode_index", "index", "task_index"];

impl Layout {
    /// The features of `sensor` with `cameras`.
    pub fn new(sensor: SensorKind, cameras: &[CameraEntry], daimon_resolution: usize) -> Self {
        let joints: Vec<String> = (1..=7)
            .map(|j| format!("joint{j}"))
            .chain(["gripper".to_string()])
            .collect();
        let mut f = vec![
            Feature::new(
                "observation.state",
                Kind::F32,
                vec![STATE_DIM],
                json!(joints),
            ),
            Feature::new("action", Kind::F32, vec![STATE_DIM], json!(joints)),
        ];
        for c in cameras {
            f.push(Feature::new(
                &format!("observation.images.{}", c.name),
                Kind::Image,
                vec![c.height as usize, c.width as usize, 3],
                json!(["height", "width", "channels"]),
            ));
        }
        let (shape, names, unit) = match sensor {
            SensorKind::EFlesh => {
                let names: Vec<String> = (0..EFLESH_CHANNELS)
                    .map(|k| format!("{}{}", ["x", "y", "z"][k % 3], k / 3))
                    .collect();
                (vec![EFLESH_CHANNELS], json!(names), "uT")
            }
            SensorKind::FlexiTac => (
                vec![FLEXITAC_ROWS, FLEXITAC_COLS],
                json!(["row", "col"]),
                "pressure in [0, 1]",
            ),
            SensorKind::Daimon => (
                vec![daimon_resolution, daimon_resolution, 3],
                json!(["height", "width", "channels"]),
                "mm (depth, shear x, shear y)",
            ),
        };
        for side in ["left", "right"] {
            let mut t = Feature::new(
                &format!("observation.tactile.{side}"),
                Kind::F32,
                shape.clone(),
                names.clone(),
            );
            t.info = Some(json!({"sensor": sensor.name(), "finger": side, "unit": unit}));
            f.push(t);
        }
        f.push(Feature::new("timestamp", Kind::F32, vec![1], Value::Null));
        for k in INDEX_KEYS {
            f.push(Feature::new(k, Kind::I64, vec![1], Value::Null));
        }
        Self {
            features: f,
            sensor,
            cameras: cameras.to_vec(),
            daimon_resolution,
        }
    }

    /// Reads episode `entry` of `dir` as the recorded columns (every feature before
    /// `frame_index`), checking its size against the manifest, its preset and every tensor's
    /// dtype and shape.
    pub fn read_episode(
        &self,
        dir: &Path,
        entry: &EpisodeEntry,
        config_sha256: &str,
    ) -> Result<Vec<Column>, ExportError> {
        let path = dir.join(&entry.file);
        let bad = |what: String| ExportError::input(&path, what);
        let bytes = std::fs::read(&path).map_err(|e| bad(format!("cannot read: {e}")))?;
        if bytes.len() as u64 != entry.bytes {
            return Err(bad(format!(
                "is {} bytes, demos.json says {}: truncated or replaced",
                bytes.len(),
                entry.bytes
            )));
        }
        let (_, meta) = SafeTensors::read_metadata(&bytes)
            .map_err(|e| bad(format!("not a safetensors file: {e}")))?;
        let sha = meta
            .metadata()
            .as_ref()
            .and_then(|m| m.get("config_sha256"));
        if sha.map(String::as_str) != Some(config_sha256) {
            return Err(bad(
                "was written with other settings than demos.json's".into()
            ));
        }
        let st = SafeTensors::deserialize(&bytes)
            .map_err(|e| bad(format!("not a safetensors file: {e}")))?;
        let n = entry.steps;
        let get = |name: &str, dtype: Dtype, shape: &[usize]| -> Result<&[u8], ExportError> {
            let t = st
                .tensor(name)
                .map_err(|_| bad(format!("has no tensor \"{name}\"")))?;
            if t.dtype() != dtype || t.shape() != shape {
                return Err(bad(format!(
                    "tensor \"{name}\" is {:?} {:?}, expected {dtype:?} {shape:?}",
                    t.dtype(),
                    t.shape()
                )));
            }
            Ok(t.data())
        };
        let f32s = |b: &[u8]| -> Vec<f32> {
            b.chunks_exact(4)
                .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                .collect()
        };
        let first8 = |name: &str| -> Result<Column, ExportError> {
            let v = f32s(get(name, Dtype::F32, &[n, PADDED])?);
            Ok(Column::F32(
                v.chunks_exact(PADDED)
                    .flat_map(|row| row[..STATE_DIM].iter().copied())
                    .collect(),
            ))
        };
        let mut cols = vec![first8("state")?, first8("action")?];
        for c in &self.cameras {
            let (h, w) = (c.height as usize, c.width as usize);
            let name = format!("images.{}", c.name);
            let b = get(&name, Dtype::U8, &[n, h, w, 3])?;
            let frames = if n == 0 {
                Vec::new()
            } else {
                b.chunks_exact(h * w * 3).map(<[u8]>::to_vec).collect()
            };
            cols.push(Column::Image(frames));
        }
        for side in ["left", "right"] {
            let s = self.sensor.name();
            let v = match self.sensor {
                SensorKind::EFlesh => f32s(get(
                    &format!("{side}.{s}.field"),
                    Dtype::F32,
                    &[n, EFLESH_CHANNELS],
                )?),
                SensorKind::FlexiTac => f32s(get(
                    &format!("{side}.{s}.pressure"),
                    Dtype::F32,
                    &[n, FLEXITAC_ROWS, FLEXITAC_COLS],
                )?),
                SensorKind::Daimon => {
                    let d = DAIMON_SIZE;
                    let q = get(&format!("{side}.{s}.image"), Dtype::I8, &[n, d, d, 3])?;
                    let scale = f32s(get(&format!("{side}.{s}.scale"), Dtype::F32, &[n, 3])?);
                    daimon_maps(q, &scale, self.daimon_resolution)
                }
            };
            cols.push(Column::F32(v));
        }
        let time = get("time", Dtype::F64, &[n])?;
        cols.push(Column::F32(
            time.chunks_exact(8)
                .map(|c| f64::from_le_bytes(c.try_into().unwrap()) as f32)
                .collect(),
        ));
        Ok(cols)
    }
}

/// Decodes stored Daimon frames (`q * scale`, mm) and averages `f x f` blocks, `f = 224 /
/// r`, to `r x r x 3` maps, frames first.
fn daimon_maps(q: &[u8], scale: &[f32], r: usize) -> Vec<f32> {
    let d = DAIMON_SIZE;
    let f = d / r;
    let inv = 1.0 / (f * f) as f32;
    let mut out = vec![0.0f32; scale.len() / 3 * r * r * 3];
    for (t, frame) in q.chunks_exact(d * d * 3).enumerate() {
        let s = &scale[3 * t..3 * t + 3];
        let map = &mut out[t * r * r * 3..(t + 1) * r * r * 3];
        for (k, &v) in frame.iter().enumerate() {
            let (pix, c) = (k / 3, k % 3);
            let (y, x) = (pix / d, pix % d);
            map[((y / f) * r + x / f) * 3 + c] += (v as i8) as f32 * s[c];
        }
        if f > 1 {
            map.iter_mut().for_each(|v| *v *= inv);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn daimon_maps_decode_and_average_blocks() {
        let d = DAIMON_SIZE;
        // Channel 0 is 2 everywhere, channel 1 is 1 on even columns and 0 on odd, channel 2
        // is -1; scales 0.5, 2, 3.
        let q: Vec<u8> = (0..d * d * 3)
            .map(|k| match k % 3 {
                0 => 2u8,
                1 => u8::from((k / 3) % 2 == 0),
                _ => (-1i8) as u8,
            })
            .collect();
        let full = daimon_maps(&q, &[0.5, 2.0, 3.0], d);
        assert_eq!(&full[..6], &[1.0, 2.0, -3.0, 1.0, 0.0, -3.0]);
        let half = daimon_maps(&q, &[0.5, 2.0, 3.0], d / 2);
        assert_eq!(half.len(), (d / 2) * (d / 2) * 3);
        assert_eq!(&half[..3], &[1.0, 1.0, -3.0]);
    }
}
