//! What an ACT policy reads, from a demonstrations folder in training and from the
//! harness's step in deployment: the first 8 state and action dimensions normalized with
//! the training demos' statistics, the cameras ImageNet-normalized, and each finger's
//! tactile input of the variant ([`Tactile`]).

use anyhow::{Context, Result, bail};
use dataset::episodes::{Demos, EpisodeFile, PADDED};
use rand::Rng;
use sensor_models::daimon::DaimonParams;
use sensor_models::{Observation, SensorKind};
use serde::{Deserialize, Serialize};

use super::contact::ContactDetector;
use super::variant::{Variant, raw_vector};
use crate::train::checkpoint::DeployedEncoder;

/// The state and action dimensions ACT reads: 7 joint positions and the gripper.
pub const ARM_DIM: usize = 8;

/// ImageNet's per-channel mean and standard deviation (RGB), as torchvision's.
pub const IMAGENET_MEAN: [f32; 3] = [0.485, 0.456, 0.406];
/// See [`IMAGENET_MEAN`].
pub const IMAGENET_STD: [f32; 3] = [0.229, 0.224, 0.225];

/// Per-dimension mean and standard deviation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Stats {
    /// Means.
    pub mean: Vec<f32>,
    /// Standard deviations, floored.
    pub std: Vec<f32>,
}

impl Stats {
    /// The statistics of `rows` (each of the same width), the deviations floored at `floor`.
    pub fn of<'a>(rows: impl Iterator<Item = &'a [f32]> + Clone, floor: f64) -> Result<Self> {
        let mut n = 0usize;
        let mut sum: Vec<f64> = Vec::new();
        for r in rows.clone() {
            if sum.is_empty() {
                sum = vec![0.0; r.len()];
            }
            for (s, &v) in sum.iter_mut().zip(r) {
                *s += v as f64;
            }
            n += 1;
        }
        if n == 0 {
            bail!("no frames to take statistics of");
        }
        let mean: Vec<f64> = sum.iter().map(|s| s / n as f64).collect();
        let mut var = vec![0.0f64; mean.len()];
        for r in rows {
            for ((v, &x), m) in var.iter_mut().zip(r).zip(&mean) {
                *v += (x as f64 - m).powi(2);
            }
        }
        Ok(Self {
            mean: mean.iter().map(|&m| m as f32).collect(),
            std: var
                .iter()
                .map(|v| ((v / n as f64).sqrt().max(floor)) as f32)
                .collect(),
        })
    }

    /// (x - mean) / std.
    pub fn normalize(&self, x: &[f32]) -> Vec<f32> {
        x.iter()
            .zip(self.mean.iter().zip(&self.std))
            .map(|(&v, (m, s))| (v - m) / s)
            .collect()
    }

    /// x * std + mean.
    pub fn denormalize(&self, x: &[f32]) -> Vec<f32> {
        x.iter()
            .zip(self.mean.iter().zip(&self.std))
            .map(|(&v, (m, s))| v * s + m)
            .collect()
    }
}

/// Everything the policy normalizes with, saved in its checkpoint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolicyNorm {
    /// State (the first 8 dimensions).
    pub state: Stats,
    /// Action (the first 8 dimensions).
    pub action: Stats,
    /// The per-finger tactile vectors (raw eFlesh / FlexiTac and TactX latents; both fingers
    /// pooled); `None` for the other variants.
    pub tactile: Option<Stats>,
}

/// An RGB frame (height x width x 3 bytes) as a [3, height, width] ImageNet-normalized
/// tensor's values.
pub fn imagenet_chw(rgb: &[u8], h: usize, w: usize) -> Vec<f32> {
    let mut out = vec![0.0f32; 3 * h * w];
    for (p, px) in rgb.chunks_exact(3).enumerate() {
        for c in 0..3 {
            out[c * h * w + p] = (px[c] as f32 / 255.0 - IMAGENET_MEAN[c]) / IMAGENET_STD[c];
        }
    }
    out
}

