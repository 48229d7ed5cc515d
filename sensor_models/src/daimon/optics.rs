//! From the solver grid to the camera's blurred image: the displacement resampled to the
//! 224 x 224 output grid, the gel clamped to the indentor inside the contact, and the optical
//! blur.
//!
//! Two paths compute it. The public field ([`super::Daimon::field`]) resamples to the output
//! grid ([`Resample`]), clamps there ([`Footprint::floors`]) and the camera blurs that
//! (`camera::blur_mm`): the straightforward order, which `reference.rs` follows pixel by
//! pixel. An observation ([`super::Daimon::observe`]) never needs the unblurred field, and
//! the resampling and the blur are both linear and separable, so along each axis they are
//! one banded matrix ([`BlurAxis`], about four source cells per output pixel): the shear
//! fields and the resampled depth go from the 64 x 64 solver grid to the blurred 224 x 224
//! image in two passes, and the clamp, which raises the depth only where the indentor is
//! above the interpolated gel, is blurred on its own over the box where it is non-zero and
//! added ([`add_blurred_box`]). The same linear maps in another order: the two paths differ
//! by f32 rounding (the tests in `tests.rs` pin it).

use std::ops::Range;

use crate::contact::{Contact, Grid};

use super::camera::{CameraScratch, correlate, weighted_sum};

/// Bilinear resampling of cell-centred fields from one grid to another of the same extent,
/// with the weights of each output row and column computed once.
#[derive(Debug)]
pub(super) struct Resample {
    from: Grid,
    to: Grid,
    /// Per output column: the two source columns and the weight of the second.
    cols: Vec<(usize, usize, f64)>,
    /// Per output row: the two source rows and the weight of the second.
    rows: Vec<(usize, usize, f64)>,
}

impl Resample {
    pub(super) fn new(from: &Grid, to: &Grid) -> Self {
        let axis = |n_from: usize, n_to: usize| -> Vec<(usize, usize, f64)> {
            let s = n_from as f64 / n_to as f64;
            (0..n_to)
                .map(|i| {
                    let f = ((i as f64 + 0.5) * s - 0.5).clamp(0.0, (n_from - 1) as f64);
                    let i0 = f.floor() as usize;
                    (i0, (i0 + 1).min(n_from - 1), f.fract())
                })
                .collect()
        };
        Self {
            from: *from,
            to: *to,
            cols: axis(from.nx, to.nx),
            rows: axis(from.ny, to.ny),
        }
    }

    /// `v` (on `from`) resampled onto `to`: each source row interpolated along x once, then
    /// adjacent rows blended (the same products and sums as interpolating pixel by pixel).
    pub(super) fn apply(&self, v: &[f64], along_x: &mut Vec<f64>, out: &mut Vec<f64>) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, checked just above.
            return unsafe { self.apply_avx2(v, along_x, out) };
        }
        self.apply_generic(v, along_x, out)
    }

    /// [`Resample::apply`] compiled for AVX2 (the same results, as for the camera).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn apply_avx2(&self, v: &[f64], along_x: &mut Vec<f64>, out: &mut Vec<f64>) {
        self.apply_generic(v, along_x, out)
    }

    #[inline(always)]
    fn apply_generic(&self, v: &[f64], along_x: &mut Vec<f64>, out: &mut Vec<f64>) {
        let (nx, tx) = (self.from.nx, self.to.nx);
        along_x.resize(self.from.ny * tx, 0.0);
        out.resize(self.to.len(), 0.0);
        for (src, dst) in v.chunks_exact(nx).zip(along_x.chunks_exact_mut(tx)) {
            for (d, &(x0, x1, t)) in dst.iter_mut().zip(&self.cols) {
                *d = src[x0] * (1.0 - t) + src[x1] * t;
            }
        }
        for (o, &(y0, y1, t)) in out.chunks_exact_mut(tx).zip(&self.rows) {
            let (top, bot) = (
                &along_x[y0 * tx..(y0 + 1) * tx],
                &along_x[y1 * tx..(y1 + 1) * tx],
            );
            for ((o, a), b) in o.iter_mut().zip(top).zip(bot) {
                *o = a * (1.0 - t) + b * t;
            }
        }
    }

    /// Output pixels `i0 .. i0 + out.len()` of row `j` of [`Resample::apply`], to the bit.
    #[inline(always)]
    pub(super) fn row(&self, v: &[f64], j: usize, i0: usize, out: &mut [f64]) {
        let nx = self.from.nx;
        let (y0, y1, ty) = self.rows[j];
        let (top, bot) = (&v[y0 * nx..][..nx], &v[y1 * nx..][..nx]);
        for (o, &(x0, x1, tx)) in out.iter_mut().zip(&self.cols[i0..]) {
            let a = top[x0] * (1.0 - tx) + top[x1] * tx;
            let b = bot[x0] * (1.0 - tx) + bot[x1] * tx;
            *o = a * (1.0 - ty) + b * ty;
        }
    }
}

