//! Training data from a dataset folder written by `tactx generate`: the contact-gated frames
//! of each pair dataset, the episode-level split of the manifest, the load-time rotation, and
//! the input normalization computed on the training split.

use std::path::Path;

use anyhow::{Result, bail};
use burn::prelude::*;
use rayon::prelude::*;
use sensor_models::observation::{DAIMON_SIZE, EFLESH_CHANNELS, FLEXITAC_COLS, FLEXITAC_ROWS};
use sensor_models::{Observation, SensorKind};
use serde::{Deserialize, Serialize};

use crate::dataset::manifest::{Dataset, Split};
use crate::dataset::pairing::PairDataset;
use crate::dataset::shard::Shard;

/// One frame of one trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FrameRef {
    /// Index into the manifest's trajectories.
    pub trajectory: usize,
    /// Frame index within it.
    pub frame: usize,
}

/// The gated frames of one pair dataset, by split.
#[derive(Debug, Clone)]
pub struct PairFrames {
    /// Which pair dataset.
    pub pair: PairDataset,
    /// Training frames, in manifest order.
    pub train: Vec<FrameRef>,
    /// Validation frames, in manifest order.
    pub val: Vec<FrameRef>,
}

impl PairFrames {
    /// The training trajectories (manifest indices), in order, each once.
    pub fn train_trajectories(&self) -> Vec<usize> {
        let mut ids: Vec<usize> = self.train.iter().map(|f| f.trajectory).collect();
        ids.dedup();
        ids
    }

    /// The frames of `split`.
    pub fn split(&self, split: Split) -> &[FrameRef] {
        match split {
            Split::Train => &self.train,
            Split::Val => &self.val,
        }
    }
}

/// Per-channel affine normalization of every sensor's input, `(x - mean) / std`, computed
/// on the training split and stored with the model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Normalization {
    /// Daimon depth, shear x, shear y (mm).
    pub daimon_mean: [f32; 3],
    /// Daimon standard deviations (mm).
    pub daimon_std: [f32; 3],
    /// eFlesh, per channel (uT).
    pub eflesh_mean: [f32; EFLESH_CHANNELS],
    /// eFlesh standard deviations (uT).
    pub eflesh_std: [f32; EFLESH_CHANNELS],
    /// FlexiTac processed pressure (one value for the whole grid).
    pub flexitac_mean: f32,
    /// FlexiTac standard deviation.
    pub flexitac_std: f32,
    /// Frames the statistics were computed on, per sensor (D, E, F).
    pub frames: [usize; 3],
}

/// Running sums for a mean and standard deviation.
#[derive(Default, Clone, Copy)]
struct Moments {
    n: f64,
    sum: f64,
    sq: f64,
}

impl Moments {
    fn add(&mut self, v: f64) {
        self.n += 1.0;
        self.sum += v;
        self.sq += v * v;
    }
    fn merge(mut self, o: Moments) -> Moments {
        self.n += o.n;
        self.sum += o.sum;
        self.sq += o.sq;
        self
    }
    fn mean_std(&self) -> (f32, f32) {
        let mean = self.sum / self.n.max(1.0);
        let var = (self.sq / self.n.max(1.0) - mean * mean).max(0.0);
        // A channel that never varies (e.g. no contact at all) keeps unit scale.
        let std = if var.sqrt() > 1e-9 { var.sqrt() } else { 1.0 };
        (mean as f32, std as f32)
    }
}

/// An opened dataset with its shards mapped, ready to assemble batches.
pub struct TrainData {
    /// The dataset.
    pub dataset: Dataset,
    shards: Vec<Shard>,
    /// Gated frames of each selected pair dataset, in the order asked for.
    pub pairs: Vec<PairFrames>,
    /// Daimon input side (px) after area averaging.
    pub daimon_resolution: usize,
}

