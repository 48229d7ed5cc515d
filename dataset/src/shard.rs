//! Writing and memory-mapping one trajectory's shard (layout in [`super::format`]).

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use safetensors::tensor::{Dtype, TensorView};

use sensor_models::observation::{DAIMON_SIZE, EFLESH_CHANNELS, FLEXITAC_COLS, FLEXITAC_ROWS};
use sensor_models::{EFleshObservation, FlexiTacObservation, Observation, SensorKind};

use super::DatasetError;
use super::format::{DAIMON_VALUES, decode_daimon, encode_daimon};

/// One trajectory's frames, both fingers' observations (as recorded) and labels.
#[derive(Debug, Clone)]
pub struct ShardData {
    /// Sensor on each finger (left, right).
    pub sensors: [SensorKind; 2],
    /// Seconds since the start, per frame.
    pub time: Vec<f64>,
    /// Pad opening (m), per frame.
    pub opening: Vec<f64>,
    /// Commanded grasp force (N), per frame.
    pub grasp_force: Vec<f64>,
    /// Left and right normal force (N), per frame.
    pub normal_force: Vec<[f64; 2]>,
    /// Indentor world pose, x y z qx qy qz qw, per frame.
    pub indentor_pose: Vec<[f64; 7]>,
    /// Left and right pad world poses, x y z qx qy qz qw, per frame.
    pub pad_poses: Vec<[[f64; 7]; 2]>,
    /// Contact-gate label, per frame.
    pub contact: Vec<bool>,
    /// Observations of the left and right finger, per frame.
    pub obs: [Vec<Observation>; 2],
    /// The dataset's identity ([`Origin::sha256`](crate::manifest::Origin::sha256), stored
    /// as the shard's metadata, so a resumed run never adopts a shard of other settings).
    pub config_sha256: String,
}

/// The fingers' column prefixes, left then right.
pub const SIDES: [&str; 2] = ["left", "right"];

fn f64_bytes<'a>(v: impl IntoIterator<Item = &'a f64>) -> Vec<u8> {
    v.into_iter().flat_map(|x| x.to_le_bytes()).collect()
}

