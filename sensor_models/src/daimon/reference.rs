//! The unoptimized reference of a Daimon frame, for tests only: the field and the camera
//! exactly as they were before the optimizations of the fast path (whole-grid complex FFTs
//! and a whole-grid contact solve, [`crate::elastic::reference`]; every pixel interpolated on
//! its own; the blurs summed pixel by pixel; no buffer reused), over the model's own
//! parameters and kernels, so that a test can pin the fast path's agreement with it.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use super::{Daimon, DaimonField};
use crate::contact::{Contact, Grid};
use crate::elastic::HalfSpaceSolution;
use crate::elastic::reference::Reference;
use crate::observation::{DAIMON_SIZE, DaimonObservation};
use crate::traction::{Traction, traction, traction_of};

/// The reference path over one model.
pub(crate) struct ReferenceDaimon<'a> {
    model: &'a Daimon,
    solver: Reference,
}

impl<'a> ReferenceDaimon<'a> {
    pub(crate) fn new(model: &'a Daimon) -> Self {
        Self {
            model,
            solver: Reference::new(&model.solver),
        }
    }

    fn solve(&self, contact: &Contact) -> HalfSpaceSolution {
        // Every cell of the solver grid sampled (no footprint box).
        let grid = *self.model.solver.grid();
        let r = contact.relief();
        let relief: Vec<f64> = (0..grid.len())
            .map(|k| r.at(grid.x(k % grid.nx), grid.y(k / grid.nx)))
            .collect();
        let p = &self.model.params;
        self.solver.solve(
            &relief,
            contact.normal_force,
            p.solver_tolerance,
            p.solver_max_iterations,
        )
    }

    /// The noise-free deformation field of `contact`.
    pub(crate) fn field(&self, contact: &Contact) -> DaimonField {
        let n_out = DAIMON_SIZE * DAIMON_SIZE;
        // Without contact the solve returns at once with zero pressure.
        let solution = self.solve(contact);
        if !contact.is_touching() {
            return DaimonField {
                solution,
                depth: vec![0.0; n_out],
                shear_x: vec![0.0; n_out],
                shear_y: vec![0.0; n_out],
            };
        }
        let p = &solution.contact.pressure;
        let (qx, qy) = match traction_of(contact, self.model.solver.grid(), p) {
            Traction::Proportional(_) => traction(contact, p),
            Traction::Field { qx, qy } => (qx, qy),
        };
        let disp = self.solver.displacement(p, &qx, &qy);
        let coarse = *self.model.solver.grid();
        let out = self.model.output_grid();
        let mut depth = upsample(&disp.uz, &coarse, &out);
        let shear_x = upsample(&disp.ux, &coarse, &out);
        let shear_y = upsample(&disp.uy, &coarse, &out);
        // Inside (and just around) the contact the gel takes the indentor's exact shape at the
        // output resolution: depth >= approach - relief wherever the indentor is lower.
        let touching = dilate(
            &p.iter().map(|&v| v > 0.0).collect::<Vec<_>>(),
            coarse.nx,
            coarse.ny,
        );
        let relief = contact.relief();
        let approach = solution.contact.approach;
        let scale = coarse.nx as f64 / out.nx as f64;
        for j in 0..out.ny {
            let cj = ((j as f64 + 0.5) * scale) as usize;
            for i in 0..out.nx {
                let ci = ((i as f64 + 0.5) * scale) as usize;
                if touching[cj.min(coarse.ny - 1) * coarse.nx + ci.min(coarse.nx - 1)] {
                    let k = j * out.nx + i;
                    depth[k] = depth[k].max(approach - relief.at(out.x(i), out.y(j)));
                }
            }
        }
        DaimonField {
            solution,
            depth,
            shear_x,
            shear_y,
        }
    }

