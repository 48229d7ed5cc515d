//! Low-dimensional views of latents: 2-D t-SNE (bhtsne's Barnes-Hut t-SNE) for the figures,
//! and 3-D PCA (nalgebra's symmetric eigendecomposition) for the rerun point cloud.

use nalgebra::{DMatrix, SymmetricEigen};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

pub use crate::config::evaluate::TsneConfig;

/// At most `max` indices evenly spaced over `0..n`.
pub fn evenly_spaced(n: usize, max: usize) -> Vec<usize> {
    if n <= max {
        (0..n).collect()
    } else {
        (0..max).map(|k| k * n / max).collect()
    }
}

/// Euclidean distance.
fn euclidean(a: &&[f32], b: &&[f32]) -> f32 {
    a.iter()
        .zip(b.iter())
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f32>()
        .sqrt()
}

/// 2-D Barnes-Hut t-SNE of `rows`, started from a seeded Gaussian (sd 1e-4, as the original
/// algorithm) and run on one thread (bhtsne's parallel sums otherwise reduce in a
/// schedule-dependent order), so a seed gives the same picture to the bit from one build (a
/// debug and a release build differ in the last digits). Fewer than 8 rows
/// give no embedding.
pub fn tsne_2d(rows: &[&[f32]], cfg: TsneConfig, seed: u64) -> Option<Vec<[f32; 2]>> {
    let n = rows.len();
    if n < 8 {
        return None;
    }
    let perplexity = cfg.perplexity.min((n - 1) as f32 / 3.0 - 1e-3).max(1.0);
    let mut r = ChaCha8Rng::seed_from_u64(seed ^ 0x75e5);
    let normal = Normal::new(0.0f32, 1e-4).expect("valid normal");
    let init: Vec<f32> = (0..2 * n).map(|_| normal.sample(&mut r)).collect();
    let run = || {
        let mut tsne: bhtsne::tSNE<f32, &[f32]> = bhtsne::tSNE::new(rows);
        tsne.perplexity(perplexity)
            .epochs(cfg.epochs)
            .initial_embedding(init)
            .barnes_hut(cfg.theta, euclidean);
        tsne.embedding()
    };
    let y = match rayon::ThreadPoolBuilder::new().num_threads(1).build() {
        Ok(pool) => pool.install(run),
        Err(_) => run(),
    };
    Some(y.chunks(2).map(|c| [c[0], c[1]]).collect())
}

/// Projection of `rows` (each of length d) on their first three principal axes (fewer axes
/// than three leave zeros).
pub fn pca_3d(rows: &[&[f32]]) -> Vec<[f32; 3]> {
    let n = rows.len();
    let d = rows.first().map_or(0, |r| r.len());
    if n == 0 || d == 0 {
        return vec![[0.0; 3]; n];
    }
    let mut mean = vec![0f64; d];
    for r in rows {
        for (m, v) in mean.iter_mut().zip(r.iter()) {
            *m += *v as f64 / n as f64;
        }
    }
    let x = DMatrix::from_fn(n, d, |i, j| rows[i][j] as f64 - mean[j]);
    let cov = x.transpose() * &x / (n.max(2) - 1) as f64;
    let eig = SymmetricEigen::new(cov);
    let mut order: Vec<usize> = (0..d).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    (0..n)
        .map(|i| {
            let mut p = [0f32; 3];
            for (k, &axis) in order.iter().take(3).enumerate() {
                let v = eig.eigenvectors.column(axis);
                // Sign fixed so the largest-magnitude loading is positive: the same latents
                // always give the same picture.
                let s = if v
                    .iter()
                    .fold(0f64, |m, x| if x.abs() > m.abs() { *x } else { m })
                    < 0.0
                {
                    -1.0
                } else {
                    1.0
                };
                p[k] = (s * (0..d).map(|j| x[(i, j)] * v[j]).sum::<f64>()) as f32;
            }
            p
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    #[test]
    fn pca_finds_the_axis_of_largest_variance() {
        let mut r = ChaCha8Rng::seed_from_u64(1);
        let data: Vec<Vec<f32>> = (0..200)
            .map(|k| {
                let t = k as f32 / 20.0 - 5.0;
                vec![
                    0.01 * r.random_range(-1.0..1.0f32),
                    t,
                    0.3 * r.random_range(-1.0..1.0f32),
                ]
            })
            .collect();
        let rows: Vec<&[f32]> = data.iter().map(Vec::as_slice).collect();
        let p = pca_3d(&rows);
        // First axis is the second coordinate, centred (up to the fixed sign).
        for (k, q) in p.iter().enumerate() {
            assert!(
                (q[0].abs() - (data[k][1] - (-0.025)).abs()).abs() < 0.05,
                "{q:?}"
            );
        }
        let var = |a: usize| p.iter().map(|q| q[a] * q[a]).sum::<f32>();
        assert!(var(0) > var(1) && var(1) > var(2));
        assert_eq!(pca_3d(&rows), p, "deterministic");
    }

    #[test]
    fn tsne_keeps_separated_clusters_apart_and_repeats_for_a_seed() {
        let mut r = ChaCha8Rng::seed_from_u64(2);
        let data: Vec<Vec<f32>> = (0..60)
            .map(|k| {
                let c = if k < 30 { 0.0 } else { 10.0 };
                (0..5).map(|_| c + r.random_range(-1.0..1.0f32)).collect()
            })
            .collect();
        let rows: Vec<&[f32]> = data.iter().map(Vec::as_slice).collect();
        let cfg = TsneConfig {
            points: 60,
            perplexity: 10.0,
            epochs: 300,
            theta: 0.5,
        };
        let y = tsne_2d(&rows, cfg, 4).unwrap();
        let centre = |s: &[[f32; 2]]| {
            let n = s.len() as f32;
            [
                s.iter().map(|p| p[0]).sum::<f32>() / n,
                s.iter().map(|p| p[1]).sum::<f32>() / n,
            ]
        };
        let (a, b) = (centre(&y[..30]), centre(&y[30..]));
        let spread = |s: &[[f32; 2]], c: [f32; 2]| {
            s.iter()
                .map(|p| ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2)).sqrt())
                .fold(0f32, f32::max)
        };
        let gap = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
        assert!(
            gap > spread(&y[..30], a) && gap > spread(&y[30..], b),
            "{y:?}"
        );
        assert_eq!(
            tsne_2d(&rows, cfg, 4).unwrap(),
            y,
            "the same seed, the same picture"
        );
        assert!(tsne_2d(&rows[..5], cfg, 4).is_none());
    }
}
