//! The camera and the vendor's reconstruction: optical blur, spatially correlated depth and
//! shear errors, depth quantization.
//!
//! Written for speed, with the arithmetic of the straightforward forms kept operation for
//! operation (the same products summed in the same order), so the results are the same to
//! the bit: each convolution loops over its taps outside and over pixels inside, which the
//! compiler vectorizes, instead of summing each pixel's taps in turn; bilinear interpolation
//! interpolates each coarse row once along x and then blends rows; rounding is done without
//! a library call. Everything here is inlined into `Daimon::camera`, which is compiled for
//! both SSE2 and AVX2.

use rand_chacha::ChaCha8Rng;

use super::normal::fill_standard_normal;

/// Normalized Gaussian taps for standard deviation `sigma` (px); a single tap when 0.
pub(super) fn gaussian_taps(sigma: f64) -> Vec<f32> {
    if sigma <= 0.0 {
        return vec![1.0];
    }
    let r = (3.0 * sigma).ceil() as i64;
    let taps: Vec<f64> = (-r..=r)
        .map(|k| (-(k * k) as f64 / (2.0 * sigma * sigma)).exp())
        .collect();
    let s: f64 = taps.iter().sum();
    taps.iter().map(|t| (t / s) as f32).collect()
}

/// Output values per block of [`weighted_sum`]: two AVX2 registers of `f32`.
pub(super) const LANES: usize = 16;

/// `out[i] = sum_k taps[k] * src(k)[i]` for every `i` of `out`, summed in tap order: from
/// the first product, or from `0.0 + ` the first product when `from_zero` (as a zeroed
/// accumulator would; the two differ in the sign of a zero sum).
///
/// Each block of [`LANES`] outputs is summed over all the taps in registers and stored once,
/// instead of the whole line being read and written back once per tap: the same products
/// summed in the same order, so the same results to the bit.
#[inline(always)]
pub(super) fn weighted_sum<'a>(
    taps: &[f32],
    src: impl Fn(usize) -> &'a [f32],
    out: &mut [f32],
    from_zero: bool,
) {
    let n = out.len();
    let first = src(0);
    let start = |t: f32, v: f32| if from_zero { 0.0 + t * v } else { t * v };
    let full = n - n % LANES;
    for (b, o) in out[..full].chunks_exact_mut(LANES).enumerate() {
        sum_block(taps, &src, b * LANES, from_zero, o);
    }
    // The last outputs as one more block ending at the line's end, overlapping the one
    // before: the outputs both compute come out the same, summed the same way.
    if full < n && n >= LANES {
        sum_block(taps, &src, n - LANES, from_zero, &mut out[n - LANES..]);
        return;
    }
    for i in full..n {
        let mut a = start(taps[0], first[i]);
        for (k, &t) in taps.iter().enumerate().skip(1) {
            a += t * src(k)[i];
        }
        out[i] = a;
    }
}

/// Outputs `i .. i + LANES` of [`weighted_sum`] into `o`.
#[inline(always)]
fn sum_block<'a>(
    taps: &[f32],
    src: &impl Fn(usize) -> &'a [f32],
    i: usize,
    from_zero: bool,
    o: &mut [f32],
) {
    let mut acc = [0.0f32; LANES];
    for (a, &v) in acc.iter_mut().zip(&src(0)[i..i + LANES]) {
        *a = if from_zero {
            0.0 + taps[0] * v
        } else {
            taps[0] * v
        };
    }
    for (k, &t) in taps.iter().enumerate().skip(1) {
        for (a, &v) in acc.iter_mut().zip(&src(k)[i..i + LANES]) {
            *a += t * v;
        }
    }
    o.copy_from_slice(&acc);
}

/// `out[i] = sum_k taps[k] * line[i + k]` for every `i` of `out` ("valid" correlation),
/// summed in tap order from the first product (as `Iterator::sum` of the products would).
#[inline(always)]
pub(super) fn correlate(line: &[f32], taps: &[f32], out: &mut [f32]) {
    weighted_sum(taps, |k| &line[k..], out, false);
}

/// Buffers of the camera stage, kept between frames (see [`super::Frame`]).
#[derive(Debug, Default)]
pub(super) struct CameraScratch {
    pub(super) tmp: Vec<f32>,
    pub(super) line: Vec<f32>,
    pub(super) white: Vec<f32>,
    pub(super) coarse: Vec<f32>,
    pub(super) along_x: Vec<f32>,
    /// One channel's noise field.
    pub(super) noise: Vec<f32>,
}

