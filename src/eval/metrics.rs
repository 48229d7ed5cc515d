//! The metrics of the paper's Sections 4.1 to 4.3, on frozen posterior means ([`Latents`]):
//! positive-pair cosine, the linear sensor-identity probe, transitive D-F alignment through
//! the eFlesh bridge, and object classification on frozen latents (self and cross sensor).
//!
//! Every metric uses contact-gated frames only, as training does. Classifiers are fitted on
//! the training split and scored on the validation split: its trajectories are unseen, so
//! its contact points are too. Nearest-neighbour retrieval ranks by cosine similarity (the
//! geometry the alignment objective shapes), as Euclidean distance between unit vectors in a
//! k-d tree.

use std::collections::HashMap;

use anyhow::{Result, bail};
use linfa::prelude::*;
use linfa_logistic::MultiLogisticRegression;
use linfa_nn::distance::L2Dist;
use linfa_nn::{CommonNearestNeighbour, NearestNeighbour};
use ndarray::{Array1, Array2};
use serde::{Deserialize, Serialize};

use crate::train::encode::Latents;

/// Sensor codes of each pair dataset's two sensors, in the order of its name (D_DE, D_EF,
/// D_FD).
pub const PAIR_SENSORS: [[u8; 2]; 3] = [[0, 1], [1, 2], [2, 0]];
/// Split code of the training split.
pub const TRAIN: u8 = 0;
/// Split code of the validation split.
pub const VAL: u8 = 1;

/// Cosine similarity; 0 when either vector is zero.
pub fn cosine(a: &[f32], b: &[f32]) -> f32 {
    let (mut ab, mut aa, mut bb) = (0f64, 0f64, 0f64);
    for (x, y) in a.iter().zip(b) {
        ab += (*x as f64) * (*y as f64);
        aa += (*x as f64) * (*x as f64);
        bb += (*y as f64) * (*y as f64);
    }
    if aa == 0.0 || bb == 0.0 {
        0.0
    } else {
        (ab / (aa.sqrt() * bb.sqrt())) as f32
    }
}

/// Mean of a sample (NaN when empty).
pub fn mean(v: &[f32]) -> f64 {
    if v.is_empty() {
        f64::NAN
    } else {
        v.iter().map(|x| *x as f64).sum::<f64>() / v.len() as f64
    }
}

/// Row `i`'s posterior mean.
pub fn row(l: &Latents, i: usize) -> &[f32] {
    &l.mu[i * l.dim..(i + 1) * l.dim]
}

/// The positive pairs of a pair dataset in one split: the row indices of the two sensors'
/// latents of each contact-gated frame, in the order of the pair dataset's name.
pub fn positive_pairs(l: &Latents, pair: u8, split: u8) -> Vec<[usize; 2]> {
    let mut by_frame: HashMap<(u64, u32), [Option<usize>; 2]> = HashMap::new();
    let mut order = Vec::new();
    let sensors = PAIR_SENSORS[pair as usize];
    for i in 0..l.len() {
        if l.pair[i] != pair || l.split[i] != split || l.contact[i] == 0 {
            continue;
        }
        let key = (l.trajectory[i], l.frame[i]);
        let slot = by_frame.entry(key).or_insert_with(|| {
            order.push(key);
            [None, None]
        });
        let k = if l.sensor[i] == sensors[0] { 0 } else { 1 };
        slot[k] = Some(i);
    }
    order
        .into_iter()
        .filter_map(|key| match by_frame[&key] {
            [Some(a), Some(b)] => Some([a, b]),
            _ => None,
        })
        .collect()
}

/// Cosine between the two latents of every positive pair of a pair dataset in one split.
pub fn pair_cosines(l: &Latents, pair: u8, split: u8) -> Vec<f32> {
    positive_pairs(l, pair, split)
        .into_iter()
        .map(|[a, b]| cosine(row(l, a), row(l, b)))
        .collect()
}

