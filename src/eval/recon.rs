//! Self- and cross-reconstruction from the shared latent (the paper's Section 4.3).
//!
//! For a target contact of sensor A in the validation split, self-reconstruction decodes
//! A's own latent with A's decoder. Cross-reconstruction from sensor B does not use the
//! paired observation: it retrieves the validation latent of B most cosine-similar to A's
//! latent and decodes that with A's decoder. Errors are mean absolute differences in the
//! normalized input space the model was trained in (the L1 of the objective); the examples
//! for the figure are in physical units.

use std::collections::HashMap;

use anyhow::Result;
use burn::prelude::*;
use sensor_models::SensorKind;
use serde::{Deserialize, Serialize};

use super::metrics::{VAL, contact_rows, nearest_by_cosine, row};
use crate::dataset::pairing::PairDataset;
use crate::train::checkpoint::rows;
use crate::train::data::{FrameRef, Normalization, TrainData, normalized, sensor_index};
use crate::train::encode::Latents;
use crate::train::model::TactxModel;

/// One decoded or observed signal, in physical units, laid out as an image.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SignalImage {
    /// Width (px).
    pub width: usize,
    /// Height (px).
    pub height: usize,
    /// Planes (Daimon depth, shear x, shear y; one otherwise).
    pub channels: usize,
    /// Values, plane-major then row-major.
    pub values: Vec<f32>,
    /// Unit of the values.
    pub unit: String,
}

/// One target contact: its ground truth and its reconstructions from each sensor's latent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReconExample {
    /// Object name.
    pub object: String,
    /// Target sensor code (0 Daimon, 1 eFlesh, 2 FlexiTac).
    pub sensor: u8,
    /// Trajectory id and frame of the target contact.
    pub trajectory: u64,
    /// Frame index.
    pub frame: u32,
    /// The observation.
    pub truth: SignalImage,
    /// `from[b]`: decoded by the target's decoder from sensor b's latent (b = target: its own;
    /// otherwise the nearest validation latent of b). None where b has no validation latents.
    pub from: [Option<SignalImage>; 3],
}

/// Reconstruction errors over every validation contact.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReconScores {
    /// `l1[a][b]`: mean absolute error of target sensor a decoded from sensor b's latent
    /// (b = a: self-reconstruction; otherwise from the nearest latent of b), normalized units.
    pub l1: [[Option<f64>; 3]; 3],
    /// Mean of the diagonal.
    pub mean_self: Option<f64>,
    /// Mean of the off-diagonal entries.
    pub mean_cross: Option<f64>,
    /// Target rows scored per sensor.
    pub rows: [usize; 3],
    /// The same error for a decoder that always outputs the training mean (zero in the
    /// normalized space), per target sensor: the bar a reconstruction has to clear.
    pub mean_predictor: [Option<f64>; 3],
    /// Mean of `mean_predictor` over the sensors.
    pub mean_predictor_mean: Option<f64>,
}

/// Everything reconstruction gives for one model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Reconstruction {
    /// Errors over the validation split.
    pub scores: ReconScores,
    /// Figure examples, object by object, target sensor by target sensor.
    pub examples: Vec<ReconExample>,
    /// Objects asked for that have no validation contact of some sensor.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub missing: Vec<String>,
}

const BATCH: usize = 256;

fn kind_of(code: u8) -> SensorKind {
    SensorKind::ALL
        .into_iter()
        .find(|k| sensor_index(*k) == code as usize)
        .expect("sensor code")
}

fn pair_of(code: u8) -> PairDataset {
    PairDataset::ALL[code as usize]
}

/// Decodes latents with sensor `kind`'s decoder, in batches; one flat normalized row each.
fn decode(model: &TactxModel, kind: SensorKind, z: &[&[f32]], device: &Device) -> Vec<Vec<f32>> {
    let mut out = Vec::with_capacity(z.len());
    for chunk in z.chunks(BATCH) {
        let d = chunk[0].len();
        let flat: Vec<f32> = chunk.iter().flat_map(|r| r.iter().copied()).collect();
        let t = Tensor::<2>::from_data(TensorData::new(flat, [chunk.len(), d]), device);
        out.extend(rows(
            model.branch(kind).decoder.forward(t).flatten::<2>(1, 3),
        ));
    }
    out
}

/// Normalized inputs of latent rows (their sensors' observations), flat.
fn targets(
    data: &TrainData,
    l: &Latents,
    rows: &[usize],
    index: &HashMap<u64, usize>,
    norm: &Normalization,
) -> Vec<Vec<f32>> {
    rows.iter()
        .map(|&i| {
            let kind = kind_of(l.sensor[i]);
            let f = FrameRef {
                trajectory: index[&l.trajectory[i]],
                frame: l.frame[i] as usize,
            };
            let o = data.observation(kind, pair_of(l.pair[i]), f);
            normalized(kind, &o, norm, data.daimon_resolution)
        })
        .collect()
}