/// The output pixels over (or next to) a contact: those whose centre falls in a solver cell
/// of positive pressure, grown by one cell in each direction.
pub(super) struct Footprint {
    /// The grown mask on the solver grid.
    touching: Vec<bool>,
    /// Per output column (and row: the grids are square), its solver cell.
    cells: Vec<usize>,
    coarse_nx: usize,
    /// The rows and the columns of the output grid that the footprint spans.
    pub(super) rows: Range<usize>,
    pub(super) cols: Range<usize>,
}

impl Footprint {
    pub(super) fn new(pressure: &[f64], coarse: &Grid, out: &Grid) -> Self {
        let touching = dilate(
            &pressure.iter().map(|&v| v > 0.0).collect::<Vec<_>>(),
            coarse.nx,
            coarse.ny,
        );
        let scale = coarse.nx as f64 / out.nx as f64;
        let cells: Vec<usize> = (0..out.nx)
            .map(|i| (((i as f64 + 0.5) * scale) as usize).min(coarse.nx - 1))
            .collect();
        // The output indices whose cell lies in `lo..=hi` (contiguous: `cells` is monotone).
        let span = |lo: usize, hi: usize| -> Range<usize> {
            let a = cells.iter().position(|&c| c >= lo).unwrap_or(cells.len());
            let b = cells.iter().rposition(|&c| c <= hi).map_or(a, |b| b + 1);
            a..b.max(a)
        };
        let (mut i0, mut i1, mut j0, mut j1) = (coarse.nx, 0, coarse.ny, 0);
        for (k, _) in touching.iter().enumerate().filter(|(_, t)| **t) {
            let (i, j) = (k % coarse.nx, k / coarse.nx);
            (i0, i1, j0, j1) = (i0.min(i), i1.max(i), j0.min(j), j1.max(j));
        }
        let (rows, cols) = if i0 > i1 {
            (0..0, 0..0)
        } else {
            (span(j0, j1), span(i0, i1))
        };
        Self {
            touching,
            cells,
            coarse_nx: coarse.nx,
            rows,
            cols,
        }
    }