fn unit_rows(rows: &[&[f32]]) -> Array2<f64> {
    let d = rows.first().map_or(0, |r| r.len());
    let mut a = Array2::<f64>::zeros((rows.len(), d));
    for (k, r) in rows.iter().enumerate() {
        let n = r.iter().map(|x| (*x as f64).powi(2)).sum::<f64>().sqrt();
        let s = if n > 0.0 { 1.0 / n } else { 0.0 };
        for (j, x) in r.iter().enumerate() {
            a[[k, j]] = *x as f64 * s;
        }
    }
    a
}

/// For each query, the index (into `database`) of its most cosine-similar database row
/// (linfa-nn's k-d tree over unit vectors, where Euclidean order is cosine order).
pub fn nearest_by_cosine(database: &[&[f32]], queries: &[&[f32]]) -> Result<Vec<usize>> {
    if queries.is_empty() {
        return Ok(Vec::new());
    }
    if database.is_empty() {
        bail!("nearest-neighbour search over an empty set");
    }
    let points = unit_rows(database);
    let index = CommonNearestNeighbour::KdTree
        .from_batch(&points, L2Dist)
        .map_err(|e| anyhow::anyhow!("nearest-neighbour index: {e}"))?;
    let q = unit_rows(queries);
    q.rows()
        .into_iter()
        .map(|r| {
            let hit = index
                .k_nearest(r, 1)
                .map_err(|e| anyhow::anyhow!("nearest-neighbour query: {e}"))?;
            Ok(hit[0].1)
        })
        .collect()
}

/// Accuracy of one classifier on held-out rows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Score {
    /// Fraction of held-out rows classified correctly.
    pub accuracy: f64,
    /// Chance level: one over the number of classes the classifier was fitted on.
    pub chance: f64,
    /// Classes seen in fitting.
    pub classes: usize,
    /// Rows fitted on.
    pub train: usize,
    /// Rows scored.
    pub test: usize,
}

pub use crate::config::evaluate::ClassifierConfig;

/// Per-feature standardization fitted on training features.
struct Standardizer {
    mean: Array1<f64>,
    inv_std: Array1<f64>,
}

impl Standardizer {
    fn fit(x: &Array2<f64>) -> Self {
        let n = x.nrows().max(1) as f64;
        let mean = x.sum_axis(ndarray::Axis(0)) / n;
        let var = x
            .rows()
            .into_iter()
            .fold(Array1::zeros(x.ncols()), |acc: Array1<f64>, r| {
                acc + (&r - &mean).mapv(|v| v * v)
            })
            / n;
        let inv_std = var.mapv(|v| {
            if v.sqrt() > 1e-12 {
                1.0 / v.sqrt()
            } else {
                1.0
            }
        });
        Self { mean, inv_std }
    }
    fn apply(&self, x: &Array2<f64>) -> Array2<f64> {
        (x - &self.mean) * &self.inv_std
    }
}

fn matrix(l: &Latents, rows: &[usize]) -> Array2<f64> {
    let mut a = Array2::<f64>::zeros((rows.len(), l.dim));
    for (k, &i) in rows.iter().enumerate() {
        for (j, v) in row(l, i).iter().enumerate() {
            a[[k, j]] = *v as f64;
        }
    }
    a
}

/// A fitted linear classifier over latents.
pub struct Classifier {
    scale: Standardizer,
    model: linfa_logistic::MultiFittedLogisticRegression<f64, u32>,
    classes: usize,
    train: usize,
}

