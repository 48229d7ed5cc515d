//! The unoptimized reference of the half-space computations, for tests only: the solve and
//! the displacement fields exactly as they were before the window FFTs, the traction-free
//! factorization and the real-to-complex transforms (every convolution a complex 2-D FFT of
//! the whole `2 nx x 2 ny` padded grid, the contact solve iterated on the whole grid). The
//! kernels are the model's own, so a test comparing the two paths checks the fast
//! arithmetic alone.

use rustfft::num_complex::Complex64;
use rustfft::{Fft, FftPlanner};
use std::sync::Arc;

use super::solve::winkler_start;
use super::{ContactSolution, HalfSpace, HalfSpaceSolution, SurfaceDisplacement};
use crate::contact::Grid;

/// A 2-D FFT over a `(2 ny) x (2 nx)` zero-padded buffer, for linear convolution on an
/// `ny x nx` grid.
struct Fft2 {
    w: usize,
    h: usize,
    row_fwd: Arc<dyn Fft<f64>>,
    row_inv: Arc<dyn Fft<f64>>,
    col_fwd: Arc<dyn Fft<f64>>,
    col_inv: Arc<dyn Fft<f64>>,
}

impl Fft2 {
    fn new(w: usize, h: usize) -> Self {
        let mut p = FftPlanner::new();
        Self {
            w,
            h,
            row_fwd: p.plan_fft_forward(w),
            row_inv: p.plan_fft_inverse(w),
            col_fwd: p.plan_fft_forward(h),
            col_inv: p.plan_fft_inverse(h),
        }
    }

    /// Forward transform of a row-major `h x w` buffer whose rows from `rows` on are zero.
    /// The spectrum comes back column-major (index `x * h + y`), the layout every spectrum of
    /// this type shares, so columns are contiguous for both passes.
    fn forward(&self, mut buf: Vec<Complex64>, rows: usize) -> Vec<Complex64> {
        let (w, h) = (self.w, self.h);
        // Rows past `rows` are zero and transform to zero: skip them.
        self.row_fwd.process(&mut buf[..rows * w]);
        let mut cols = vec![Complex64::default(); w * h];
        for y in 0..rows {
            for x in 0..w {
                cols[x * h + y] = buf[y * w + x];
            }
        }
        self.col_fwd.process(&mut cols);
        cols
    }

    /// Inverse transform of a column-major spectrum, keeping the real part of the first
    /// `rows` rows and `cols` columns (row-major, `rows x cols`).
    fn inverse_crop(&self, mut spec: Vec<Complex64>, rows: usize, cols: usize) -> Vec<f64> {
        let (w, h) = (self.w, self.h);
        self.col_inv.process(&mut spec);
        let mut buf = vec![Complex64::default(); rows * w];
        for x in 0..w {
            for y in 0..rows {
                buf[y * w + x] = spec[x * h + y];
            }
        }
        self.row_inv.process(&mut buf);
        let s = 1.0 / (w * h) as f64;
        let mut out = Vec::with_capacity(rows * cols);
        for y in 0..rows {
            out.extend(buf[y * w..y * w + cols].iter().map(|c| c.re * s));
        }
        out
    }
}

/// The reference path over one [`HalfSpace`]'s kernels.
pub(crate) struct Reference {
    grid: Grid,
    fft: Fft2,
    spectra: Vec<Vec<Complex64>>,
    /// The normal kernel at offset zero (m/Pa).
    self_compliance: f64,
}

impl Reference {
    /// The reference of `model` (its kernels, transformed on the whole padded grid).
    pub(crate) fn new(model: &HalfSpace) -> Self {
        let grid = *model.grid();
        let (w, h) = (2 * grid.nx, 2 * grid.ny);
        let fft = Fft2::new(w, h);
        let spectra = model
            .plans
            .spatial()
            .iter()
            .map(|s| fft.forward(s.iter().map(|&v| Complex64::new(v, 0.0)).collect(), h))
            .collect();
        let self_compliance = model.self_compliance();
        Self {
            grid,
            fft,
            spectra,
            self_compliance,
        }
    }

    fn spectrum_of(&self, field: &[f64]) -> Vec<Complex64> {
        let (w, nx) = (self.fft.w, self.grid.nx);
        let mut buf = vec![Complex64::default(); w * self.fft.h];
        for j in 0..self.grid.ny {
            for i in 0..nx {
                buf[j * w + i].re = field[j * nx + i];
            }
        }
        self.fft.forward(buf, self.grid.ny)
    }

    /// Inverse transform of `sum_k kernel_k * field_k` (spectra), cropped to the grid.
    fn combine(&self, terms: &[(usize, f64, &[Complex64])]) -> Vec<f64> {
        let mut acc = vec![Complex64::default(); terms[0].2.len()];
        for &(kernel, sign, spec) in terms {
            for ((a, k), s) in acc.iter_mut().zip(&self.spectra[kernel]).zip(spec) {
                *a += k * s * sign;
            }
        }
        self.fft.inverse_crop(acc, self.grid.ny, self.grid.nx)
    }