    /// Calls `visit(j, i0, floors)` for each output row `j` with pixels in the footprint,
    /// `floors` covering its run of columns `i0 .. i0 + floors.len()` from the first such
    /// pixel to the last: `approach - relief` at the footprint's pixels (the depth the gel
    /// cannot be above, since it cannot pass through the indentor), minus infinity at the
    /// run's others. The relief is traced over the runs alone.
    pub(super) fn floors(
        &self,
        contact: &Contact,
        approach: f64,
        out: &Grid,
        mut visit: impl FnMut(usize, usize, &[f64]),
    ) {
        let relief = contact.relief();
        let xs: Vec<f64> = (0..out.nx).map(|i| out.x(i)).collect();
        let mut floors = vec![0.0; out.nx];
        let cols = &self.cells[self.cols.clone()];
        for j in self.rows.clone() {
            let row = &self.touching[self.cells[j] * self.coarse_nx..][..self.coarse_nx];
            let Some(a) = cols.iter().position(|&c| row[c]) else {
                continue;
            };
            let b = cols.iter().rposition(|&c| row[c]).map_or(a, |b| b + 1);
            let (i0, i1) = (self.cols.start + a, self.cols.start + b);
            let run = &mut floors[i0..i1];
            relief.at_row(&xs[i0..i1], out.y(j), run);
            for (f, &c) in run.iter_mut().zip(&cols[a..b]) {
                *f = if row[c] {
                    approach - *f
                } else {
                    f64::NEG_INFINITY
                };
            }
            visit(j, i0, run);
        }
    }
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

/// One axis of the bilinear resampling followed by the blur (edges clamped), as one banded
/// matrix: output `i` is `sum_t weights[i][t] * source[start[i] + t]`, `width` weights each
/// (the band padded with zeros to the widest).
#[derive(Debug)]
pub(super) struct BlurAxis {
    width: usize,
    start: Vec<usize>,
    /// `n_to x width`, for the pass over the solver grid's values (f64, m).
    w64: Vec<f64>,
    /// The same, for the pass over the first pass's output (f32, mm).
    w32: Vec<f32>,
}

impl BlurAxis {
    /// The axis of `resample` (`(i0, i1, t)` per output index, over `n_from` source cells)
    /// followed by the normalized `taps` with clamped edges, as `camera::blur_mm` applies them
    /// to the resampled field.
    fn new(resample: &[(usize, usize, f64)], n_from: usize, taps: &[f32]) -> Self {
        let (n_to, r) = (resample.len(), taps.len() / 2);
        let mut dense = vec![0.0f64; n_from];
        let bands: Vec<(usize, Vec<f64>)> = (0..n_to)
            .map(|i| {
                dense.fill(0.0);
                for (k, &t) in taps.iter().enumerate() {
                    let (a, b, u) = resample[(i + k).saturating_sub(r).min(n_to - 1)];
                    dense[a] += f64::from(t) * (1.0 - u);
                    dense[b] += f64::from(t) * u;
                }
                let first = dense.iter().position(|&v| v != 0.0).unwrap_or(0);
                let last = dense.iter().rposition(|&v| v != 0.0).unwrap_or(first);
                (first, dense[first..=last].to_vec())
            })
            .collect();
        let width = bands.iter().map(|(_, w)| w.len()).max().unwrap_or(1);
        let mut start = Vec::with_capacity(n_to);
        let mut w64 = vec![0.0; n_to * width];
        for ((first, band), w) in bands.iter().zip(w64.chunks_exact_mut(width)) {
            let s = (*first).min(n_from - width);
            w[first - s..][..band.len()].copy_from_slice(band);
            start.push(s);
        }
        let w32 = w64.iter().map(|&w| w as f32).collect();
        Self {
            width,
            start,
            w64,
            w32,
        }
    }
}

/// The resampling from the solver grid to the output grid and the camera's blur, as one
/// separable operator ([`BlurAxis`] along x and y).
#[derive(Debug)]
pub(super) struct BlurredResample {
    x: BlurAxis,
    y: BlurAxis,
    n_from: usize,
    n_to: usize,
}

impl BlurredResample {
    pub(super) fn new(resample: &Resample, taps: &[f32]) -> Self {
        Self {
            x: BlurAxis::new(&resample.cols, resample.from.nx, taps),
            y: BlurAxis::new(&resample.rows, resample.from.ny, taps),
            n_from: resample.from.nx,
            n_to: resample.to.nx,
        }
    }