impl Classifier {
    /// Fits multinomial logistic regression of `labels` on the latents of `rows` (features
    /// standardized with the fitted rows' statistics). Fewer than two classes is an error.
    pub fn fit(l: &Latents, rows: &[usize], labels: &[u32], cfg: ClassifierConfig) -> Result<Self> {
        let mut classes: Vec<u32> = labels.to_vec();
        classes.sort_unstable();
        classes.dedup();
        if classes.len() < 2 {
            bail!(
                "a classifier needs at least two classes to fit; {} rows hold {}",
                rows.len(),
                classes.len()
            );
        }
        let x = matrix(l, rows);
        let scale = Standardizer::fit(&x);
        let ds = Dataset::new(scale.apply(&x), Array1::from(labels.to_vec()));
        let model = MultiLogisticRegression::default()
            .alpha(cfg.alpha)
            .max_iterations(cfg.max_iterations)
            .fit(&ds)
            .map_err(|e| anyhow::anyhow!("logistic regression: {e}"))?;
        Ok(Self {
            scale,
            model,
            classes: classes.len(),
            train: rows.len(),
        })
    }

    /// Predicted labels of `rows`.
    pub fn predict(&self, l: &Latents, rows: &[usize]) -> Vec<u32> {
        if rows.is_empty() {
            return Vec::new();
        }
        self.model
            .predict(&self.scale.apply(&matrix(l, rows)))
            .to_vec()
    }

    /// Accuracy on `rows` against `labels` (None when there are no rows).
    pub fn score(&self, l: &Latents, rows: &[usize], labels: &[u32]) -> Option<Score> {
        if rows.is_empty() {
            return None;
        }
        let hits = self
            .predict(l, rows)
            .iter()
            .zip(labels)
            .filter(|(p, y)| p == y)
            .count();
        Some(Score {
            accuracy: hits as f64 / rows.len() as f64,
            chance: 1.0 / self.classes as f64,
            classes: self.classes,
            train: self.train,
            test: rows.len(),
        })
    }
}

/// Contact-gated rows of one split, optionally of one sensor.
pub fn contact_rows(l: &Latents, split: u8, sensor: Option<u8>) -> Vec<usize> {
    (0..l.len())
        .filter(|&i| l.split[i] == split && l.contact[i] != 0)
        .filter(|&i| sensor.is_none_or(|s| l.sensor[i] == s))
        .collect()
}

/// The same number of rows of every label present (the smallest label's count), evenly
/// spaced within each label, in row order.
pub fn balanced(rows: &[usize], label: impl Fn(usize) -> u32) -> Vec<usize> {
    let mut by: std::collections::BTreeMap<u32, Vec<usize>> = Default::default();
    for &i in rows {
        by.entry(label(i)).or_default().push(i);
    }
    let m = by.values().map(Vec::len).min().unwrap_or(0);
    let mut out: Vec<usize> = by
        .values()
        .flat_map(|v| (0..m).map(move |k| v[k * v.len() / m]))
        .collect();
    out.sort_unstable();
    out
}

/// The linear sensor-identity probe: fitted on the training split's contact latents, scored
/// on the validation split's, both balanced over the three sensors so chance is 1/3.
pub fn sensor_probe(l: &Latents, cfg: ClassifierConfig) -> Result<Score> {
    let sensor = |i: usize| l.sensor[i] as u32;
    let train = balanced(&contact_rows(l, TRAIN, None), sensor);
    let test = balanced(&contact_rows(l, VAL, None), sensor);
    let y: Vec<u32> = train.iter().map(|&i| sensor(i)).collect();
    let probe = Classifier::fit(l, &train, &y, cfg)?;
    let yt: Vec<u32> = test.iter().map(|&i| sensor(i)).collect();
    probe
        .score(l, &test, &yt)
        .ok_or_else(|| anyhow::anyhow!("the validation split has no contact frames"))
}

/// The latents scaled to unit length (zero rows stay zero): their directions, the geometry
/// the alignment objective acts on.
pub fn unit_latents(l: &Latents) -> Latents {
    let mut u = l.clone();
    for r in u.mu.chunks_mut(l.dim.max(1)) {
        let n = r.iter().map(|x| (*x as f64).powi(2)).sum::<f64>().sqrt();
        if n > 0.0 {
            r.iter_mut().for_each(|x| *x = (*x as f64 / n) as f32);
        }
    }
    u
}

