//! Fixed position embeddings: DETR's 2-D `PositionEmbeddingSine` for feature-map tokens and
//! the 1-D sinusoid table ACT's CVAE encoder adds to its `[CLS, state, actions]` sequence.
//!
//! Both are constants of the token grid, built on the host and uploaded; neither is a
//! parameter.

use burn::prelude::*;

/// DETR's `PositionEmbeddingSine(num_pos_feats, temperature, normalize=True)` of an `h x w`
/// map without padding (ACT's variant has no mask: every position is valid), as a
/// `[h * w, 2 * num_pos_feats]` table in row-major token order (token `y * w + x`, the order of
/// `flatten(2)` on an `[N, C, H, W]` map).
///
/// With `y' = (y + 1) / (h + 1e-6) * 2 pi` and `x' = (x + 1) / (w + 1e-6) * 2 pi` (the
/// normalized cumulative sums) and `t_j = temperature^(2 floor(j / 2) / num_pos_feats)`,
/// channel `j < num_pos_feats` is `sin(y' / t_j)` for even `j` and `cos(y' / t_j)` for odd `j`;
/// channel `num_pos_feats + j` is the same of `x'` (DETR concatenates `pos_y` before `pos_x`).
pub fn sine_2d(h: usize, w: usize, num_pos_feats: usize, temperature: f64) -> Vec<f32> {
    let scale = 2.0 * std::f64::consts::PI;
    let eps = 1e-6;
    let dim_t: Vec<f64> = (0..num_pos_feats)
        .map(|j| temperature.powf((2 * (j / 2)) as f64 / num_pos_feats as f64))
        .collect();
    let feats = |p: f64, out: &mut Vec<f32>| {
        for (j, t) in dim_t.iter().enumerate() {
            let v = p / t;
            out.push(if j % 2 == 0 { v.sin() } else { v.cos() } as f32);
        }
    };
    let mut out = Vec::with_capacity(h * w * 2 * num_pos_feats);
    for y in 0..h {
        let yp = (y + 1) as f64 / (h as f64 + eps) * scale;
        for x in 0..w {
            let xp = (x + 1) as f64 / (w as f64 + eps) * scale;
            feats(yp, &mut out);
            feats(xp, &mut out);
        }
    }
    out
}

/// [`sine_2d`] for a `hidden`-wide model (`num_pos_feats = hidden / 2`, temperature 10000, as
/// ACT's `build_position_encoding`), as a `[h * w, hidden]` tensor.
pub fn sine_2d_tensor(h: usize, w: usize, hidden: usize, device: &Device) -> Tensor<2> {
    let v = sine_2d(h, w, hidden / 2, 10000.0);
    Tensor::from_data(TensorData::new(v, [h * w, hidden]), device)
}

/// ACT's `get_sinusoid_encoding_table(n_position, d_hid)`: row `p`, column `j` is
/// `sin(p / 10000^(2 floor(j / 2) / d))` for even `j` and `cos` of the same for odd `j`.
pub fn sinusoid_table(n: usize, d: usize) -> Vec<f32> {
    let mut out = Vec::with_capacity(n * d);
    for p in 0..n {
        for j in 0..d {
            let angle = p as f64 / 10000f64.powf((2 * (j / 2)) as f64 / d as f64);
            out.push(if j % 2 == 0 { angle.sin() } else { angle.cos() } as f32);
        }
    }
    out
}

/// [`sinusoid_table`] as an `[n, d]` tensor.
pub fn sinusoid_table_tensor(n: usize, d: usize, device: &Device) -> Tensor<2> {
    Tensor::from_data(TensorData::new(sinusoid_table(n, d), [n, d]), device)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Values written out by hand from DETR's formula for a 2 x 3 map with 4 features per axis
    /// (hidden 8): `t = [1, 1, 100, 100]` at temperature 10000.
    #[test]
    fn sine_2d_matches_detr_by_hand() {
        let (h, w, f) = (2, 3, 4);
        let pe = sine_2d(h, w, f, 10000.0);
        assert_eq!(pe.len(), h * w * 2 * f);
        let tau = 2.0 * std::f64::consts::PI;
        // Token (y = 1, x = 0) is row 1 * 3 + 0 = 3.
        let y = 2.0 / (2.0 + 1e-6) * tau;
        let x = 1.0 / (3.0 + 1e-6) * tau;
        let want = [
            y.sin(),
            y.cos(),
            (y / 100.0).sin(),
            (y / 100.0).cos(),
            x.sin(),
            x.cos(),
            (x / 100.0).sin(),
            (x / 100.0).cos(),
        ];
        let row = &pe[3 * 8..4 * 8];
        for (a, b) in row.iter().zip(want) {
            assert!((*a as f64 - b).abs() < 1e-6, "{row:?} vs {want:?}");
        }
        // The last row of the map sits at y' = 2 pi (up to eps): sin ~ 0, cos ~ 1.
        assert!(row[0].abs() < 1e-4 && (row[1] - 1.0).abs() < 1e-6);
    }

    #[test]
    fn sinusoid_table_matches_act_by_hand() {
        let t = sinusoid_table(3, 4);
        // p = 0: sin 0, cos 0, sin 0, cos 0.
        assert_eq!(&t[0..4], &[0.0, 1.0, 0.0, 1.0]);
        // p = 2: sin 2, cos 2, sin(2 / 100), cos(2 / 100).
        let want = [2f64.sin(), 2f64.cos(), 0.02f64.sin(), 0.02f64.cos()];
        for (a, b) in t[8..12].iter().zip(want) {
            assert!((*a as f64 - b).abs() < 1e-7);
        }
    }
}