/// A normalized flat signal back in physical units, laid out as an image.
fn image(kind: SensorKind, v: &[f32], norm: &Normalization, resolution: usize) -> SignalImage {
    use sensor_models::observation::{EFLESH_CHANNELS, FLEXITAC_COLS, FLEXITAC_ROWS};
    match kind {
        SensorKind::Daimon => {
            let plane = resolution * resolution;
            SignalImage {
                width: resolution,
                height: resolution,
                channels: 3,
                values: v
                    .iter()
                    .enumerate()
                    .map(|(k, x)| x * norm.daimon_std[k / plane] + norm.daimon_mean[k / plane])
                    .collect(),
                unit: "mm".into(),
            }
        }
        SensorKind::EFlesh => {
            // Rows x, y, z; one column per magnetometer.
            let m = EFLESH_CHANNELS / 3;
            let mut values = vec![0f32; EFLESH_CHANNELS];
            for (c, x) in v.iter().enumerate() {
                values[(c % 3) * m + c / 3] = x * norm.eflesh_std[c] + norm.eflesh_mean[c];
            }
            SignalImage {
                width: m,
                height: 3,
                channels: 1,
                values,
                unit: "uT".into(),
            }
        }
        SensorKind::FlexiTac => SignalImage {
            width: FLEXITAC_COLS,
            height: FLEXITAC_ROWS,
            channels: 1,
            values: v
                .iter()
                .map(|x| x * norm.flexitac_std + norm.flexitac_mean)
                .collect(),
            unit: "normalized pressure".into(),
        },
    }
}

