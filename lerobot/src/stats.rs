//! Feature statistics as LeRobot v3.0 computes them (`lerobot/datasets/compute_stats.py`):
//! per episode, then aggregated over episodes.
//!
//! Reduction: over frames and every axis but the last (`RunningQuantileStats.update`
//! reshapes a batch to `[-1, last]`), so a vector feature [n] has per-component stats [n], a
//! [12, 16] map per-column stats [16], a scalar [1]; an image per-channel stats over all its
//! pixels, scaled to [0, 1], shaped [3, 1, 1]. `count` is the episode's frames. `std` is the
//! population standard deviation. Quantiles q01, q10, q50, q90, q99 are exact per episode
//! (linear interpolation between order statistics, numpy's default); aggregated, as LeRobot
//! does, as the smallest of the episodes' lower quantiles (q <= 50) and the largest of their
//! upper ones.

use serde_json::{Map, Value};

use crate::read::{Column, Feature};

/// The quantiles LeRobot keeps (`DEFAULT_QUANTILES`) and their keys.
pub const QUANTILES: [(f64, &str); 5] = [
    (0.01, "q01"),
    (0.10, "q10"),
    (0.50, "q50"),
    (0.90, "q90"),
    (0.99, "q99"),
];

/// One feature's statistics, one value per reduced channel.
#[derive(Debug, Clone, PartialEq)]
pub struct FeatureStats {
    /// Shape of each statistic as LeRobot stores it ([n], [16], [1] or [3, 1, 1]).
    pub shape: Vec<usize>,
    /// Per channel.
    pub min: Vec<f64>,
    /// Per channel.
    pub max: Vec<f64>,
    /// Per channel.
    pub mean: Vec<f64>,
    /// Per channel (population).
    pub std: Vec<f64>,
    /// Frames.
    pub count: u64,
    /// Per quantile of [`QUANTILES`], per channel.
    pub quantiles: [Vec<f64>; 5],
}

impl FeatureStats {
    /// The statistics in LeRobot's order and names, `count` last.
    pub fn named(&self) -> Vec<(&'static str, &[f64])> {
        let mut v = vec![
            ("min", &self.min[..]),
            ("max", &self.max[..]),
            ("mean", &self.mean[..]),
            ("std", &self.std[..]),
        ];
        for (k, (_, name)) in QUANTILES.iter().enumerate() {
            v.push((name, &self.quantiles[k][..]));
        }
        v
    }

    /// `stats.json`'s entry: each statistic nested to [`Self::shape`].
    pub fn to_json(&self) -> Value {
        let mut m = Map::new();
        for (name, v) in self.named() {
            m.insert(name.into(), nest(v, &self.shape));
        }
        m.insert("count".into(), Value::from(vec![self.count]));
        Value::Object(m)
    }
}

fn nest(v: &[f64], shape: &[usize]) -> Value {
    match shape {
        [] | [_] => Value::from(v.to_vec()),
        [_, rest @ ..] => {
            let inner: usize = rest.iter().product();
            Value::Array(v.chunks(inner).map(|c| nest(c, rest)).collect())
        }
    }
}

/// Statistics of one episode's column of `f` (at least one frame).
pub fn episode_stats(f: &Feature, col: &Column) -> FeatureStats {
    match col {
        Column::Image(frames) => image_stats(frames),
        Column::F32(v) => {
            let c = *f.shape.last().unwrap();
            let chans = (0..c)
                .map(|ch| v.iter().skip(ch).step_by(c).map(|&x| x as f64).collect())
                .collect();
            from_channels(chans, vec![c], v.len() / f.width())
        }
        Column::I64(v) => {
            let chan = v.iter().map(|&x| x as f64).collect();
            from_channels(vec![chan], vec![1], v.len())
        }
    }
}

fn from_channels(chans: Vec<Vec<f64>>, shape: Vec<usize>, frames: usize) -> FeatureStats {
    let mut s = FeatureStats {
        shape,
        min: vec![],
        max: vec![],
        mean: vec![],
        std: vec![],
        count: frames as u64,
        quantiles: Default::default(),
    };
    for mut x in chans {
        x.sort_unstable_by(f64::total_cmp);
        let n = x.len() as f64;
        let mean = x.iter().sum::<f64>() / n;
        let var = x.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
        s.min.push(x[0]);
        s.max.push(x[x.len() - 1]);
        s.mean.push(mean);
        s.std.push(var.sqrt());
        for (k, (q, _)) in QUANTILES.iter().enumerate() {
            s.quantiles[k].push(quantile(x.len(), *q, |i| x[i]));
        }
    }
    s
}