/// Transitive D-F alignment through eFlesh: for each E-F positive pair of `split`, the
/// nearest E latent among the D-E pairs of `split`, then the cosine between that pair's D
/// latent and the F latent.
pub fn transitive_cosines(l: &Latents, split: u8) -> Result<Vec<f32>> {
    let de = positive_pairs(l, 0, split);
    let ef = positive_pairs(l, 1, split);
    if ef.is_empty() {
        return Ok(Vec::new());
    }
    if de.is_empty() {
        bail!("transitive alignment needs D-E pairs to retrieve from; the split has none");
    }
    let database: Vec<&[f32]> = de.iter().map(|[_, e]| row(l, *e)).collect();
    let queries: Vec<&[f32]> = ef.iter().map(|[e, _]| row(l, *e)).collect();
    let nn = nearest_by_cosine(&database, &queries)?;
    Ok(ef
        .iter()
        .zip(nn)
        .map(|([_, f], k)| cosine(row(l, de[k][0]), row(l, *f)))
        .collect())
}

/// Object classification on frozen latents.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectScores {
    /// Fitted on one sensor's training latents, scored on the same sensor's validation
    /// latents (D, E, F); None where a sensor cannot be fitted or has nothing to score.
    pub self_sensor: [Option<Score>; 3],
    /// `cross[s][t]`: fitted on sensor s, scored on sensor t's validation latents (t != s).
    pub cross: [[Option<Score>; 3]; 3],
    /// Mean of the self accuracies present.
    pub mean_self: Option<f64>,
    /// Mean of the cross accuracies present.
    pub mean_cross: Option<f64>,
    /// Why a sensor's classifier is missing, if one is.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
}