impl TrainData {
    /// Opens `dir`, maps every shard of the selected pair datasets and collects their gated
    /// frames. A selected pair dataset with fewer than two frames in a split is an error.
    pub fn open(dir: &Path, pairs: &[PairDataset], daimon_resolution: usize) -> Result<Self> {
        let dataset = Dataset::open(dir)?;
        if daimon_resolution == 0 || !DAIMON_SIZE.is_multiple_of(daimon_resolution) {
            bail!("Daimon resolution {daimon_resolution} does not divide {DAIMON_SIZE}");
        }
        let shards = (0..dataset.manifest.trajectories.len())
            .into_par_iter()
            .map(|k| dataset.shard(k))
            .collect::<Result<Vec<_>, _>>()?;
        let mut out = Vec::new();
        for &pair in pairs {
            let mut f = PairFrames {
                pair,
                train: Vec::new(),
                val: Vec::new(),
            };
            for (k, t) in dataset.manifest.trajectories.iter().enumerate() {
                if t.pair != pair {
                    continue;
                }
                let list = match t.split {
                    Split::Train => &mut f.train,
                    Split::Val => &mut f.val,
                };
                list.extend(t.contact.iter().enumerate().filter(|(_, c)| **c != 0).map(
                    |(frame, _)| FrameRef {
                        trajectory: k,
                        frame,
                    },
                ));
            }
            for split in [Split::Train, Split::Val] {
                if f.split(split).len() < 2 {
                    bail!(
                        "{}: pair dataset {} has {} contact frames in its {:?} split; training \
                         needs at least 2 (generate more trajectories or drop the pair)",
                        dir.display(),
                        pair.name(),
                        f.split(split).len(),
                        split
                    );
                }
            }
            out.push(f);
        }
        Ok(Self {
            dataset,
            shards,
            pairs: out,
            daimon_resolution,
        })
    }

    /// The batch each selected pair dataset contributes to a step (`batch`, or all its
    /// training frames when it has fewer), and the steps of one pass over the largest.
    pub fn step_plan(&self, batch: usize) -> (Vec<usize>, usize) {
        let sizes: Vec<usize> = self
            .pairs
            .iter()
            .map(|p| batch.min(p.train.len()))
            .collect();
        let steps = self
            .pairs
            .iter()
            .zip(&sizes)
            .map(|(p, &b)| p.train.len() / b)
            .max()
            .unwrap_or(1);
        (sizes, steps)
    }

    /// Keeps the training frames of at most `n` training trajectories of each pair dataset,
    /// evenly spaced over the manifest's order (so every mounting and object stays
    /// represented); validation is untouched. A pair dataset left with fewer than two
    /// training frames is an error.
    pub fn limit_train_trajectories(&mut self, n: usize) -> Result<()> {
        for p in &mut self.pairs {
            let ids = p.train_trajectories();
            if ids.len() <= n {
                continue;
            }
            let keep: std::collections::HashSet<usize> =
                (0..n).map(|k| ids[k * ids.len() / n]).collect();
            p.train.retain(|f| keep.contains(&f.trajectory));
            if p.train.len() < 2 {
                bail!(
                    "pair dataset {}: {n} training trajectories hold {} contact frames; training \
                     needs at least 2",
                    p.pair.name(),
                    p.train.len()
                );
            }
        }
        Ok(())
    }

    /// The two aligned observations of a frame, in the pair dataset's sensor order
    /// ([`PairDataset::sensors`]), whichever finger each sensor was on.
    pub fn observations(&self, pair: PairDataset, f: FrameRef) -> [Observation; 2] {
        let t = &self.dataset.manifest.trajectories[f.trajectory];
        let [l, r] = self
            .dataset
            .aligned_pair(&self.shards[f.trajectory], f.frame);
        if t.left == pair.sensors()[0] {
            [l, r]
        } else {
            [r, l]
        }
    }

    /// One sensor's observation of a frame.
    pub fn observation(&self, kind: SensorKind, pair: PairDataset, f: FrameRef) -> Observation {
        let [a, b] = self.observations(pair, f);
        if a.kind() == kind { a } else { b }
    }