    /// The observation the camera and vendor software would report for `field`.
    pub(crate) fn image(&self, field: &DaimonField, rng: &mut ChaCha8Rng) -> DaimonObservation {
        let n = DAIMON_SIZE;
        let to_mm = |v: &[f64]| v.iter().map(|x| (x * 1e3) as f32).collect::<Vec<f32>>();
        let mut depth = blur(&to_mm(&field.depth), n, &self.model.blur);
        let mut sx = blur(&to_mm(&field.shear_x), n, &self.model.blur);
        let mut sy = blur(&to_mm(&field.shear_y), n, &self.model.blur);
        let p = &self.model.params;
        let step = p.depth_step_mm as f32;
        // The reconstruction's errors: one correlated field per channel, drawn in the order
        // depth, shear x, shear y.
        let px_mm = p.width * 1e3 / n as f64;
        let sigma_px = 0.5 * p.noise_correlation_mm / px_mm;
        let noise_depth = correlated_noise(n, sigma_px, rng);
        for (v, e) in depth.iter_mut().zip(noise_depth) {
            let noisy = *v + p.depth_noise_mm as f32 * e;
            *v = if step > 0.0 {
                (noisy / step).round() * step
            } else {
                noisy
            };
        }
        for channel in [&mut sx, &mut sy] {
            let noise = correlated_noise(n, sigma_px, rng);
            for (v, e) in channel.iter_mut().zip(noise) {
                *v += p.shear_noise_mm as f32 * e;
            }
        }
        let mut image = Vec::with_capacity(n * n * 3);
        for k in 0..n * n {
            image.extend_from_slice(&[depth[k], sx[k], sy[k]]);
        }
        DaimonObservation { image }
    }
}

/// Bilinear resampling of a cell-centred field from `from` to `to` (same extent).
fn upsample(v: &[f64], from: &Grid, to: &Grid) -> Vec<f64> {
    let mut out = Vec::with_capacity(to.len());
    let (sx, sy) = (from.nx as f64 / to.nx as f64, from.ny as f64 / to.ny as f64);
    for j in 0..to.ny {
        let fy = ((j as f64 + 0.5) * sy - 0.5).clamp(0.0, (from.ny - 1) as f64);
        let (y0, ty) = (fy.floor() as usize, fy.fract());
        let y1 = (y0 + 1).min(from.ny - 1);
        for i in 0..to.nx {
            let fx = ((i as f64 + 0.5) * sx - 0.5).clamp(0.0, (from.nx - 1) as f64);
            let (x0, tx) = (fx.floor() as usize, fx.fract());
            let x1 = (x0 + 1).min(from.nx - 1);
            let at = |x: usize, y: usize| v[y * from.nx + x];
            let top = at(x0, y0) * (1.0 - tx) + at(x1, y0) * tx;
            let bot = at(x0, y1) * (1.0 - tx) + at(x1, y1) * tx;
            out.push(top * (1.0 - ty) + bot * ty);
        }
    }
    out
}

/// A mask grown by one cell in each direction.
fn dilate(mask: &[bool], nx: usize, ny: usize) -> Vec<bool> {
    let mut out = mask.to_vec();
    for j in 0..ny {
        for i in 0..nx {
            if mask[j * nx + i] {
                for (dj, di) in [
                    (-1i64, 0i64),
                    (1, 0),
                    (0, -1),
                    (0, 1),
                    (-1, -1),
                    (-1, 1),
                    (1, -1),
                    (1, 1),
                ] {
                    let (y, x) = (j as i64 + dj, i as i64 + di);
                    if y >= 0 && x >= 0 && (y as usize) < ny && (x as usize) < nx {
                        out[y as usize * nx + x as usize] = true;
                    }
                }
            }
        }
    }
    out
}