/// Reconstruction errors over the validation contacts and the figure examples for
/// `objects` (object names): for each object and target sensor, the validation contact of
/// that object whose observation has the largest normalized energy (a firm, central
/// contact) among the middle frames of its first trajectory.
pub fn reconstruct(
    model: &TactxModel,
    data: &TrainData,
    l: &Latents,
    norm: &Normalization,
    objects: &[String],
    device: &Device,
) -> Result<Reconstruction> {
    let index: HashMap<u64, usize> = data
        .dataset
        .manifest
        .trajectories
        .iter()
        .enumerate()
        .map(|(k, t)| (t.id, k))
        .collect();
    let val: [Vec<usize>; 3] = [0u8, 1, 2].map(|s| contact_rows(l, VAL, Some(s)));
    let mut scores = ReconScores {
        l1: Default::default(),
        mean_self: None,
        mean_cross: None,
        rows: [0; 3],
        mean_predictor: [None; 3],
        mean_predictor_mean: None,
    };
    let mut truth_of: [Vec<Vec<f32>>; 3] = Default::default();
    let mut decoded: [[Vec<Vec<f32>>; 3]; 3] = Default::default();
    for a in 0..3u8 {
        let rows = &val[a as usize];
        scores.rows[a as usize] = rows.len();
        if rows.is_empty() {
            continue;
        }
        let kind = kind_of(a);
        let truth = targets(data, l, rows, &index, norm);
        scores.mean_predictor[a as usize] = Some(
            truth
                .iter()
                .map(|t| t.iter().map(|x| x.abs() as f64).sum::<f64>() / t.len() as f64)
                .sum::<f64>()
                / truth.len() as f64,
        );
        let queries: Vec<&[f32]> = rows.iter().map(|&i| row(l, i)).collect();
        for b in 0..3u8 {
            let pool = &val[b as usize];
            if pool.is_empty() {
                continue;
            }
            let src: Vec<usize> = if a == b {
                rows.clone()
            } else {
                let database: Vec<&[f32]> = pool.iter().map(|&i| row(l, i)).collect();
                nearest_by_cosine(&database, &queries)?
                    .into_iter()
                    .map(|k| pool[k])
                    .collect()
            };
            let z: Vec<&[f32]> = src.iter().map(|&i| row(l, i)).collect();
            let y = decode(model, kind, &z, device);
            let err: f64 = y
                .iter()
                .zip(&truth)
                .map(|(p, t)| {
                    p.iter()
                        .zip(t)
                        .map(|(x, y)| (x - y).abs() as f64)
                        .sum::<f64>()
                        / t.len() as f64
                })
                .sum::<f64>()
                / truth.len() as f64;
            scores.l1[a as usize][b as usize] = Some(err);
            decoded[a as usize][b as usize] = y;
        }
        truth_of[a as usize] = truth;
    }
    let diag: Vec<f64> = (0..3).filter_map(|a| scores.l1[a][a]).collect();
    let off: Vec<f64> = (0..3)
        .flat_map(|a| (0..3).filter(move |b| *b != a).map(move |b| (a, b)))
        .filter_map(|(a, b)| scores.l1[a][b])
        .collect();
    let avg = |v: &[f64]| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
    scores.mean_self = avg(&diag);
    scores.mean_cross = avg(&off);
    let base: Vec<f64> = scores.mean_predictor.iter().flatten().copied().collect();
    scores.mean_predictor_mean = avg(&base);

    let names: HashMap<u32, &str> = data
        .dataset
        .manifest
        .trajectories
        .iter()
        .map(|t| (t.object_id as u32, t.object.as_str()))
        .collect();
    let mut examples = Vec::new();
    let mut missing = Vec::new();
    for name in objects {
        for a in 0..3u8 {
            let rows = &val[a as usize];
            let of_object: Vec<usize> = (0..rows.len())
                .filter(|&k| names.get(&l.object[rows[k]]) == Some(&name.as_str()))
                .collect();
            let Some(&first) = of_object.first() else {
                missing.push(format!("{name} ({})", kind_of(a).name()));
                continue;
            };
            let traj = l.trajectory[rows[first]];
            let same: Vec<usize> = of_object
                .iter()
                .copied()
                .filter(|&k| l.trajectory[rows[k]] == traj)
                .collect();
            // The middle half of the trajectory's contacts, strongest signal first.
            let lo = same.len() / 4;
            let hi = (same.len() - lo).max(lo + 1);
            let energy = |k: usize| truth_of[a as usize][k].iter().map(|x| x * x).sum::<f32>();
            let k = same[lo..hi]
                .iter()
                .copied()
                .max_by(|&x, &y| energy(x).total_cmp(&energy(y)))
                .expect("non-empty");
            let kind = kind_of(a);
            let res = data.daimon_resolution;
            let from = [0usize, 1, 2].map(|b| {
                decoded[a as usize][b]
                    .get(k)
                    .map(|v| image(kind, v, norm, res))
            });
            examples.push(ReconExample {
                object: name.clone(),
                sensor: a,
                trajectory: traj,
                frame: l.frame[rows[k]],
                truth: image(kind, &truth_of[a as usize][k], norm, res),
                from,
            });
        }
    }
    Ok(Reconstruction {
        scores,
        examples,
        missing,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::train::checkpoint::tests::tiny;
    use sensor_models::{EFleshObservation, FlexiTacObservation, Observation};

    fn norm() -> Normalization {
        Normalization {
            daimon_mean: [0.01, 0.002, -0.001],
            daimon_std: [0.02, 0.01, 0.03],
            eflesh_mean: std::array::from_fn(|c| c as f32 * 3.0),
            eflesh_std: std::array::from_fn(|c| 10.0 + c as f32),
            flexitac_mean: 0.1,
            flexitac_std: 0.2,
            frames: [1, 1, 1],
        }
    }

    #[test]
    fn an_image_undoes_the_normalization_in_the_sensors_layout() {
        let n = norm();
        let field: [f32; 15] = std::array::from_fn(|c| 100.0 - 13.0 * c as f32);
        let e = Observation::EFlesh(EFleshObservation { field_ut: field });
        let img = image(
            SensorKind::EFlesh,
            &normalized(SensorKind::EFlesh, &e, &n, 28),
            &n,
            28,
        );
        assert_eq!((img.width, img.height, img.unit.as_str()), (5, 3, "uT"));
        // Row r is component r (x, y, z), column m magnetometer m: value (3 m + r).
        for (r, m) in [(0, 0), (1, 0), (2, 4), (0, 3)] {
            let got = img.values[r * 5 + m];
            assert!((got - field[3 * m + r]).abs() < 1e-3, "({r}, {m}): {got}");
        }
        let pressure: Vec<f32> = (0..192).map(|k| (k % 13) as f32 / 13.0).collect();
        let f = Observation::FlexiTac(FlexiTacObservation {
            raw: vec![0; 192],
            pressure: pressure.clone(),
        });
        let img = image(
            SensorKind::FlexiTac,
            &normalized(SensorKind::FlexiTac, &f, &n, 28),
            &n,
            28,
        );
        assert_eq!((img.width, img.height), (16, 12));
        for (a, b) in img.values.iter().zip(&pressure) {
            assert!((a - b).abs() < 1e-5);
        }
    }

    #[test]
    fn decoding_gives_one_flat_row_per_latent_of_the_inputs_size() {
        let device = Device::flex();
        let cfg = tiny();
        device.seed(2);
        let model = cfg.init(&device);
        let z: Vec<Vec<f32>> = (0..BATCH + 3)
            .map(|k| {
                (0..cfg.latent_dim)
                    .map(|d| ((k + d) % 5) as f32 - 2.0)
                    .collect()
            })
            .collect();
        let refs: Vec<&[f32]> = z.iter().map(|r| r.as_slice()).collect();
        for kind in SensorKind::ALL {
            let rows = decode(&model, kind, &refs, &device);
            let len: usize = cfg.input_shape(kind).iter().product();
            assert_eq!(
                rows.len(),
                z.len(),
                "{kind}: batches of {BATCH} and a remainder"
            );
            assert!(
                rows.iter()
                    .all(|r| r.len() == len && r.iter().all(|v| v.is_finite()))
            );
            // The same latent decodes to the same row in any batch.
            let alone = &decode(&model, kind, &refs[..1], &device)[0];
            assert!(rows[0].iter().zip(alone).all(|(a, b)| (a - b).abs() < 1e-4));
        }
    }
}