    /// Normalization statistics over the training frames of the selected pairs: every sensor
    /// from every pair dataset it appears in, at most `max_frames` evenly spaced frames each.
    pub fn normalization(&self, max_frames: usize) -> Normalization {
        let mut per_sensor: [Vec<(PairDataset, FrameRef)>; 3] = Default::default();
        for p in &self.pairs {
            for kind in p.pair.sensors() {
                per_sensor[sensor_index(kind)].extend(p.train.iter().map(|f| (p.pair, *f)));
            }
        }
        let pick = |v: &Vec<(PairDataset, FrameRef)>| -> Vec<(PairDataset, FrameRef)> {
            if v.len() <= max_frames {
                return v.clone();
            }
            (0..max_frames)
                .map(|k| v[k * v.len() / max_frames])
                .collect()
        };
        let mut n = Normalization {
            daimon_mean: [0.0; 3],
            daimon_std: [1.0; 3],
            eflesh_mean: [0.0; EFLESH_CHANNELS],
            eflesh_std: [1.0; EFLESH_CHANNELS],
            flexitac_mean: 0.0,
            flexitac_std: 1.0,
            frames: [0; 3],
        };
        for kind in SensorKind::ALL {
            let frames = pick(&per_sensor[sensor_index(kind)]);
            n.frames[sensor_index(kind)] = frames.len();
            let channels = match kind {
                SensorKind::Daimon => 3,
                SensorKind::EFlesh => EFLESH_CHANNELS,
                SensorKind::FlexiTac => 1,
            };
            let m = frames
                .par_iter()
                .map(|&(pair, f)| {
                    let mut m = vec![Moments::default(); channels];
                    match self.observation(kind, pair, f) {
                        Observation::Daimon(d) => {
                            let img = self.daimon_pixels(&d.image);
                            let plane = img.len() / 3;
                            for (k, v) in img.iter().enumerate() {
                                m[k / plane].add(*v as f64);
                            }
                        }
                        Observation::EFlesh(e) => {
                            for (k, v) in e.field_ut.iter().enumerate() {
                                m[k].add(*v as f64);
                            }
                        }
                        Observation::FlexiTac(t) => {
                            for v in &t.pressure {
                                m[0].add(*v as f64);
                            }
                        }
                    }
                    m
                })
                // Collected in frame order and summed sequentially: the same statistics to
                // the last bit whatever the thread count or scheduling.
                .collect::<Vec<_>>()
                .into_iter()
                .fold(vec![Moments::default(); channels], |a, b| {
                    a.into_iter().zip(b).map(|(x, y)| x.merge(y)).collect()
                });
            for (c, mc) in m.iter().enumerate() {
                let (mean, std) = mc.mean_std();
                match kind {
                    SensorKind::Daimon => {
                        n.daimon_mean[c] = mean;
                        n.daimon_std[c] = std;
                    }
                    SensorKind::EFlesh => {
                        n.eflesh_mean[c] = mean;
                        n.eflesh_std[c] = std;
                    }
                    SensorKind::FlexiTac => {
                        n.flexitac_mean = mean;
                        n.flexitac_std = std;
                    }
                }
            }
        }
        n
    }

    /// The Daimon image (224 x 224 x 3, channels last) area-averaged to the training
    /// resolution, channels first.
    fn daimon_pixels(&self, image: &[f32]) -> Vec<f32> {
        daimon_chw(image, self.daimon_resolution)
    }

    /// A batch of one pair dataset's frames as the two normalized input tensors, in the pair
    /// dataset's sensor order.
    pub fn batch(
        &self,
        pair: PairDataset,
        frames: &[FrameRef],
        norm: &Normalization,
        device: &Device,
    ) -> [Tensor<4>; 2] {
        self.batch_data(pair, frames, norm)
            .map(|x| Tensor::from_data(x, device))
    }

    /// [`TrainData::batch`] before it is put on a device: host data, which another thread can
    /// prepare while the device steps (the trainer loads the next step's batches so).
    pub fn batch_data(
        &self,
        pair: PairDataset,
        frames: &[FrameRef],
        norm: &Normalization,
    ) -> [TensorData; 2] {
        let obs: Vec<[Observation; 2]> = frames
            .par_iter()
            .map(|f| self.observations(pair, *f))
            .collect();
        let sensors = pair.sensors();
        [0, 1].map(|side| {
            let items: Vec<&Observation> = obs.iter().map(|o| &o[side]).collect();
            inputs_data(sensors[side], &items, norm, self.daimon_resolution)
        })
    }
}

