//! Linear convolution of surface loads with the shift-invariant surface kernels of a
//! [`super::HalfSpace`], by real-to-complex FFTs sized to the window of the grid that a
//! computation needs.
//!
//! A window of `bx x by` cells (loads and displacements both on it, sharing its origin) needs
//! the kernel at offsets `|m| <= b - 1` along each axis. Stored wrapped around a periodic
//! `px x py` buffer with `px >= 2 bx` (offsets `0..px/2` at the start, the negative ones at the
//! end, offset `+-px/2` zero), the circular convolution equals the linear one on the window
//! exactly: no two offsets a window needs share a slot. The spectra depend only on
//! `(px, py)`, so they are computed once per size ([`ConvPlans`]) and shared by every window
//! that size serves: the whole grid (`2 nx x 2 ny`, the displacement field of a frame) and the
//! much smaller boxes over the indentor's footprint that the contact solve iterates on.
//!
//! Rows are transformed real-to-complex (`realfft`), so only `px/2 + 1` columns of each
//! spectrum exist; rows of the load known to be zero are not transformed at all.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use rustfft::num_complex::Complex64;
use rustfft::{Fft, FftPlanner};

/// The smallest FFT length of the form `2^a` or `3 * 2^a` (both fast in rustfft), at least 16,
/// that is `>= 2 b`, capped at `cap` (itself even: twice the grid, always valid).
pub(super) fn fast_len(b: usize, cap: usize) -> usize {
    let need = 2 * b;
    let mut best = cap;
    let mut p2 = 16;
    while p2 <= cap {
        for p in [p2, 3 * p2 / 2] {
            if p >= need && p < best && p % 2 == 0 {
                best = p;
            }
        }
        p2 *= 2;
    }
    best
}

/// FFT plans and kernel spectra for one `px x py` size.
pub(super) struct ConvPlan {
    px: usize,
    py: usize,
    r2c: Arc<dyn RealToComplex<f64>>,
    c2r: Arc<dyn ComplexToReal<f64>>,
    col_fwd: Arc<dyn Fft<f64>>,
    col_inv: Arc<dyn Fft<f64>>,
    /// Per kernel (the indices of the full kernel set, `None` where this size does not carry
    /// that kernel): the half spectrum, column-major (`kx * py + ky`, `kx < px/2 + 1`).
    spectra: Vec<Option<Vec<Complex64>>>,
}

/// Reusable buffers of one window convolution (sized on first use).
#[derive(Default)]
pub(super) struct ConvScratch {
    /// The load's half spectrum, column-major.
    pub(super) spec: Vec<Complex64>,
    /// The product spectrum, column-major.
    pub(super) acc: Vec<Complex64>,
    /// The loads' spectra of a whole-grid displacement.
    pub(super) loads: Vec<Vec<Complex64>>,
    /// Its fields' product spectra.
    pub(super) products: Vec<Vec<Complex64>>,
    real: Vec<f64>,
    half: Vec<Complex64>,
    fft: Vec<Complex64>,
}