/// `v` resized to `len` (its old contents are left as they were: every user overwrites or
/// fills it).
#[inline(always)]
pub(super) fn sized(v: &mut Vec<f32>, len: usize) -> &mut [f32] {
    v.resize(len, 0.0);
    &mut v[..len]
}

/// The `n x n` field `src` (m) in millimetres (f32), blurred by the separable `taps` with
/// edge clamping, into `out`.
#[inline(always)]
pub(super) fn blur_mm(src: &[f64], n: usize, taps: &[f32], out: &mut [f32], s: &mut CameraScratch) {
    let to_mm = |x: f64| (x * 1e3) as f32;
    if taps.len() == 1 || src.iter().all(|&v| v == 0.0) {
        for (o, &v) in out.iter_mut().zip(src) {
            *o = to_mm(v);
        }
        return;
    }
    let r = taps.len() / 2;
    // Horizontal pass on a row padded by clamping, then the vertical pass on padded rows.
    let tmp = sized(&mut s.tmp, n * n);
    let line = sized(&mut s.line, n + 2 * r);
    for (row, t) in src.chunks_exact(n).zip(tmp.chunks_exact_mut(n)) {
        line[..r].fill(to_mm(row[0]));
        for (l, &v) in line[r..r + n].iter_mut().zip(row) {
            *l = to_mm(v);
        }
        line[r + n..].fill(to_mm(row[n - 1]));
        correlate(line, taps, t);
    }
    for (j, o) in out.chunks_exact_mut(n).enumerate() {
        // The sums start from 0.0 (not from the first product: the sign of a zero).
        let tmp = &*tmp;
        let row = |k: usize| &tmp[(j + k).saturating_sub(r).min(n - 1) * n..][..n];
        weighted_sum(taps, row, o, true);
    }
}

/// The fewest nodes per standard deviation of the field that the correlated noise's lattice
/// keeps (see [`noise_lattice`]).
const MIN_NODE_SIGMA: f64 = 1.5;

/// The lattice [`correlated_noise`] draws on for a field of Gaussian autocorrelation with
/// standard deviation `sigma_px` (px): nodes every `c` pixels, and the standard deviation of
/// the Gaussian that blurs the nodes' white noise, in nodes.
///
/// Bilinear interpolation from nodes `c` px apart smooths the field further, by a variance
/// of `(c^2 - 1) / 6` px^2 on average over a cell (the mean of `u (1 - u) c^2` over the
/// cell's offsets `u = p / c`), so the nodes' blur makes up the rest of `sigma_px^2` and the
/// field's autocorrelation keeps its width. The lattice is the coarsest whose blur still
/// spans [`MIN_NODE_SIGMA`] nodes: there the correlation at every lag is within 0.005 of the
/// target on average over positions, and varies with the position in a cell by less than
/// 0.05 (`tests::the_correlated_noise_has_the_stated_autocorrelation` computes both exactly).
pub(super) fn noise_lattice(sigma_px: f64) -> (usize, f64) {
    let node_sigma = |c: usize| {
        (sigma_px * sigma_px - (c * c - 1) as f64 / 6.0)
            .max(0.0)
            .sqrt()
            / c as f64
    };
    let mut c = 1;
    while node_sigma(c + 1) >= MIN_NODE_SIGMA {
        c += 1;
    }
    (c, node_sigma(c))
}

/// Bilinear weights along one axis of [`correlated_noise`] for each of `n` fine indices: the
/// node to its left and the two weights, with the 1-D variance of the interpolated value
/// `(1-u)^2 + u^2 + 2 u (1-u) rho1` (`rho1` the correlation of neighbouring nodes) folded into
/// the normalisation (the correlation is separable, so the 2-D variance is the product).
pub(super) fn noise_axis(n: usize, c: usize, rho1: f32) -> Vec<(usize, f32, f32)> {
    (0..n)
        .map(|i| {
            let (i0, u) = (i / c, (i % c) as f32 / c as f32);
            let var = (1.0 - u).powi(2) + u * u + 2.0 * u * (1.0 - u) * rho1;
            let norm = 1.0 / var.sqrt();
            (i0, (1.0 - u) * norm, u * norm)
        })
        .collect()
}