    /// `out` (mm, `n_to x n_to`) = the blur of the resampling of `src` (m, on the solver
    /// grid): along x over the solver grid's rows (f64), then along y over the output rows
    /// (f32, vectorized like the camera's blur).
    #[inline(always)]
    pub(super) fn apply(&self, src: &[f64], out: &mut [f32], s: &mut CameraScratch) {
        let (nf, nt) = (self.n_from, self.n_to);
        let w = self.x.width;
        let tmp = super::camera::sized(&mut s.tmp, nf * nt);
        // The band of the shipped grids (64 cells onto 224 pixels, a blur of one pixel) is
        // four cells wide: its sums unrolled.
        if w == 4 {
            self.x_pass::<4>(src, tmp);
        } else {
            self.x_pass::<0>(src, tmp);
        }
        let tmp = &*tmp;
        let w = self.y.width;
        for ((o, &s0), ws) in out
            .chunks_exact_mut(nt)
            .zip(&self.y.start)
            .zip(self.y.w32.chunks_exact(w))
        {
            weighted_sum(ws, |t| &tmp[(s0 + t) * nt..][..nt], o, false);
        }
    }
}

impl BlurredResample {
    /// The pass along x, `W` weights per output (0: `self.x.width`, not known at compile
    /// time), from the solver grid's rows (m) into `tmp` (mm).
    #[inline(always)]
    fn x_pass<const W: usize>(&self, src: &[f64], tmp: &mut [f32]) {
        let (nf, nt) = (self.n_from, self.n_to);
        let w = if W == 0 { self.x.width } else { W };
        for (row, t) in src.chunks_exact(nf).zip(tmp.chunks_exact_mut(nt)) {
            for ((o, &s0), ws) in t
                .iter_mut()
                .zip(&self.x.start)
                .zip(self.x.w64.chunks_exact(w))
            {
                let mut a = 0.0;
                for (v, c) in row[s0..s0 + w].iter().zip(ws) {
                    a += v * c;
                }
                *o = (a * 1e3) as f32;
            }
        }
    }
}

/// Adds to the `n x n` image `out` the blur (normalized `taps`, edges clamped, as
/// `camera::blur_mm`) of a field that is zero outside the box `rows x cols`, whose values
/// `boxed` (row-major over the box) are given.
pub(super) fn add_blurred_box(
    boxed: &[f32],
    rows: Range<usize>,
    cols: Range<usize>,
    n: usize,
    taps: &[f32],
    out: &mut [f32],
    s: &mut CameraScratch,
) {
    let r = taps.len() / 2;
    let (bw, bh) = (cols.len(), rows.len());
    if bw == 0 || bh == 0 {
        return;
    }
    // The output columns the box reaches, widened to whole blocks of the vectorized sums
    // where the image allows (the extra columns receive zeros).
    let mut oc = cols.start.saturating_sub(r)..(cols.end + r).min(n);
    let blocks = oc.len().div_ceil(super::camera::LANES) * super::camera::LANES;
    if blocks <= n {
        oc = oc.start.min(n - blocks)..oc.start.min(n - blocks) + blocks;
    }
    let ow = oc.len();
    // Along x, each row of the box onto the output columns. The line's slot `q` is column
    // `oc.start + q - r`, clamped at the image's edges: the box's row at slots from `at`,
    // zero around it, and the edge columns repeated beyond the image (zero unless the box
    // reaches that edge).
    let line = super::camera::sized(&mut s.line, ow + 2 * r);
    let at = cols.start + r - oc.start;
    let first = at.saturating_sub(cols.start);
    let last = (at + bw + (n - cols.end)).min(ow + 2 * r);
    // The rows along x, with `2 r` rows beyond the box on either side: row `y` of the image
    // (unclamped, from `rows.start - 2 r`) is the box's clamped row, zero outside the box.
    let padded = super::camera::sized(&mut s.along_x, (bh + 4 * r) * ow);
    padded.fill(0.0);
    for (b, a) in boxed
        .chunks_exact(bw)
        .zip(padded[2 * r * ow..].chunks_exact_mut(ow))
    {
        line.fill(0.0);
        line[at..at + bw].copy_from_slice(b);
        let (left, right) = (line[first], line[last - 1]);
        line[..first].fill(left);
        line[last..].fill(right);
        correlate(line, taps, a);
    }
    // The image's edge rows repeated beyond it, where the box reaches them.
    let row = |y: usize| 2 * r + y - rows.start;
    if rows.start == 0 {
        for k in 0..2 * r {
            padded.copy_within(row(0) * ow..(row(0) + 1) * ow, k * ow);
        }
    }
    if rows.end == n {
        for k in row(n)..bh + 4 * r {
            padded.copy_within(row(n - 1) * ow..row(n) * ow, k * ow);
        }
    }
    // Along y onto the output rows the box reaches: output row `j` sums the rows
    // `j - r ..= j + r`.
    let padded = &*padded;
    let sum = super::camera::sized(&mut s.white, ow);
    for j in rows.start.saturating_sub(r)..(rows.end + r).min(n) {
        let top = 2 * r + j - r - rows.start;
        weighted_sum(taps, |k| &padded[(top + k) * ow..][..ow], sum, true);
        for (o, v) in out[j * n + oc.start..][..ow].iter_mut().zip(&*sum) {
            *o += v;
        }
    }
}