pub fn f32_bytes<'a>(v: impl IntoIterator<Item = &'a f32>) -> Vec<u8> {
    v.into_iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// Serializes a shard: deterministic bytes for the same data (tensors sorted by the format).
pub fn serialize(d: &ShardData) -> Result<Vec<u8>, safetensors::SafeTensorError> {
    let n = d.time.len();
    let mut t: Vec<Column> = vec![
        ("time".into(), Dtype::F64, vec![n], f64_bytes(&d.time)),
        ("opening".into(), Dtype::F64, vec![n], f64_bytes(&d.opening)),
        (
            "grasp_force".into(),
            Dtype::F64,
            vec![n],
            f64_bytes(&d.grasp_force),
        ),
        (
            "normal_force".into(),
            Dtype::F64,
            vec![n, 2],
            f64_bytes(d.normal_force.iter().flatten()),
        ),
        (
            "indentor_pose".into(),
            Dtype::F64,
            vec![n, 7],
            f64_bytes(d.indentor_pose.iter().flatten()),
        ),
        (
            "pad_poses".into(),
            Dtype::F64,
            vec![n, 2, 7],
            f64_bytes(d.pad_poses.iter().flatten().flatten()),
        ),
        (
            "contact".into(),
            Dtype::U8,
            vec![n],
            d.contact.iter().map(|&c| c as u8).collect(),
        ),
    ];
    for (i, (side, obs)) in SIDES.iter().zip(&d.obs).enumerate() {
        t.extend(observation_columns(side, d.sensors[i], obs));
    }
    // One metadata key: its serialization cannot depend on map order.
    let meta = HashMap::from([("config_sha256".to_string(), d.config_sha256.clone())]);
    serialize_columns(&t, meta)
}

/// The columns of one finger's observations of sensor `kind`, named `{prefix}.{sensor}.*`
/// (encodings in [`super::format`]). Every writer of observations (dataset shards, task
/// episodes) encodes them here.
///
/// # Panics
/// If an observation is not of `kind`.
pub fn observation_columns(prefix: &str, kind: SensorKind, obs: &[Observation]) -> Vec<Column> {
    let side = prefix;
    let n = obs.len();
    let mut cols = Vec::new();
    match kind {
        SensorKind::Daimon => {
            let (mut q, mut s) = (
                Vec::with_capacity(n * DAIMON_VALUES),
                Vec::with_capacity(n * 3),
            );
            for o in obs {
                let Observation::Daimon(o) = o else {
                    panic!("not a Daimon observation")
                };
                let code = encode_daimon(o);
                q.extend(code.q.iter().map(|&v| v as u8));
                s.extend_from_slice(&code.scale);
            }
            cols.push((
                format!("{side}.daimon.image"),
                Dtype::I8,
                vec![n, DAIMON_SIZE, DAIMON_SIZE, 3],
                q,
            ));
            cols.push((
                format!("{side}.daimon.scale"),
                Dtype::F32,
                vec![n, 3],
                f32_bytes(&s),
            ));
        }
        SensorKind::EFlesh => {
            let v: Vec<u8> = obs
                .iter()
                .flat_map(|o| match o {
                    Observation::EFlesh(e) => f32_bytes(&e.field_ut),
                    _ => panic!("not an eFlesh observation"),
                })
                .collect();
            cols.push((
                format!("{side}.eflesh.field"),
                Dtype::F32,
                vec![n, EFLESH_CHANNELS],
                v,
            ));
        }
        SensorKind::FlexiTac => {
            let (mut p, mut r) = (Vec::new(), Vec::new());
            for o in obs {
                let Observation::FlexiTac(f) = o else {
                    panic!("not a FlexiTac observation")
                };
                p.extend(f32_bytes(&f.pressure));
                r.extend_from_slice(&f.raw);
            }
            cols.push((
                format!("{side}.flexitac.pressure"),
                Dtype::F32,
                vec![n, FLEXITAC_ROWS, FLEXITAC_COLS],
                p,
            ));
            cols.push((
                format!("{side}.flexitac.raw"),
                Dtype::U8,
                vec![n, FLEXITAC_ROWS, FLEXITAC_COLS],
                r,
            ));
        }
    }
    cols
}

/// One tensor of a safetensors file: name, dtype, shape, little-endian bytes.
pub type Column = (String, Dtype, Vec<usize>, Vec<u8>);

/// Serializes tensors given as [`Column`]s, with `meta` as the file's metadata.
pub fn serialize_columns(
    cols: &[Column],
    meta: HashMap<String, String>,
) -> Result<Vec<u8>, safetensors::SafeTensorError> {
    let views: Vec<(String, TensorView<'_>)> = cols
        .iter()
        .map(|(name, dt, shape, bytes)| {
            Ok((name.clone(), TensorView::new(*dt, shape.clone(), bytes)?))
        })
        .collect::<Result<_, safetensors::SafeTensorError>>()?;
    safetensors::serialize(views, Some(meta))
}

/// Serializes `d` and writes it to `path` atomically; returns the bytes written.
pub fn write_shard(path: &Path, d: &ShardData) -> Result<u64, DatasetError> {
    let out = |what: String| DatasetError::output(path.to_path_buf(), what);
    let bytes = serialize(d).map_err(|e| out(format!("cannot serialize: {e}")))?;
    crate::atomic::write(path, &bytes).map_err(|e| out(format!("cannot write: {e}")))?;
    Ok(bytes.len() as u64)
}

/// A memory-mapped safetensors file of named columns: the index of its tensors, typed
/// checks, and the decoding of a finger's observations. [`Shard`] and the demonstrations'
/// episode files read through it.
#[derive(Debug)]
pub struct Columns {
    path: PathBuf,
    map: memmap2::Mmap,
    /// name -> (dtype, shape, byte range in the map)
    index: HashMap<String, (Dtype, Vec<usize>, std::ops::Range<usize>)>,
    config_sha256: Option<String>,
}

impl Columns {
    /// Maps `path`, which its manifest says holds `bytes` bytes.
    pub fn open(path: &Path, bytes: u64) -> Result<Self, DatasetError> {
        let bad = |what: String| DatasetError::shard(path.to_path_buf(), what);
        let file = std::fs::File::open(path).map_err(|e| bad(format!("cannot open: {e}")))?;
        let len = file
            .metadata()
            .map_err(|e| bad(format!("cannot stat: {e}")))?
            .len();
        if len != bytes {
            return Err(bad(format!(
                "truncated or overwritten: {len} bytes, the manifest says {bytes}"
            )));
        }
        // SAFETY: the file is opened read-only; the dataset's files are written once (atomic
        // rename) and never modified in place.
        let map =
            unsafe { memmap2::Mmap::map(&file) }.map_err(|e| bad(format!("cannot map: {e}")))?;
        let st = safetensors::SafeTensors::deserialize(&map)
            .map_err(|e| bad(format!("not a valid safetensors file: {e}")))?;
        let (_, header) = safetensors::SafeTensors::read_metadata(&map)
            .map_err(|e| bad(format!("not a valid safetensors file: {e}")))?;
        let config_sha256 = header
            .metadata()
            .as_ref()
            .and_then(|m| m.get("config_sha256").cloned());
        let base = map.as_ptr() as usize;
        let mut index = HashMap::new();
        for (name, view) in st.tensors() {
            let start = view.data().as_ptr() as usize - base;
            index.insert(
                name,
                (
                    view.dtype(),
                    view.shape().to_vec(),
                    start..start + view.data().len(),
                ),
            );
        }
        Ok(Self {
            path: path.to_path_buf(),
            map,
            index,
            config_sha256,
        })
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// SHA-256 of the preset that wrote the file (its metadata).
    pub fn config_sha256(&self) -> Option<&str> {
        self.config_sha256.as_deref()
    }

    /// Checks that tensor `name` exists with `dtype` and `shape`.
    pub fn expect(&self, name: &str, dtype: Dtype, shape: &[usize]) -> Result<(), DatasetError> {
        match self.index.get(name) {
            Some((d, s, _)) if *d == dtype && s == shape => Ok(()),
            Some((d, s, _)) => Err(DatasetError::shard(
                self.path.clone(),
                format!("tensor `{name}`: expected {dtype:?} {shape:?}, found {d:?} {s:?}"),
            )),
            None => Err(DatasetError::shard(
                self.path.clone(),
                format!("tensor `{name}` is missing"),
            )),
        }
    }

    /// The shape of tensor `name`, if present.
    pub fn shape(&self, name: &str) -> Option<&[usize]> {
        self.index.get(name).map(|(_, s, _)| s.as_slice())
    }

    /// Checks the columns of `n` frames of a `kind` finger named `side` (`left`, `right`).
    pub fn expect_observations(
        &self,
        side: &str,
        kind: SensorKind,
        n: usize,
    ) -> Result<(), DatasetError> {
        match kind {
            SensorKind::Daimon => {
                self.expect(
                    &format!("{side}.daimon.image"),
                    Dtype::I8,
                    &[n, DAIMON_SIZE, DAIMON_SIZE, 3],
                )?;
                self.expect(&format!("{side}.daimon.scale"), Dtype::F32, &[n, 3])
            }
            SensorKind::EFlesh => self.expect(
                &format!("{side}.eflesh.field"),
                Dtype::F32,
                &[n, EFLESH_CHANNELS],
            ),
            SensorKind::FlexiTac => {
                self.expect(
                    &format!("{side}.flexitac.pressure"),
                    Dtype::F32,
                    &[n, FLEXITAC_ROWS, FLEXITAC_COLS],
                )?;
                self.expect(
                    &format!("{side}.flexitac.raw"),
                    Dtype::U8,
                    &[n, FLEXITAC_ROWS, FLEXITAC_COLS],
                )
            }
        }
    }

    /// The raw bytes of tensor `name` (checked present by the caller).
    pub fn bytes(&self, name: &str) -> &[u8] {
        &self.map[self.index[name].2.clone()]
    }

    /// `count` float32 values of tensor `name` from element `from`.
    pub fn f32s(&self, name: &str, from: usize, count: usize) -> Vec<f32> {
        self.bytes(name)[4 * from..4 * (from + count)]
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
            .collect()
    }

    /// A float64 tensor, flattened.
    pub fn f64s(&self, name: &str) -> Vec<f64> {
        self.bytes(name)
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect()
    }

    /// The observation of the `kind` finger named `side` at `frame`, as recorded (its
    /// columns checked by [`Self::expect_observations`]).
    pub fn observation(&self, side: &str, kind: SensorKind, frame: usize) -> Observation {
        let s = side;
        match kind {
            SensorKind::Daimon => {
                let q: Vec<i8> = self.bytes(&format!("{s}.daimon.image"))
                    [frame * DAIMON_VALUES..(frame + 1) * DAIMON_VALUES]
                    .iter()
                    .map(|&b| b as i8)
                    .collect();
                let sc = self.f32s(&format!("{s}.daimon.scale"), 3 * frame, 3);
                Observation::Daimon(decode_daimon(&q, [sc[0], sc[1], sc[2]]))
            }
            SensorKind::EFlesh => {
                let v = self.f32s(
                    &format!("{s}.eflesh.field"),
                    EFLESH_CHANNELS * frame,
                    EFLESH_CHANNELS,
                );
                Observation::EFlesh(EFleshObservation {
                    field_ut: v.try_into().unwrap(),
                })
            }
            SensorKind::FlexiTac => {
                let k = FLEXITAC_ROWS * FLEXITAC_COLS;
                let pressure = self.f32s(&format!("{s}.flexitac.pressure"), k * frame, k);
                let raw =
                    self.bytes(&format!("{s}.flexitac.raw"))[k * frame..k * (frame + 1)].to_vec();
                Observation::FlexiTac(FlexiTacObservation { raw, pressure })
            }
        }
    }
}

/// A memory-mapped shard.
#[derive(Debug)]
pub struct Shard {
    columns: Columns,
    frames: usize,
    sensors: [SensorKind; 2],
}

impl Shard {
    /// Maps `path`, which the manifest says holds `frames` frames of `sensors` in `bytes` bytes.
    pub fn open(
        path: &Path,
        frames: usize,
        sensors: [SensorKind; 2],
        bytes: u64,
    ) -> Result<Self, DatasetError> {
        let shard = Self {
            columns: Columns::open(path, bytes)?,
            frames,
            sensors,
        };
        shard.check()?;
        Ok(shard)
    }

    fn check(&self) -> Result<(), DatasetError> {
        let n = self.frames;
        let c = &self.columns;
        c.expect("time", Dtype::F64, &[n])?;
        c.expect("opening", Dtype::F64, &[n])?;
        c.expect("grasp_force", Dtype::F64, &[n])?;
        c.expect("contact", Dtype::U8, &[n])?;
        c.expect("normal_force", Dtype::F64, &[n, 2])?;
        c.expect("indentor_pose", Dtype::F64, &[n, 7])?;
        c.expect("pad_poses", Dtype::F64, &[n, 2, 7])?;
        for (side, kind) in SIDES.iter().zip(self.sensors) {
            c.expect_observations(side, kind, n)?;
        }
        Ok(())
    }

    /// SHA-256 of the preset that produced the shard (its metadata).
    pub fn config_sha256(&self) -> Option<&str> {
        self.columns.config_sha256()
    }

    /// Frames in the shard.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Contact-gate labels.
    pub fn contact(&self) -> Vec<bool> {
        self.columns
            .bytes("contact")
            .iter()
            .map(|&b| b != 0)
            .collect()
    }

    /// Timestamps (s).
    pub fn time(&self) -> Vec<f64> {
        self.f64s("time")
    }

    /// A float64 tensor, flattened (`time`, `opening`, `grasp_force`, `normal_force`,
    /// `indentor_pose`, `pad_poses`).
    pub fn f64s(&self, name: &str) -> Vec<f64> {
        self.columns.f64s(name)
    }

    /// The observation of finger `side` (0 left, 1 right) at `frame`, as recorded.
    pub fn observation(&self, side: usize, frame: usize) -> Observation {
        self.columns
            .observation(SIDES[side], self.sensors[side], frame)
    }
}