/// Index of a sensor in D, E, F order.
pub fn sensor_index(kind: SensorKind) -> usize {
    match kind {
        SensorKind::Daimon => 0,
        SensorKind::EFlesh => 1,
        SensorKind::FlexiTac => 2,
    }
}

/// The Daimon image (channels last, 224 px) area-averaged by `224 / resolution`, channels
/// first.
pub fn daimon_chw(image: &[f32], resolution: usize) -> Vec<f32> {
    let f = DAIMON_SIZE / resolution;
    let mut out = vec![0f32; 3 * resolution * resolution];
    let scale = 1.0 / (f * f) as f32;
    for y in 0..DAIMON_SIZE {
        let oy = y / f;
        for x in 0..DAIMON_SIZE {
            let ox = x / f;
            let px = &image[(y * DAIMON_SIZE + x) * 3..][..3];
            for c in 0..3 {
                out[(c * resolution + oy) * resolution + ox] += px[c] * scale;
            }
        }
    }
    out
}

/// Normalized input tensor of a batch of observations of one sensor, shaped
/// [batch, ...] as [`super::model::ModelConfig::input_shape`] (eFlesh as [batch, 15, 1, 1]).
pub fn inputs(
    kind: SensorKind,
    items: &[&Observation],
    norm: &Normalization,
    daimon_resolution: usize,
    device: &Device,
) -> Tensor<4> {
    Tensor::from_data(inputs_data(kind, items, norm, daimon_resolution), device)
}

/// [`inputs`] as host data.
pub fn inputs_data(
    kind: SensorKind,
    items: &[&Observation],
    norm: &Normalization,
    daimon_resolution: usize,
) -> TensorData {
    let per: Vec<Vec<f32>> = items
        .par_iter()
        .map(|o| normalized(kind, o, norm, daimon_resolution))
        .collect();
    let shape = match kind {
        SensorKind::Daimon => [items.len(), 3, daimon_resolution, daimon_resolution],
        SensorKind::EFlesh => [items.len(), EFLESH_CHANNELS, 1, 1],
        SensorKind::FlexiTac => [items.len(), 1, FLEXITAC_ROWS, FLEXITAC_COLS],
    };
    let flat: Vec<f32> = per.into_iter().flatten().collect();
    TensorData::new(flat, shape)
}

/// One observation normalized, flattened in tensor order. Panics if `o` is not of `kind`
/// (a programming error: the pairing decides the kinds).
pub fn normalized(
    kind: SensorKind,
    o: &Observation,
    norm: &Normalization,
    daimon_resolution: usize,
) -> Vec<f32> {
    match (kind, o) {
        (SensorKind::Daimon, Observation::Daimon(d)) => {
            let mut v = daimon_chw(&d.image, daimon_resolution);
            let plane = v.len() / 3;
            for (k, x) in v.iter_mut().enumerate() {
                let c = k / plane;
                *x = (*x - norm.daimon_mean[c]) / norm.daimon_std[c];
            }
            v
        }
        (SensorKind::EFlesh, Observation::EFlesh(e)) => e
            .field_ut
            .iter()
            .enumerate()
            .map(|(c, x)| (x - norm.eflesh_mean[c]) / norm.eflesh_std[c])
            .collect(),
        (SensorKind::FlexiTac, Observation::FlexiTac(t)) => t
            .pressure
            .iter()
            .map(|x| (x - norm.flexitac_mean) / norm.flexitac_std)
            .collect(),
        (k, o) => panic!("expected a {k} observation, got {}", o.kind()),
    }
}

/// Reads a normalization file written beside a checkpoint.
pub fn read_normalization(path: &Path) -> Result<Normalization> {
    super::read_json(path)
}