fn mean_of(v: impl Iterator<Item = f64>) -> Option<f64> {
    let v: Vec<f64> = v.collect();
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

/// Object classifiers over the objects, fitted per sensor on its training contacts and
/// tested on unseen trajectories: of the same sensor ("self") and of the other two ("cross").
pub fn object_classification(l: &Latents, cfg: ClassifierConfig) -> ObjectScores {
    let object = |i: usize| l.object[i];
    let mut out = ObjectScores {
        self_sensor: [None, None, None],
        cross: Default::default(),
        mean_self: None,
        mean_cross: None,
        notes: Vec::new(),
    };
    let names = ["Daimon", "eFlesh", "FlexiTac"];
    for s in 0..3u8 {
        let train = contact_rows(l, TRAIN, Some(s));
        let y: Vec<u32> = train.iter().map(|&i| object(i)).collect();
        let clf = match Classifier::fit(l, &train, &y, cfg) {
            Ok(c) => c,
            Err(e) => {
                out.notes.push(format!("{}: {e}", names[s as usize]));
                continue;
            }
        };
        for t in 0..3u8 {
            let test = contact_rows(l, VAL, Some(t));
            let yt: Vec<u32> = test.iter().map(|&i| object(i)).collect();
            let score = clf.score(l, &test, &yt);
            if s == t {
                out.self_sensor[s as usize] = score;
            } else {
                out.cross[s as usize][t as usize] = score;
            }
        }
    }
    out.mean_self = mean_of(out.self_sensor.iter().flatten().map(|s| s.accuracy));
    out.mean_cross = mean_of(
        out.cross
            .iter()
            .flat_map(|r| r.iter().flatten())
            .map(|s| s.accuracy),
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Latents of `traj` trajectories per pair dataset (every other one in validation), each
    /// of `frames` contact frames, both sensors of the pair: row = f(sensor, trajectory,
    /// frame, object) with the object cycling over `objects`.
    fn synth(
        traj: usize,
        frames: usize,
        objects: u32,
        dim: usize,
        mut f: impl FnMut(u8, u64, u32, u32) -> Vec<f32>,
    ) -> Latents {
        let mut l = Latents {
            dim,
            ..Default::default()
        };
        let mut id = 0u64;
        for pair in 0..3u8 {
            for t in 0..traj {
                let object = (t as u32 / 2) % objects;
                for (side, sensor) in PAIR_SENSORS[pair as usize].into_iter().enumerate() {
                    for frame in 0..frames as u32 {
                        l.mu.extend(f(sensor, id, frame, object));
                        l.sensor.push(sensor);
                        l.side.push(side as u8);
                        l.pair.push(pair);
                        l.trajectory.push(id);
                        l.frame.push(frame);
                        l.object.push(object);
                        l.split.push((t % 2) as u8);
                        l.contact.push(1);
                    }
                }
                id += 1;
            }
        }
        l
    }

    /// A contact's latent that depends on the contact alone (trajectory, frame), not on the
    /// sensor: perfectly aligned pairs.
    fn contact_code(t: u64, f: u32, dim: usize) -> Vec<f32> {
        let mut r = ChaCha8Rng::seed_from_u64(t * 1000 + f as u64);
        (0..dim).map(|_| r.random_range(-1.0..1.0)).collect()
    }

    #[test]
    fn cosine_of_known_vectors() {
        assert!((cosine(&[1.0, 0.0], &[2.0, 0.0]) - 1.0).abs() < 1e-6);
        assert!((cosine(&[1.0, 0.0], &[0.0, 3.0])).abs() < 1e-6);
        assert!((cosine(&[1.0, 1.0], &[-1.0, -1.0]) + 1.0).abs() < 1e-6);
        assert_eq!(cosine(&[0.0, 0.0], &[1.0, 0.0]), 0.0);
    }

    #[test]
    fn identical_paired_latents_give_cosine_one_and_transitive_one() {
        // D-E and E-F trajectories share ids' contact codes through a common "contact":
        // the E-F pair's contact also occurs in D-E, so retrieval finds it exactly.
        let mut l = synth(6, 5, 3, 8, |_, t, f, _| contact_code(t % 6, f, 8));
        for pair in 0..3u8 {
            let c = pair_cosines(&l, pair, VAL);
            assert_eq!(c.len(), 3 * 5);
            assert!(c.iter().all(|v| (v - 1.0).abs() < 1e-6), "{c:?}");
        }
        let t = transitive_cosines(&l, VAL).unwrap();
        assert_eq!(t.len(), 15);
        assert!(t.iter().all(|v| (v - 1.0).abs() < 1e-6), "{t:?}");
        // Flipping the F latents gives -1 for the pairs with F and for the transitive path.
        for i in 0..l.len() {
            if l.sensor[i] == 2 {
                let d = l.dim;
                l.mu[i * d..(i + 1) * d].iter_mut().for_each(|x| *x = -*x);
            }
        }
        assert!(
            pair_cosines(&l, 1, VAL)
                .iter()
                .all(|v| (v + 1.0).abs() < 1e-6)
        );
        assert!(
            pair_cosines(&l, 0, VAL)
                .iter()
                .all(|v| (v - 1.0).abs() < 1e-6)
        );
        let t = transitive_cosines(&l, VAL).unwrap();
        assert!(t.iter().all(|v| (v + 1.0).abs() < 1e-6), "{t:?}");
    }

    #[test]
    fn unrelated_latents_give_a_transitive_cosine_near_zero() {
        let mut r = ChaCha8Rng::seed_from_u64(3);
        let l = synth(20, 10, 3, 16, |_, _, _, _| {
            (0..16).map(|_| r.random_range(-1.0..1.0)).collect()
        });
        let t = transitive_cosines(&l, VAL).unwrap();
        assert!(mean(&t).abs() < 0.1, "{}", mean(&t));
        assert!(mean(&pair_cosines(&l, 0, VAL)).abs() < 0.1);
    }

    #[test]
    fn the_sensor_probe_reads_a_sensor_code_and_not_noise() {
        let mut r = ChaCha8Rng::seed_from_u64(5);
        let mut noise = move || -> Vec<f32> { (0..8).map(|_| r.random_range(-1.0..1.0)).collect() };
        // Sensor id written into one coordinate among noise.
        let coded = synth(20, 10, 3, 8, |s, _, _, _| {
            let mut v = noise();
            v[3] = 2.0 * s as f32;
            v
        });
        let p = sensor_probe(&coded, ClassifierConfig::default()).unwrap();
        assert!(p.accuracy > 0.98, "{p:?}");
        assert_eq!(p.classes, 3);
        assert!((p.chance - 1.0 / 3.0).abs() < 1e-12);
        // Balanced: the same number of rows of each sensor.
        assert_eq!(p.test % 3, 0);
        let mut r = ChaCha8Rng::seed_from_u64(6);
        let random = synth(20, 10, 3, 8, |_, _, _, _| {
            (0..8).map(|_| r.random_range(-1.0..1.0)).collect()
        });
        let p = sensor_probe(&random, ClassifierConfig::default()).unwrap();
        assert!((0.25..0.42).contains(&p.accuracy), "{p:?}");
    }

    #[test]
    fn object_classifiers_transfer_only_through_an_aligned_code() {
        // Object written into the latent the same way for every sensor: self and cross
        // classification both near perfect.
        let mut r = ChaCha8Rng::seed_from_u64(7);
        let shared = synth(24, 6, 4, 6, |_, _, _, o| {
            let mut v: Vec<f32> = (0..6).map(|_| r.random_range(-0.2..0.2)).collect();
            v[o as usize] += 1.0;
            v
        });
        let s = object_classification(&shared, ClassifierConfig::default());
        assert!(s.mean_self.unwrap() > 0.95, "{s:?}");
        assert!(s.mean_cross.unwrap() > 0.95, "{s:?}");
        assert!(s.notes.is_empty());
        // Each sensor writes the object on its own coordinates: self still works, cross
        // falls to chance or below.
        let mut r = ChaCha8Rng::seed_from_u64(8);
        let private = synth(24, 6, 4, 12, |sensor, _, _, o| {
            let mut v: Vec<f32> = (0..12).map(|_| r.random_range(-0.2..0.2)).collect();
            v[(4 * sensor as u32 + o) as usize] += 1.0;
            v
        });
        let s = object_classification(&private, ClassifierConfig::default());
        assert!(s.mean_self.unwrap() > 0.95, "{s:?}");
        assert!(s.mean_cross.unwrap() < 0.45, "{s:?}");
        let c = s.cross[0][1].as_ref().unwrap();
        assert_eq!((c.classes, c.chance), (4, 0.25));
    }

    #[test]
    fn nearest_by_cosine_ignores_norms() {
        let db: Vec<&[f32]> = vec![&[10.0, 0.0], &[0.0, 0.1], &[-1.0, -1.0]];
        let q: Vec<&[f32]> = vec![&[0.0, 5.0], &[1.0, 0.01], &[-0.1, -0.12]];
        assert_eq!(nearest_by_cosine(&db, &q).unwrap(), vec![1, 0, 2]);
        assert!(nearest_by_cosine(&[], &q).is_err());
        assert!(nearest_by_cosine(&db, &[]).unwrap().is_empty());
    }

    #[test]
    fn balancing_keeps_the_smallest_class_count() {
        let rows: Vec<usize> = (0..10).collect();
        let b = balanced(&rows, |i| if i < 7 { 0 } else { 1 });
        assert_eq!(b.len(), 6);
        assert_eq!(b.iter().filter(|&&i| i >= 7).count(), 3);
    }

    #[test]
    fn a_classifier_of_one_class_is_an_error() {
        let l = synth(4, 3, 1, 4, |_, t, f, _| contact_code(t, f, 4));
        let rows = contact_rows(&l, TRAIN, Some(0));
        let y = vec![0; rows.len()];
        let e = Classifier::fit(&l, &rows, &y, ClassifierConfig::default())
            .err()
            .unwrap();
        assert!(e.to_string().contains("at least two classes"), "{e}");
        let s = object_classification(&l, ClassifierConfig::default());
        assert_eq!(s.notes.len(), 3);
        assert_eq!(s.mean_self, None);
    }
}