impl ConvPlan {
    /// Plans for `px x py` with the spectra of the kernels `wanted` (indices into `spatial`),
    /// each kernel given on the wrapped `2 nx x 2 ny` grid of offsets.
    fn new(
        px: usize,
        py: usize,
        spatial: &[Vec<f64>],
        (nx, ny): (usize, usize),
        wanted: &[usize],
    ) -> Self {
        let mut real = RealFftPlanner::<f64>::new();
        let mut cplx = FftPlanner::<f64>::new();
        let mut plan = Self {
            px,
            py,
            r2c: real.plan_fft_forward(px),
            c2r: real.plan_fft_inverse(px),
            col_fwd: cplx.plan_fft_forward(py),
            col_inv: cplx.plan_fft_inverse(py),
            spectra: vec![None; spatial.len()],
        };
        let (w, h) = (2 * nx, 2 * ny);
        // Offset of slot `i` of a length-`p` wrapped axis; `None` for the unused `+-p/2`.
        let offset = |i: usize, p: usize| -> Option<i64> {
            match i.cmp(&(p / 2)) {
                std::cmp::Ordering::Less => Some(i as i64),
                std::cmp::Ordering::Greater => Some(i as i64 - p as i64),
                std::cmp::Ordering::Equal => None,
            }
        };
        let mut s = ConvScratch::default();
        for &k in wanted {
            let mut field = vec![0.0; px * py];
            for iy in 0..py {
                let Some(oy) = offset(iy, py) else { continue };
                let sy = oy.rem_euclid(h as i64) as usize;
                for ix in 0..px {
                    let Some(ox) = offset(ix, px) else { continue };
                    let sx = ox.rem_euclid(w as i64) as usize;
                    field[iy * px + ix] = spatial[k][sy * w + sx];
                }
            }
            plan.forward(&field, px, (0, py), &mut s);
            plan.spectra[k] = Some(s.spec.clone());
        }
        plan
    }

    /// Cells of the padded buffer.
    pub(super) fn cells(&self) -> usize {
        self.px * self.py
    }

    fn half_len(&self) -> usize {
        self.px / 2 + 1
    }

    /// The half spectrum (into `s.spec`) of the load on a window `stride` cells wide whose
    /// rows `rows.0..rows.1` may be non-zero (the others are zero and not read).
    pub(super) fn forward(
        &self,
        field: &[f64],
        stride: usize,
        rows: (usize, usize),
        s: &mut ConvScratch,
    ) {
        let (px, py, hx) = (self.px, self.py, self.half_len());
        // Every entry of the spectrum is written below: the rows' transforms, zero elsewhere.
        s.spec.resize(hx * py, Complex64::default());
        for col in s.spec.chunks_exact_mut(py) {
            col[..rows.0].fill(Complex64::default());
            col[rows.1.max(rows.0)..].fill(Complex64::default());
        }
        s.real.resize(px, 0.0);
        s.half.resize(hx, Complex64::default());
        s.fft
            .resize(self.r2c.get_scratch_len(), Complex64::default());
        for j in rows.0..rows.1 {
            s.real[..stride].copy_from_slice(&field[j * stride..(j + 1) * stride]);
            s.real[stride..].fill(0.0);
            self.r2c
                .process_with_scratch(&mut s.real, &mut s.half, &mut s.fft)
                .expect("buffer lengths match the plan");
            for (kx, v) in s.half.iter().enumerate() {
                s.spec[kx * py + j] = *v;
            }
        }
        s.fft
            .resize(self.col_fwd.get_inplace_scratch_len(), Complex64::default());
        self.col_fwd.process_with_scratch(&mut s.spec, &mut s.fft);
    }