/// An RGB frame resized by area averaging: every destination pixel is the mean of the
/// source pixels whose top-left corners fall inside it (the nearest one if none does).
pub fn resize_rgb(src: &[u8], [sh, sw]: [usize; 2], [dh, dw]: [usize; 2]) -> Vec<u8> {
    if [sh, sw] == [dh, dw] {
        return src.to_vec();
    }
    let span = |d: usize, dn: usize, sn: usize| {
        let a = (d * sn).div_ceil(dn);
        let b = ((d + 1) * sn).div_ceil(dn).min(sn);
        if a < b {
            a..b
        } else {
            let c = ((2 * d + 1) * sn / (2 * dn)).min(sn - 1);
            c..c + 1
        }
    };
    let mut out = vec![0u8; dh * dw * 3];
    for y in 0..dh {
        let ys = span(y, dh, sh);
        for x in 0..dw {
            let xs = span(x, dw, sw);
            let mut acc = [0u32; 3];
            for sy in ys.clone() {
                for sx in xs.clone() {
                    let k = (sy * sw + sx) * 3;
                    for c in 0..3 {
                        acc[c] += src[k + c] as u32;
                    }
                }
            }
            let n = (ys.len() * xs.len()) as u32;
            for c in 0..3 {
                out[(y * dw + x) * 3 + c] = ((acc[c] + n / 2) / n) as u8;
            }
        }
    }
    out
}

/// How a finger's observation becomes the policy's tactile input.
#[derive(Debug)]
pub enum Tactile {
    /// Vision-only.
    None,
    /// The raw eFlesh or FlexiTac vector.
    Raw(SensorKind),
    /// The raw Daimon composite, resized to `size` (height, width).
    Composite {
        /// The Daimon model's parameters (the composite's full scales).
        params: DaimonParams,
        /// Height and width given to the tactile backbone.
        size: [usize; 2],
    },
    /// The posterior mean of a frozen TactX encoder.
    Latent(Box<DeployedEncoder>),
    /// The contact bit.
    Contact(ContactDetector),
}

impl Tactile {
    /// The sensor it reads, if any.
    pub fn sensor(&self) -> Option<SensorKind> {
        match self {
            Tactile::None => None,
            Tactile::Raw(k) => Some(*k),
            Tactile::Composite { .. } => Some(SensorKind::Daimon),
            Tactile::Latent(e) => Some(e.kind),
            Tactile::Contact(d) => Some(d.sensor),
        }
    }

    /// The variant it serves.
    pub fn variant(&self) -> Variant {
        match self {
            Tactile::None => Variant::Vision,
            Tactile::Raw(_) | Tactile::Composite { .. } => Variant::Raw,
            Tactile::Latent(_) => Variant::Tactx,
            Tactile::Contact(_) => Variant::Contact,
        }
    }

    /// Each observation's vector (un-normalized), or `None` when the input is not a vector.
    pub fn vectors(&self, obs: &[&Observation]) -> Result<Option<Vec<Vec<f32>>>> {
        if let Some(k) = self.sensor()
            && let Some(o) = obs.iter().find(|o| o.kind() != k)
        {
            bail!(
                "the policy reads {} observations, it was given a {} one",
                k.name(),
                o.kind().name()
            );
        }
        Ok(match self {
            Tactile::None | Tactile::Composite { .. } => None,
            Tactile::Raw(_) => Some(
                obs.iter()
                    .map(|o| raw_vector(o).expect("checked"))
                    .collect(),
            ),
            Tactile::Latent(e) => Some(e.encode(obs)?),
            Tactile::Contact(d) => Some(
                obs.iter()
                    .map(|o| Ok(vec![f32::from(u8::from(d.bit(o)?))]))
                    .collect::<Result<_>>()?,
            ),
        })
    }

    /// The composite image (height x width x 3 bytes at `size`) of a Daimon observation,
    /// for the raw-Daimon variant.
    pub fn image(&self, obs: &Observation) -> Option<Vec<u8>> {
        let (Tactile::Composite { params, size }, Observation::Daimon(d)) = (self, obs) else {
            return None;
        };
        let (h, w) = sensor_models::daimon::COMPOSITE_SHAPE;
        let full = sensor_models::daimon::composite(d, params);
        Some(resize_rgb(&full, [h, w], *size))
    }
}

/// One demonstration, as training reads it.
#[derive(Debug)]
pub struct DemoEpisode {
    /// The mapped file (images and observations are read from it on demand).
    pub file: EpisodeFile,
    /// The first 8 state dimensions, normalized, per step.
    pub state: Vec<[f32; ARM_DIM]>,
    /// The first 8 action dimensions, normalized, per step.
    pub action: Vec<[f32; ARM_DIM]>,
    /// Both fingers' tactile vectors, normalized, per step (vector variants only).
    pub tactile: Vec<[Vec<f32>; 2]>,
}

/// The first 8 dimensions of each padded row.
fn arm_rows(padded: &[f32]) -> impl Iterator<Item = &[f32]> + Clone {
    padded.chunks_exact(PADDED).map(|r| &r[..ARM_DIM])
}

fn first8(v: &[f32], step: usize) -> [f32; ARM_DIM] {
    v[step * PADDED..step * PADDED + ARM_DIM]
        .try_into()
        .unwrap()
}