/// A stationary Gaussian random field on an `n x n` image, unit variance, with Gaussian
/// autocorrelation `exp(-r^2 / (4 sigma_px^2))` (white noise blurred by a Gaussian of standard
/// deviation `sigma_px` px, so the 1/e correlation length is `2 sigma_px`); white noise when
/// `sigma_px` is below half a pixel. Written into `out` (`n * n`).
///
/// Cheap: the white noise is drawn and blurred on a lattice `c` times coarser
/// ([`noise_lattice`]; a separable blur, "valid" convolution over a margin, so the field is
/// stationary up to the edges) and interpolated bilinearly, with the interpolation's slight
/// variance loss between nodes compensated exactly. Draws `(m + 2 r)^2` standard normals from
/// `rng`, row by row, `m ~ n / c` nodes and `r` the blur radius.
#[inline(always)]
pub(super) fn correlated_noise(
    n: usize,
    sigma_px: f64,
    rng: &mut ChaCha8Rng,
    out: &mut [f32],
    s: &mut CameraScratch,
) {
    if sigma_px < 0.5 {
        fill_standard_normal(rng, out);
        return;
    }
    let (c, node_sigma) = noise_lattice(sigma_px);
    let taps = gaussian_taps(node_sigma);
    let r = taps.len() / 2;
    // Coarse nodes at fine pixels 0, c, 2c, ...; one more for the last interpolation cell.
    let m = (n - 1) / c + 2;
    let w = m + 2 * r;
    let white = sized(&mut s.white, w * w);
    fill_standard_normal(rng, white);
    // Horizontal then vertical valid convolution: w x w -> w x m -> m x m.
    let tmp = sized(&mut s.tmp, w * m);
    for (row, t) in white.chunks_exact(w).zip(tmp.chunks_exact_mut(m)) {
        correlate(row, &taps, t);
    }
    let coarse = sized(&mut s.coarse, m * m);
    let tmp = &*tmp;
    for (j, dst) in coarse.chunks_exact_mut(m).enumerate() {
        // From 0.0, as a zeroed accumulator would.
        weighted_sum(&taps, |k| &tmp[(j + k) * m..(j + k + 1) * m], dst, true);
    }
    // Unit variance: the blurred field's variance is (sum of squared taps)^2; its
    // correlation between neighbouring nodes is rho1.
    let s2: f32 = taps.iter().map(|t| t * t).sum();
    let rho1 = taps.windows(2).map(|p| p[0] * p[1]).sum::<f32>() / s2;
    let axis = noise_axis(n, c, rho1);
    // Each coarse row interpolated along x once, then the rows blended.
    let along_x = sized(&mut s.along_x, m * n);
    for (row, ax) in coarse.chunks_exact(m).zip(along_x.chunks_exact_mut(n)) {
        match c {
            1 => interpolate_row::<1>(row, &axis, ax),
            2 => interpolate_row::<2>(row, &axis, ax),
            3 => interpolate_row::<3>(row, &axis, ax),
            4 => interpolate_row::<4>(row, &axis, ax),
            _ => interpolate_row::<0>(row, &axis, ax),
        }
    }
    for (o, &(j0, a0, a1)) in out.chunks_exact_mut(n).zip(&axis) {
        let (r0, r1) = (
            &along_x[j0 * n..(j0 + 1) * n],
            &along_x[(j0 + 1) * n..(j0 + 2) * n],
        );
        for ((o, x0), x1) in o.iter_mut().zip(r0).zip(r1) {
            *o = (a0 * x0 + a1 * x1) / s2;
        }
    }
}

/// `ax[i] = b0 * row[i0] + b1 * row[i0 + 1]` with `(i0, b0, b1) = axis[i]`, for the
/// `axis` of [`correlated_noise`] with `C` fine pixels per coarse cell (0: any other
/// count): the weights repeat with period `C` and `i0` steps by one per period, so each
/// period is one block of `C` outputs from two neighbouring nodes, without reading `axis` per
/// pixel (the same products and sums).
#[inline(always)]
fn interpolate_row<const C: usize>(row: &[f32], axis: &[(usize, f32, f32)], ax: &mut [f32]) {
    let full = if C == 0 { 0 } else { ax.len() - ax.len() % C };
    if C > 0 {
        let b0: [f32; C] = std::array::from_fn(|p| axis[p].1);
        let b1: [f32; C] = std::array::from_fn(|p| axis[p].2);
        for ((o, a), b) in ax[..full]
            .chunks_exact_mut(C.max(1))
            .zip(row)
            .zip(&row[1..])
        {
            for p in 0..C {
                o[p] = b0[p] * a + b1[p] * b;
            }
        }
    }
    for (a, &(i0, b0, b1)) in ax[full..].iter_mut().zip(&axis[full..]) {
        *a = b0 * row[i0] + b1 * row[i0 + 1];
    }
}