/// Quantile `q` of `n` sorted values, `nth(i)` the `i`-th smallest.
fn quantile(n: usize, q: f64, nth: impl Fn(usize) -> f64) -> f64 {
    let pos = q * (n - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    let (a, b) = (nth(lo), nth(hi));
    a + (b - a) * (pos - lo as f64)
}

fn image_stats(frames: &[Vec<u8>]) -> FeatureStats {
    let mut hist = [[0u64; 256]; 3];
    for f in frames {
        for (k, &v) in f.iter().enumerate() {
            hist[k % 3][v as usize] += 1;
        }
    }
    let mut s = FeatureStats {
        shape: vec![3, 1, 1],
        min: vec![],
        max: vec![],
        mean: vec![],
        std: vec![],
        count: frames.len() as u64,
        quantiles: Default::default(),
    };
    for h in &hist {
        let n: u64 = h.iter().sum();
        let sum: f64 = h
            .iter()
            .enumerate()
            .map(|(v, &c)| v as f64 * c as f64)
            .sum();
        let mean = sum / n as f64;
        let var = h
            .iter()
            .enumerate()
            .map(|(v, &c)| (v as f64 - mean).powi(2) * c as f64)
            .sum::<f64>()
            / n as f64;
        // The i-th smallest value: the first level whose cumulative count passes i.
        let nth = |i: usize| -> f64 {
            let mut seen = 0u64;
            for (v, &c) in h.iter().enumerate() {
                seen += c;
                if seen > i as u64 {
                    return v as f64;
                }
            }
            255.0
        };
        s.min.push(nth(0) / 255.0);
        s.max.push(nth(n as usize - 1) / 255.0);
        s.mean.push(mean / 255.0);
        s.std.push(var.sqrt() / 255.0);
        for (k, (q, _)) in QUANTILES.iter().enumerate() {
            s.quantiles[k].push(quantile(n as usize, *q, nth) / 255.0);
        }
    }
    s
}

/// Aggregates per-episode statistics as LeRobot's `aggregate_feature_stats` does.
pub fn aggregate(eps: &[FeatureStats]) -> FeatureStats {
    let first = &eps[0];
    let c = first.mean.len();
    let total: f64 = eps.iter().map(|s| s.count as f64).sum();
    let per = |f: &dyn Fn(usize) -> f64| -> Vec<f64> { (0..c).map(f).collect() };
    let mean = per(&|i| eps.iter().map(|s| s.mean[i] * s.count as f64).sum::<f64>() / total);
    let var = per(&|i| {
        eps.iter()
            .map(|s| (s.std[i].powi(2) + (s.mean[i] - mean[i]).powi(2)) * s.count as f64)
            .sum::<f64>()
            / total
    });
    let fold = |pick: &dyn Fn(&FeatureStats) -> &Vec<f64>, lower: bool| -> Vec<f64> {
        per(&|i| {
            let it = eps.iter().map(|s| pick(s)[i]);
            if lower {
                it.fold(f64::INFINITY, f64::min)
            } else {
                it.fold(f64::NEG_INFINITY, f64::max)
            }
        })
    };
    let quantiles = std::array::from_fn(|k| fold(&|s| &s.quantiles[k], QUANTILES[k].0 <= 0.5));
    FeatureStats {
        shape: first.shape.clone(),
        min: fold(&|s| &s.min, true),
        max: fold(&|s| &s.max, false),
        mean,
        std: var.iter().map(|v| v.sqrt()).collect(),
        count: total as u64,
        quantiles,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn feature(shape: Vec<usize>) -> Feature {
        Feature::new("x", crate::read::Kind::F32, shape, Value::Null)
    }

    #[test]
    fn a_map_is_reduced_over_all_but_its_last_axis() {
        // 2 frames of a [2, 3] map: column j holds j, j + 10, j + 20, j + 30.
        let v: Vec<f32> = (0..12).map(|k| ((k % 3) + 10 * (k / 3)) as f32).collect();
        let s = episode_stats(&feature(vec![2, 3]), &Column::F32(v));
        assert_eq!(s.shape, vec![3]);
        assert_eq!(s.count, 2);
        assert_eq!(s.min, vec![0.0, 1.0, 2.0]);
        assert_eq!(s.mean, vec![15.0, 16.0, 17.0]);
        assert!((s.std[0] - 125f64.sqrt()).abs() < 1e-12);
        // q50 of 0, 10, 20, 30 is 15; q10 is 3.
        assert!((s.quantiles[2][0] - 15.0).abs() < 1e-12);
        assert!((s.quantiles[1][0] - 3.0).abs() < 1e-12);
    }

    #[test]
    fn aggregation_pools_the_variance_and_bounds_the_quantiles() {
        let f = feature(vec![1]);
        let a = episode_stats(&f, &Column::F32(vec![1.0, 2.0, 3.0]));
        let b = episode_stats(&f, &Column::F32(vec![10.0]));
        let all = episode_stats(&f, &Column::F32(vec![1.0, 2.0, 3.0, 10.0]));
        let g = aggregate(&[a.clone(), b.clone()]);
        assert_eq!(g.count, 4);
        assert!((g.mean[0] - all.mean[0]).abs() < 1e-12);
        assert!((g.std[0] - all.std[0]).abs() < 1e-12);
        assert_eq!((g.min[0], g.max[0]), (1.0, 10.0));
        assert_eq!(g.quantiles[0][0], a.quantiles[0][0].min(b.quantiles[0][0]));
        assert_eq!(g.quantiles[4][0], 10.0);
    }

    #[test]
    fn image_stats_are_per_channel_in_unit_range() {
        let frames = vec![vec![0, 255, 51, 255, 255, 51]];
        let s = image_stats(&frames);
        let j = s.to_json();
        assert_eq!(j["min"], json!([[[0.0]], [[1.0]], [[0.2]]]));
        assert_eq!(j["mean"][0], json!([[0.5]]));
        assert_eq!(j["count"], json!([1]));
        assert!((s.std[0] - 0.5).abs() < 1e-12);
    }
}