/// The training demonstrations of one policy.
#[derive(Debug)]
pub struct TrainingSet {
    /// The folder.
    pub demos: Demos,
    /// The episodes trained on.
    pub episodes: Vec<DemoEpisode>,
    /// Their statistics.
    pub norm: PolicyNorm,
    /// Camera names, heights and widths.
    pub cameras: Vec<(String, usize, usize)>,
}

impl TrainingSet {
    /// Reads the demos of `dir` a policy trains on: successful episodes (all with
    /// `include_failed`), observed through the variant's sensor.
    pub fn open(
        dir: &std::path::Path,
        tactile: &Tactile,
        include_failed: bool,
        std_floor: f64,
    ) -> Result<Self> {
        let demos = Demos::open(dir)?;
        let m = &demos.manifest;
        if let Some(k) = tactile.sensor()
            && !m.sensors.contains(&k)
        {
            bail!(
                "{}: the demonstrations were not observed through {} (they hold {})",
                dir.display(),
                k.name(),
                m.sensors
                    .iter()
                    .map(|s| s.name())
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
        if m.cameras.is_empty() {
            bail!(
                "{}: the demonstrations hold no camera images",
                dir.display()
            );
        }
        let cameras: Vec<(String, usize, usize)> = m
            .cameras
            .iter()
            .map(|c| (c.name.clone(), c.height as usize, c.width as usize))
            .collect();
        if cameras
            .windows(2)
            .any(|w| (w[0].1, w[0].2) != (w[1].1, w[1].2))
        {
            bail!(
                "{}: the cameras were rendered at different sizes; ACT stacks them, so they \
                 must share one",
                dir.display()
            );
        }
        let mut files = Vec::new();
        for (k, e) in m.episodes.iter().enumerate() {
            if e.success || include_failed {
                files.push(demos.episode(k)?);
            }
        }
        if files.is_empty() {
            bail!(
                "{}: no successful demonstration to train on ({} episodes, all failed)",
                dir.display(),
                m.episodes.len()
            );
        }
        let state = Stats::of(files.iter().flat_map(|f| arm_rows(&f.state)), std_floor)?;
        let action = Stats::of(files.iter().flat_map(|f| arm_rows(&f.action)), std_floor)?;
        // Tactile vectors, un-normalized, per episode and step.
        let mut raw: Vec<Vec<[Vec<f32>; 2]>> = Vec::new();
        for f in &files {
            let mut per_side: [Vec<Vec<f32>>; 2] = [Vec::new(), Vec::new()];
            if let Some(k) = tactile.sensor() {
                for (side, out) in per_side.iter_mut().enumerate() {
                    for start in (0..f.steps).step_by(256) {
                        let obs: Vec<Observation> = (start..(start + 256).min(f.steps))
                            .map(|t| f.observation(k, side, t))
                            .collect();
                        let refs: Vec<&Observation> = obs.iter().collect();
                        if let Some(v) = tactile.vectors(&refs)? {
                            out.extend(v);
                        }
                    }
                }
            }
            let [l, r] = per_side;
            raw.push(l.into_iter().zip(r).map(|(a, b)| [a, b]).collect());
        }
        let normalize_tactile = matches!(tactile, Tactile::Raw(_) | Tactile::Latent(_));
        let tstats = if normalize_tactile {
            let rows = raw
                .iter()
                .flatten()
                .flat_map(|[a, b]| [a.as_slice(), b.as_slice()]);
            Some(Stats::of(rows, std_floor).context("tactile statistics")?)
        } else {
            None
        };
        let episodes = files
            .into_iter()
            .zip(raw)
            .map(|(file, raw)| {
                let n = file.steps;
                let tactile = raw
                    .into_iter()
                    .map(|[a, b]| match &tstats {
                        Some(s) => [s.normalize(&a), s.normalize(&b)],
                        None => [a, b],
                    })
                    .collect();
                DemoEpisode {
                    state: (0..n)
                        .map(|t| norm8(&state, first8(&file.state, t)))
                        .collect(),
                    action: (0..n)
                        .map(|t| norm8(&action, first8(&file.action, t)))
                        .collect(),
                    tactile,
                    file,
                }
            })
            .collect();
        Ok(Self {
            demos,
            episodes,
            norm: PolicyNorm {
                state,
                action,
                tactile: tstats,
            },
            cameras,
        })
    }

    /// Control steps in all episodes trained on.
    pub fn steps(&self) -> usize {
        self.episodes.iter().map(|e| e.file.steps).sum()
    }

    /// A batch of `batch` training samples: each an episode drawn uniformly and a start step
    /// uniformly within it; the target is the `chunk` actions from that step on, padded past
    /// the episode's end (as ACT's loader).
    pub fn sample(
        &self,
        rng: &mut impl Rng,
        batch: usize,
        chunk: usize,
        tactile: &Tactile,
    ) -> HostBatch {
        let mut b = HostBatch::default();
        for _ in 0..batch {
            let e = &self.episodes[rng.random_range(0..self.episodes.len())];
            let t = rng.random_range(0..e.file.steps);
            for (name, h, w) in &self.cameras {
                let frame = e.file.image(name, t).expect("checked when opened");
                b.images.extend(imagenet_chw(frame, *h, *w));
            }
            b.state.extend_from_slice(&e.state[t]);
            for k in 0..chunk {
                match e.action.get(t + k) {
                    Some(a) => {
                        b.actions.extend_from_slice(a);
                        b.valid.push(1.0);
                    }
                    None => {
                        b.actions.extend_from_slice(&[0.0; ARM_DIM]);
                        b.valid.push(0.0);
                    }
                }
            }
            if let Some([l, r]) = e.tactile.get(t) {
                b.tactile.extend_from_slice(l);
                b.tactile.extend_from_slice(r);
            }
            if let Tactile::Composite { size, .. } = tactile {
                for side in 0..2 {
                    let obs = e.file.observation(SensorKind::Daimon, side, t);
                    let img = tactile.image(&obs).expect("a Daimon composite");
                    b.tactile_images
                        .extend(imagenet_chw(&img, size[0], size[1]));
                }
            }
            b.len += 1;
        }
        b
    }
}

fn norm8(s: &Stats, v: [f32; ARM_DIM]) -> [f32; ARM_DIM] {
    s.normalize(&v).try_into().unwrap()
}

/// A batch's values on the host, before they become tensors.
#[derive(Debug, Clone, Default)]
pub struct HostBatch {
    /// Samples.
    pub len: usize,
    /// [len, cameras, 3, h, w].
    pub images: Vec<f32>,
    /// [len, 8].
    pub state: Vec<f32>,
    /// [len, chunk, 8].
    pub actions: Vec<f32>,
    /// [len, chunk]: 1 for a real action, 0 for padding.
    pub valid: Vec<f32>,
    /// [len, 2, dim] (vector variants).
    pub tactile: Vec<f32>,
    /// [len, 2, 3, h, w] (raw Daimon).
    pub tactile_images: Vec<f32>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statistics_floor_and_invert() {
        let rows: Vec<Vec<f32>> = vec![vec![1.0, 5.0], vec![3.0, 5.0]];
        let s = Stats::of(rows.iter().map(|r| r.as_slice()), 1e-2).unwrap();
        assert_eq!(s.mean, vec![2.0, 5.0]);
        assert_eq!(s.std, vec![1.0, 0.01]);
        let z = s.normalize(&[3.0, 5.02]);
        assert!(
            (z[0] - 1.0).abs() < 1e-6 && (z[1] - 2.0).abs() < 1e-3,
            "{z:?}"
        );
        let back = s.denormalize(&s.normalize(&[0.5, 4.0]));
        assert!((back[0] - 0.5).abs() < 1e-6 && (back[1] - 4.0).abs() < 1e-4);
    }

    #[test]
    fn imagenet_layout_and_values() {
        // One 1 x 2 image: a white and a black pixel.
        let v = imagenet_chw(&[255, 255, 255, 0, 0, 0], 1, 2);
        assert_eq!(v.len(), 6);
        assert!((v[0] - (1.0 - 0.485) / 0.229).abs() < 1e-6);
        assert!((v[1] - (-0.485 / 0.229)).abs() < 1e-6);
        assert!((v[2] - (1.0 - 0.456) / 0.224).abs() < 1e-6);
    }

    #[test]
    fn area_resize_averages_blocks() {
        // 2 x 4 -> 1 x 2: each output pixel the mean of a 2 x 2 block.
        let src: Vec<u8> = [0u8, 10, 20, 30, 40, 50, 60, 70]
            .iter()
            .flat_map(|&v| [v, v, v])
            .collect();
        let out = resize_rgb(&src, [2, 4], [1, 2]);
        assert_eq!(out, vec![25, 25, 25, 45, 45, 45]);
        assert_eq!(resize_rgb(&src, [2, 4], [2, 4]), src);
        // Upsampling repeats the nearest pixel.
        assert_eq!(
            resize_rgb(&[9, 8, 7], [1, 1], [2, 1]),
            vec![9, 8, 7, 9, 8, 7]
        );
    }
}