    /// For each field `f`, sets `outs[f]` to the sum of `spectrum(kernel) * loads[load] *
    /// factor` over its `(kernel, factor, load)` terms, summed in order from zero: all the
    /// fields in one pass over the spectra, so each load's spectrum is read once rather than
    /// once per field (compiled for AVX2 too).
    pub(super) fn multiply_fields<const F: usize, const T: usize>(
        &self,
        fields: &[[(usize, f64, usize); T]; F],
        loads: &[&[Complex64]],
        outs: &mut [Vec<Complex64>; F],
    ) {
        let n = loads[0].len();
        for o in outs.iter_mut() {
            o.resize(n, Complex64::default());
        }
        let terms = fields.map(|ts| ts.map(|(k, f, l)| (&self.kernel(k)[..n], f, &loads[l][..n])));
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, checked just above.
            return unsafe { multiply_fields_avx2(&terms, outs) };
        }
        multiply_fields_generic(&terms, outs)
    }

    /// For each field `f`, sets `outs[f]` to `load * sum(factor * spectrum(kernel))` over its
    /// `(kernel, factor)` terms: the kernels combined first, then one complex product per
    /// frequency, all the fields in one pass over the spectra (compiled for AVX2 too).
    pub(super) fn multiply_one_fields<const F: usize, const T: usize>(
        &self,
        fields: &[[(usize, f64); T]; F],
        load: &[Complex64],
        outs: &mut [Vec<Complex64>; F],
    ) {
        let n = load.len();
        for o in outs.iter_mut() {
            o.resize(n, Complex64::default());
        }
        let terms = fields.map(|ts| ts.map(|(k, f)| (&self.kernel(k)[..n], f)));
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, checked just above.
            return unsafe { multiply_one_fields_avx2(&terms, load, outs) };
        }
        multiply_one_fields_generic(&terms, load, outs)
    }

    /// `spec = spectrum(kernel) * spec`: a load spectrum multiplied in place (compiled for
    /// AVX2 too).
    pub(super) fn multiply_in_place(&self, kernel: usize, spec: &mut [Complex64]) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, checked just above.
            return unsafe { self.multiply_in_place_avx2(kernel, spec) };
        }
        self.multiply_in_place_generic(kernel, spec)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn multiply_in_place_avx2(&self, kernel: usize, spec: &mut [Complex64]) {
        self.multiply_in_place_generic(kernel, spec)
    }

    #[inline(always)]
    fn multiply_in_place_generic(&self, kernel: usize, spec: &mut [Complex64]) {
        for (v, &k) in spec.iter_mut().zip(self.kernel(kernel)) {
            let mut x = k;
            x *= *v;
            *v = x;
        }
    }

    fn kernel(&self, kernel: usize) -> &[Complex64] {
        self.spectra[kernel]
            .as_ref()
            .expect("the plan carries the kernel")
    }

    /// The real field of the spectrum `s.acc` (consumed) on the first `rows x cols` cells of
    /// the window, row-major, into `out`.
    pub(super) fn inverse(&self, rows: usize, cols: usize, out: &mut [f64], s: &mut ConvScratch) {
        let (px, py, hx) = (self.px, self.py, self.half_len());
        s.fft
            .resize(self.col_inv.get_inplace_scratch_len(), Complex64::default());
        self.col_inv.process_with_scratch(&mut s.acc, &mut s.fft);
        s.real.resize(px, 0.0);
        s.half.resize(hx, Complex64::default());
        s.fft
            .resize(self.c2r.get_scratch_len(), Complex64::default());
        let scale = 1.0 / (px * py) as f64;
        for j in 0..rows {
            for (kx, v) in s.half.iter_mut().enumerate() {
                *v = s.acc[kx * py + j];
            }
            // The field is real: the DC and Nyquist terms of each row are real up to
            // rounding, and the real inverse needs them exactly so.
            s.half[0].im = 0.0;
            s.half[hx - 1].im = 0.0;
            self.c2r
                .process_with_scratch(&mut s.half, &mut s.real, &mut s.fft)
                .expect("buffer lengths match the plan");
            for (o, v) in out[j * cols..(j + 1) * cols].iter_mut().zip(&s.real) {
                *o = v * scale;
            }
        }
    }
}