    /// Normal displacement (m, into the solid) under the pressure field `p` (Pa).
    pub(crate) fn normal_displacement(&self, p: &[f64]) -> Vec<f64> {
        let s = self.spectrum_of(p);
        self.combine(&[(0, 1.0, &s)])
    }

    /// All three surface displacements under pressure `p` and tractions `qx`, `qy` (Pa).
    pub(crate) fn displacement(&self, p: &[f64], qx: &[f64], qy: &[f64]) -> SurfaceDisplacement {
        let (sp, sx, sy) = (
            self.spectrum_of(p),
            self.spectrum_of(qx),
            self.spectrum_of(qy),
        );
        SurfaceDisplacement {
            uz: self.combine(&[(0, 1.0, &sp), (4, -1.0, &sx), (5, -1.0, &sy)]),
            ux: self.combine(&[(1, 1.0, &sx), (3, 1.0, &sy), (4, 1.0, &sp)]),
            uy: self.combine(&[(2, 1.0, &sy), (3, 1.0, &sx), (5, 1.0, &sp)]),
        }
    }

    /// The contact solve on the whole grid (the unoptimized [`HalfSpace::solve`]).
    pub(crate) fn solve(
        &self,
        relief: &[f64],
        force: f64,
        tol: f64,
        max_iter: usize,
    ) -> HalfSpaceSolution {
        let n = self.grid.len();
        let area = self.grid.cell_area();
        let covered: Vec<bool> = relief.iter().map(|h| h.is_finite()).collect();
        let n_cov = covered.iter().filter(|&&c| c).count();
        if force <= 0.0 || n_cov == 0 {
            return HalfSpaceSolution {
                contact: ContactSolution {
                    approach: 0.0,
                    pressure: vec![0.0; n],
                },
                uz: vec![0.0; n],
                iterations: 0,
            };
        }
        // The fast path's start (a Winkler bed as stiff as one cell of the solid).
        let h_fin: Vec<f64> = relief
            .iter()
            .map(|&h| if h.is_finite() { h } else { 1.0 })
            .collect();
        let mut p = winkler_start(self.self_compliance, relief, area, force);
        let mut t = vec![0.0; n];
        let mut g = vec![0.0; n];
        let mut g_old_norm = 1.0;
        let mut conj = false;
        let mut approach = 0.0;
        let mut iterations = 0;
        let mut uz = vec![0.0; n];
        for it in 0..max_iter {
            iterations = it + 1;
            uz = self.normal_displacement(&p);
            // Gap without the approach; its mean over the contact is the approach itself.
            let (mut sum, mut cnt) = (0.0, 0usize);
            for i in 0..n {
                g[i] = uz[i] + h_fin[i];
                if p[i] > 0.0 {
                    sum += g[i];
                    cnt += 1;
                }
            }
            approach = sum / cnt.max(1) as f64;
            let mut g_norm = 0.0;
            for i in 0..n {
                g[i] -= approach;
                if p[i] > 0.0 {
                    g_norm += g[i] * g[i];
                }
            }
            for i in 0..n {
                t[i] = if p[i] > 0.0 {
                    g[i] + if conj { g_norm / g_old_norm } else { 0.0 } * t[i]
                } else {
                    0.0
                };
            }
            g_old_norm = g_norm.max(1e-300);
            let mut r = self.normal_displacement(&t);
            let (mut rs, mut rc) = (0.0, 0usize);
            for i in 0..n {
                if p[i] > 0.0 {
                    rs += r[i];
                    rc += 1;
                }
            }
            let rmean = rs / rc.max(1) as f64;
            let (mut num, mut den) = (0.0, 0.0);
            for i in 0..n {
                r[i] -= rmean;
                if p[i] > 0.0 {
                    num += g[i] * t[i];
                    den += r[i] * t[i];
                }
            }
            let tau = if den.abs() > 0.0 { num / den } else { 0.0 };
            let mut overlap = false;
            for i in 0..n {
                if p[i] > 0.0 {
                    p[i] = (p[i] - tau * t[i]).max(0.0);
                } else if covered[i] && g[i] < 0.0 {
                    // Penetrating a free cell: bring it into the contact.
                    p[i] = -tau * g[i];
                    overlap = true;
                }
            }
            conj = !overlap;
            let total: f64 = p.iter().sum::<f64>() * area;
            if total <= 0.0 {
                break;
            }
            let scale = force / total;
            p.iter_mut().for_each(|v| *v *= scale);
            // Complementarity error: pressure times gap, relative to the load times approach.
            let err: f64 = (0..n)
                .filter(|&i| p[i] > 0.0)
                .map(|i| p[i] * g[i].abs())
                .sum::<f64>()
                * area;
            if err <= tol * force * approach.abs().max(1e-9) && it > 0 {
                uz = self.normal_displacement(&p);
                break;
            }
        }
        HalfSpaceSolution {
            contact: ContactSolution {
                approach,
                pressure: p,
            },
            uz,
            iterations,
        }
    }
}