/// `x.round()` (half away from zero) to the bit, without the library call the baseline
/// x86-64 target makes for it, and without branches, so that loops over it vectorize: the
/// truncation toward zero is exact below 2^23, beyond which every `f32` is an integer already
/// (and NaN and the infinities pass through).
#[inline(always)]
pub(super) fn round(x: f32) -> f32 {
    let small = x.abs() < 8_388_608.0; // false for NaN
    let xs = if small { x } else { 0.0 };
    // SAFETY: `xs` is finite and below 2^23 in magnitude, well within `i32`.
    let t = unsafe { xs.to_int_unchecked::<i32>() } as f32;
    let f = xs - t;
    let up = if f >= 0.5 { 1.0 } else { 0.0 };
    let down = if f <= -0.5 { 1.0 } else { 0.0 };
    // The sign of a zero result too: round(-0.3) is -0.
    let r = (t + up - down).copysign(x);
    if small { r } else { x }
}

#[cfg(test)]
mod tests {
    use super::{gaussian_taps, noise_axis, noise_lattice, round};

    #[test]
    fn the_correlated_noise_has_the_stated_autocorrelation() {
        // The generator's exact correlation between fine pixels `i` and `i + lag` along one
        // axis (the 2-D one is the product of the two axes'): the nodes' covariance is the
        // autocorrelation of the taps that blur their white noise, the interpolation weights
        // are `noise_axis`'s. Against the target exp(-(lag / (2 sigma))^2): the mean over
        // positions within 0.005 at every lag up to three correlation lengths, the variation
        // with the position in a lattice cell under 0.05, the variance 1. From 0.8 px up (at
        // half a pixel, the threshold of white noise, three taps cannot be Gaussian).
        let n = 224;
        for sigma in [0.8, 1.5, 2.5, 3.3, 0.5 / (24.0 / 224.0), 6.0, 9.0, 20.0] {
            let (c, node_sigma) = noise_lattice(sigma);
            let taps: Vec<f64> = gaussian_taps(node_sigma)
                .iter()
                .map(|&t| t.into())
                .collect();
            let s2: f64 = taps.iter().map(|t| t * t).sum();
            let cov = |d: i64| -> f64 {
                let d = d.unsigned_abs() as usize;
                taps.iter()
                    .zip(taps.iter().skip(d))
                    .map(|(a, b)| a * b)
                    .sum::<f64>()
                    / s2
            };
            let rho1 = (cov(1)) as f32;
            let axis = noise_axis(n, c, rho1);
            let corr = |i: usize, j: usize| -> f64 {
                let ((p, a0, a1), (q, b0, b1)) = (axis[i], axis[j]);
                let (a0, a1, b0, b1) = (a0 as f64, a1 as f64, b0 as f64, b1 as f64);
                let d = p as i64 - q as i64;
                a0 * b0 * cov(d) + a0 * b1 * cov(d - 1) + a1 * b0 * cov(d + 1) + a1 * b1 * cov(d)
            };
            let ell = 2.0 * sigma;
            let (mut worst_mean, mut worst_spread) = (0.0f64, 0.0f64);
            for lag in 0..=(3.0 * ell) as usize {
                let v: Vec<f64> = (0..n - lag).map(|i| corr(i, i + lag)).collect();
                let mean = v.iter().sum::<f64>() / v.len() as f64;
                let (lo, hi) = v
                    .iter()
                    .fold((f64::MAX, f64::MIN), |(l, h), &x| (l.min(x), h.max(x)));
                let target = (-(lag as f64 / ell).powi(2)).exp();
                worst_mean = worst_mean.max((mean - target).abs());
                worst_spread = worst_spread.max(hi - lo);
                if lag == 0 {
                    assert!(
                        (lo - 1.0).abs() < 1e-5 && (hi - 1.0).abs() < 1e-5,
                        "{sigma}: {lo} {hi}"
                    );
                }
            }
            println!(
                "sigma {sigma:.3} px: nodes every {c} px, blur {node_sigma:.3} nodes; mean within \
                 {worst_mean:.4}, position spread {worst_spread:.4}"
            );
            assert!(worst_mean < 0.005, "{sigma}: {worst_mean}");
            assert!(worst_spread < 0.05, "{sigma}: {worst_spread}");
        }
    }

    #[test]
    fn round_is_the_library_round_to_the_bit() {
        let mut x = -3000.0f32;
        let special = [
            0.5,
            -0.5,
            1.5,
            -2.5,
            0.49999997,
            -0.49999997,
            8_388_607.5,
            8_388_608.0,
            1e10,
            -0.0,
            0.0,
            1e-30,
            -1e-30,
        ];
        for &s in &special {
            assert_eq!(round(s).to_bits(), s.round().to_bits(), "{s}");
        }
        assert!(round(f32::NAN).is_nan());
        while x < 3000.0 {
            assert_eq!(round(x).to_bits(), x.round().to_bits(), "{x}");
            x += 0.0371;
        }
    }
}