/// A field's terms for [`ConvPlan::multiply_fields`]: kernel spectrum, factor, load spectrum.
type Terms<'a, const T: usize> = [(&'a [Complex64], f64, &'a [Complex64]); T];

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn multiply_fields_avx2<const F: usize, const T: usize>(
    terms: &[Terms<'_, T>; F],
    outs: &mut [Vec<Complex64>; F],
) {
    multiply_fields_generic(terms, outs)
}

#[inline(always)]
fn multiply_fields_generic<const F: usize, const T: usize>(
    terms: &[Terms<'_, T>; F],
    outs: &mut [Vec<Complex64>; F],
) {
    let n = outs.first().map_or(0, Vec::len);
    for j in 0..n {
        for (o, ts) in outs.iter_mut().zip(terms) {
            let mut sum = Complex64::default();
            for &(k, f, v) in ts {
                sum += k[j] * v[j] * f;
            }
            o[j] = sum;
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn multiply_one_fields_avx2<const F: usize, const T: usize>(
    terms: &[[(&[Complex64], f64); T]; F],
    load: &[Complex64],
    outs: &mut [Vec<Complex64>; F],
) {
    multiply_one_fields_generic(terms, load, outs)
}

#[inline(always)]
fn multiply_one_fields_generic<const F: usize, const T: usize>(
    terms: &[[(&[Complex64], f64); T]; F],
    load: &[Complex64],
    outs: &mut [Vec<Complex64>; F],
) {
    for (j, &v) in load.iter().enumerate() {
        for (o, ts) in outs.iter_mut().zip(terms) {
            let mut k = ts[0].0[j] * ts[0].1;
            for &(kernel, f) in &ts[1..] {
                k += kernel[j] * f;
            }
            k *= v;
            o[j] = k;
        }
    }
}

/// The plans of every size used so far, built on demand and shared between threads.
pub(super) struct ConvPlans {
    /// The six kernels on the wrapped `2 nx x 2 ny` offset grid (see [`super::HalfSpace`]).
    spatial: Vec<Vec<f64>>,
    grid: (usize, usize),
    cache: Mutex<HashMap<(usize, usize), Arc<ConvPlan>>>,
}

impl ConvPlans {
    pub(super) fn new(spatial: Vec<Vec<f64>>, nx: usize, ny: usize) -> Self {
        Self {
            spatial,
            grid: (nx, ny),
            cache: Mutex::new(HashMap::new()),
        }
    }

    /// The kernels on the wrapped offset grid (row-major `2 ny x 2 nx`).
    pub(super) fn spatial(&self) -> &[Vec<f64>] {
        &self.spatial
    }

    /// The normal kernel at every offset a `bx x by` window needs, row-major
    /// `(2 by - 1) x (2 bx - 1)`, offset (0, 0) at row `by - 1`, column `bx - 1`.
    pub(super) fn window_kernel(&self, bx: usize, by: usize) -> Vec<f64> {
        let (nx, ny) = self.grid;
        let (w, h) = (2 * nx as i64, 2 * ny as i64);
        let wk = 2 * bx - 1;
        let mut kernel = vec![0.0; (2 * by - 1) * wk];
        for (r, row) in kernel.chunks_exact_mut(wk).enumerate() {
            let sy = (r as i64 - (by as i64 - 1)).rem_euclid(h) as usize;
            for (c, v) in row.iter_mut().enumerate() {
                let sx = (c as i64 - (bx as i64 - 1)).rem_euclid(w) as usize;
                *v = self.spatial[0][sy * w as usize + sx];
            }
        }
        kernel
    }

    /// The plan for the whole grid (`2 nx x 2 ny`), with every kernel.
    pub(super) fn full(&self) -> Arc<ConvPlan> {
        let (nx, ny) = self.grid;
        self.get(2 * nx, 2 * ny)
    }

    /// The plan for a window of `bx x by` cells: the normal kernel always, every kernel when
    /// the window needs the full size.
    pub(super) fn window(&self, bx: usize, by: usize) -> Arc<ConvPlan> {
        let (nx, ny) = self.grid;
        self.get(fast_len(bx, 2 * nx), fast_len(by, 2 * ny))
    }

    fn get(&self, px: usize, py: usize) -> Arc<ConvPlan> {
        let mut cache = self.cache.lock().unwrap_or_else(|e| e.into_inner());
        let (nx, ny) = self.grid;
        cache
            .entry((px, py))
            .or_insert_with(|| {
                let all: Vec<usize> = (0..self.spatial.len()).collect();
                let wanted: &[usize] = if (px, py) == (2 * nx, 2 * ny) {
                    &all
                } else {
                    &[0]
                };
                Arc::new(ConvPlan::new(px, py, &self.spatial, self.grid, wanted))
            })
            .clone()
    }
}