/// Normalized Gaussian taps for standard deviation `sigma` (px); a single tap when 0.
fn gaussian_taps(sigma: f64) -> Vec<f32> {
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

/// Separable blur of an `n x n` image with edge clamping.
fn blur(img: &[f32], n: usize, taps: &[f32]) -> Vec<f32> {
    if taps.len() == 1 || img.iter().all(|&v| v == 0.0) {
        return img.to_vec();
    }
    let r = taps.len() / 2;
    // Horizontal pass on a row padded by clamping, then the vertical pass on padded rows.
    let mut tmp = vec![0.0f32; n * n];
    let mut line = vec![0.0f32; n + 2 * r];
    for j in 0..n {
        let row = &img[j * n..(j + 1) * n];
        line[..r].fill(row[0]);
        line[r..r + n].copy_from_slice(row);
        line[r + n..].fill(row[n - 1]);
        for (i, out) in tmp[j * n..(j + 1) * n].iter_mut().enumerate() {
            *out = taps
                .iter()
                .zip(&line[i..i + taps.len()])
                .map(|(t, v)| t * v)
                .sum();
        }
    }
    let mut dst = vec![0.0f32; n * n];
    for j in 0..n {
        let out = &mut dst[j * n..(j + 1) * n];
        for (k, t) in taps.iter().enumerate() {
            let src = (j + k).saturating_sub(r).min(n - 1);
            for (o, v) in out.iter_mut().zip(&tmp[src * n..(src + 1) * n]) {
                *o += t * v;
            }
        }
    }
    dst
}

/// A stationary Gaussian random field on an `n x n` image, unit variance, with Gaussian
/// autocorrelation `exp(-r^2 / (4 sigma_px^2))` (white noise blurred by a Gaussian of standard
/// deviation `sigma_px` px, so the 1/e correlation length is `2 sigma_px`); white noise when
/// `sigma_px` is below half a pixel.
///
/// Cheap: the white noise is drawn and blurred on a grid `c = floor(sigma_px / 2)` times
/// coarser (a separable blur, "valid" convolution over a margin, so the field is stationary up
/// to the edges) and interpolated bilinearly, with the interpolation's slight variance loss
/// between nodes compensated exactly. Draws `(m + 2 r)^2` standard normals from `rng`, row by
/// row, `m ~ n / c` nodes and `r` the blur radius.
fn correlated_noise(n: usize, sigma_px: f64, rng: &mut ChaCha8Rng) -> Vec<f32> {
    if sigma_px < 0.5 {
        return (0..n * n)
            .map(|_| rng.sample::<f32, _>(StandardNormal))
            .collect();
    }
    // The lattice is the model's ([`super::camera::noise_lattice`]); the rest is drawn,
    // blurred and interpolated straightforwardly.
    let (c, node_sigma) = super::camera::noise_lattice(sigma_px);
    let taps = gaussian_taps(node_sigma);
    let r = taps.len() / 2;
    // Coarse nodes at fine pixels 0, c, 2c, ...; one more for the last interpolation cell.
    let m = (n - 1) / c + 2;
    let w = m + 2 * r;
    let white: Vec<f32> = (0..w * w)
        .map(|_| rng.sample::<f32, _>(StandardNormal))
        .collect();
    // Horizontal then vertical valid convolution: w x w -> w x m -> m x m.
    let mut tmp = vec![0.0f32; w * m];
    for j in 0..w {
        let row = &white[j * w..(j + 1) * w];
        for (i, o) in tmp[j * m..(j + 1) * m].iter_mut().enumerate() {
            *o = taps.iter().zip(&row[i..]).map(|(t, v)| t * v).sum();
        }
    }
    let mut coarse = vec![0.0f32; m * m];
    for (k, t) in taps.iter().enumerate() {
        for j in 0..m {
            let src = &tmp[(j + k) * m..(j + k + 1) * m];
            for (o, v) in coarse[j * m..(j + 1) * m].iter_mut().zip(src) {
                *o += t * v;
            }
        }
    }
    // Unit variance: the blurred field's variance is (sum of squared taps)^2; its
    // correlation between neighbouring nodes is rho1.
    let s2: f32 = taps.iter().map(|t| t * t).sum();
    let rho1 = taps.windows(2).map(|p| p[0] * p[1]).sum::<f32>() / s2;
    // Bilinear weights along one axis for each fine index, with the 1-D variance of the
    // interpolated value (1-u)^2 + u^2 + 2 u (1-u) rho1 folded into the normalisation (the
    // correlation is separable, so the 2-D variance is the product).
    let axis: Vec<(usize, f32, f32)> = (0..n)
        .map(|i| {
            let (i0, u) = (i / c, (i % c) as f32 / c as f32);
            let var = (1.0 - u).powi(2) + u * u + 2.0 * u * (1.0 - u) * rho1;
            let norm = 1.0 / var.sqrt();
            (i0, (1.0 - u) * norm, u * norm)
        })
        .collect();
    let mut out = Vec::with_capacity(n * n);
    for &(j0, a0, a1) in &axis {
        let (r0, r1) = (
            &coarse[j0 * m..(j0 + 1) * m],
            &coarse[(j0 + 1) * m..(j0 + 2) * m],
        );
        for &(i0, b0, b1) in &axis {
            let v = a0 * (b0 * r0[i0] + b1 * r0[i0 + 1]) + a1 * (b0 * r1[i0] + b1 * r1[i0 + 1]);
            out.push(v / s2);
        }
    }
    out
}
