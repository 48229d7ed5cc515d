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

    /// The grid it resamples onto.
    pub(super) fn to(&self) -> Grid {
        self.to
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

    /// [`Resample::apply`] over the box `rows x cols` of the output grid alone, to the bit,
    /// into `out` (row-major over the box), with `along_x` holding the source rows the box
    /// needs interpolated along x over its columns.
    pub(super) fn apply_box(
        &self,
        v: &[f64],
        rows: Range<usize>,
        cols: Range<usize>,
        along_x: &mut Vec<f64>,
        out: &mut Vec<f64>,
    ) {
        let (nx, bw) = (self.from.nx, cols.len());
        out.resize(rows.len() * bw, 0.0);
        if rows.is_empty() || bw == 0 {
            return;
        }
        let first = self.rows[rows.start].0;
        let last = self.rows[rows.end - 1].1;
        along_x.resize((last + 1 - first) * bw, 0.0);
        for (src, dst) in v[first * nx..(last + 1) * nx]
            .chunks_exact(nx)
            .zip(along_x.chunks_exact_mut(bw))
        {
            for (d, &(x0, x1, t)) in dst.iter_mut().zip(&self.cols[cols.clone()]) {
                *d = src[x0] * (1.0 - t) + src[x1] * t;
            }
        }
        for (o, &(y0, y1, t)) in out.chunks_exact_mut(bw).zip(&self.rows[rows]) {
            let top = &along_x[(y0 - first) * bw..][..bw];
            let bot = &along_x[(y1 - first) * bw..][..bw];
            for ((o, a), b) in o.iter_mut().zip(top).zip(bot) {
                *o = a * (1.0 - t) + b * t;
            }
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
        for (j, row) in touching.chunks_exact(coarse.nx).enumerate() {
            if let (Some(a), Some(b)) = (row.iter().position(|&t| t), row.iter().rposition(|&t| t))
            {
                (i0, i1, j0, j1) = (i0.min(a), i1.max(b), j0.min(j), j1.max(j));
            }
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

/// A mask grown by one cell in each direction (the eight neighbours): each row ORed with its
/// neighbours' along x, then each with the rows above and below.
fn dilate(mask: &[bool], nx: usize, ny: usize) -> Vec<bool> {
    let mut wide = vec![false; nx * ny];
    for (src, dst) in mask.chunks_exact(nx).zip(wide.chunks_exact_mut(nx)) {
        for (i, d) in dst.iter_mut().enumerate() {
            *d = src[i.saturating_sub(1)] | src[i] | src[(i + 1).min(nx - 1)];
        }
    }
    let mut out = vec![false; nx * ny];
    for (j, dst) in out.chunks_exact_mut(nx).enumerate() {
        let row = |j: usize| &wide[j * nx..(j + 1) * nx];
        let (above, here, below) = (row(j.saturating_sub(1)), row(j), row((j + 1).min(ny - 1)));
        for (((d, &a), &h), &b) in dst.iter_mut().zip(above).zip(here).zip(below) {
            *d = a | h | b;
        }
    }
    out
}

/// One axis of the bilinear resampling followed by the blur (edges clamped), as one banded
/// matrix: output `i` is `sum_t weights[i * width + t] * source[start[i] + t]`, `width`
/// weights each (the band padded with zeros to the widest).
#[derive(Debug)]
pub(super) struct BlurAxis {
    width: usize,
    start: Vec<usize>,
    weights: Vec<f64>,
}

/// Outputs `m q .. (m + 1) q` for `m` in `range` take the same weights, from sources shifted
/// by `p` cells per period (`q` outputs span `p` sources: 7 and 2 for 64 cells onto 224
/// pixels), so a period is one small dense product, vectorized across its outputs.
#[derive(Debug)]
struct Periods {
    q: usize,
    p: usize,
    range: Range<usize>,
    /// The first source of period `m`'s window is `m p + first`.
    first: i64,
    /// Sources per window.
    window: usize,
    /// `window x PERIOD_LANES`: the weight of each window source for each output.
    dense: Vec<f64>,
}

/// The most outputs per period that [`Periods`] vectorizes.
const PERIOD_LANES: usize = 8;

impl Periods {
    /// The periodic part of the bands (`start`, `weights`, `width` per output), if the period
    /// fits [`PERIOD_LANES`]: the longest run of periods whose bands equal those of the
    /// middle period, shifted, to 1e-12 (the resampling positions are periodic up to
    /// rounding).
    fn find(n_from: usize, start: &[usize], weights: &[f64], width: usize) -> Option<Self> {
        let n_to = start.len();
        let g = gcd(n_from, n_to);
        let (q, p) = (n_to / g, n_from / g);
        if q > PERIOD_LANES || g < 3 {
            return None;
        }
        let mid = g / 2;
        let off = |m: usize, k: usize| start[m * q + k] as i64 - (m * p) as i64;
        let band = |i: usize| &weights[i * width..(i + 1) * width];
        let regular = |m: usize| {
            (0..q).all(|k| {
                off(m, k) == off(mid, k)
                    && band(m * q + k)
                        .iter()
                        .zip(band(mid * q + k))
                        .all(|(a, b)| (a - b).abs() <= 1e-12)
            })
        };
        let lo = (0..=mid).rev().take_while(|&m| regular(m)).last()?;
        let hi = (mid..g).take_while(|&m| regular(m)).last()? + 1;
        // A regular period's window: from its first band's start to its last band's end
        // (inside the source, as every band is).
        let first = (0..q).map(|k| off(mid, k)).min()?;
        let window = (0..q).map(|k| off(mid, k) - first).max()? as usize + width;
        let mut dense = vec![0.0; window * PERIOD_LANES];
        for k in 0..q {
            let shift = (off(mid, k) - first) as usize;
            for (t, &w) in band(mid * q + k).iter().enumerate() {
                dense[(shift + t) * PERIOD_LANES + k] = w;
            }
        }
        Some(Self {
            q,
            p,
            range: lo..hi,
            first,
            window,
            dense,
        })
    }
}

fn gcd(a: usize, b: usize) -> usize {
    if b == 0 { a } else { gcd(b, a % b) }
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
        let mut weights = vec![0.0; n_to * width];
        for ((first, band), w) in bands.iter().zip(weights.chunks_exact_mut(width)) {
            let s = (*first).min(n_from - width);
            w[first - s..][..band.len()].copy_from_slice(band);
            start.push(s);
        }
        Self {
            width,
            start,
            weights,
        }
    }
}

/// The resampling from the solver grid to the output grid and the camera's blur, as one
/// separable operator ([`BlurAxis`] along x and y).
#[derive(Debug)]
pub(super) struct BlurredResample {
    /// Along x, over the solver grid's values (f64, m).
    x: BlurAxis,
    /// The outputs along x whose bands repeat with the grids' common period, if any.
    x_periods: Option<Periods>,
    /// Along y, over the pass along x's output: the rows' starts, width and weights (f32).
    y: BlurAxis,
    y_weights: Vec<f32>,
    n_from: usize,
    n_to: usize,
}

impl BlurredResample {
    pub(super) fn new(resample: &Resample, taps: &[f32]) -> Self {
        let n_from = resample.from.nx;
        let x = BlurAxis::new(&resample.cols, n_from, taps);
        let y = BlurAxis::new(&resample.rows, resample.from.ny, taps);
        Self {
            x_periods: Periods::find(n_from, &x.start, &x.weights, x.width),
            y_weights: y.weights.iter().map(|&w| w as f32).collect(),
            x,
            y,
            n_from,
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
            .zip(self.y_weights.chunks_exact(w))
        {
            weighted_sum(ws, |t| &tmp[(s0 + t) * nt..][..nt], o, false);
        }
    }

    /// The pass along x, `W` weights per output (0: `self.x.width`, not known at compile
    /// time), from the solver grid's rows (m) into `tmp` (mm).
    #[inline(always)]
    fn x_pass<const W: usize>(&self, src: &[f64], tmp: &mut [f32]) {
        let (nf, nt) = (self.n_from, self.n_to);
        let w = if W == 0 { self.x.width } else { W };
        let one = |row: &[f64], i: usize| -> f32 {
            let s0 = self.x.start[i];
            let mut a = 0.0;
            for (v, c) in row[s0..s0 + w]
                .iter()
                .zip(&self.x.weights[i * w..(i + 1) * w])
            {
                a += v * c;
            }
            (a * 1e3) as f32
        };
        let Some(per) = &self.x_periods else {
            for (row, t) in src.chunks_exact(nf).zip(tmp.chunks_exact_mut(nt)) {
                for (i, o) in t.iter_mut().enumerate() {
                    *o = one(row, i);
                }
            }
            return;
        };
        let (q, regular) = (per.q, per.range.start * per.q..per.range.end * per.q);
        for (row, t) in src.chunks_exact(nf).zip(tmp.chunks_exact_mut(nt)) {
            for m in per.range.clone() {
                let from = (m * per.p) as i64 + per.first;
                let window = &row[from as usize..][..per.window];
                let mut acc = [0.0f64; PERIOD_LANES];
                for (&v, d) in window.iter().zip(per.dense.chunks_exact(PERIOD_LANES)) {
                    for (a, &d) in acc.iter_mut().zip(d) {
                        *a += d * v;
                    }
                }
                for (o, a) in t[m * q..(m + 1) * q].iter_mut().zip(&acc) {
                    *o = (a * 1e3) as f32;
                }
            }
            for i in (0..regular.start).chain(regular.end..nt) {
                t[i] = one(row, i);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::daimon::camera::gaussian_taps;

    #[test]
    fn the_periodic_pass_is_the_band_by_band_one() {
        // 64 solver cells onto 224 pixels with the shipped one-pixel blur: seven outputs
        // from two cells per period, all but the periods at the edges vectorized; the same
        // sums as weighting each output's band on its own, to rounding.
        let (from, to) = (
            Grid::covering(0.024, 0.024, 64, 64),
            Grid::covering(0.024, 0.024, 224, 224),
        );
        let op = BlurredResample::new(&Resample::new(&from, &to), &gaussian_taps(1.0));
        let per = op
            .x_periods
            .as_ref()
            .expect("the shipped grids are periodic");
        assert_eq!((per.q, per.p), (7, 2));
        assert!(
            per.range.start <= 2 && per.range.end >= 30,
            "{:?}",
            per.range
        );
        let src: Vec<f64> = (0..64 * 64)
            .map(|k| ((k * 7919 % 1000) as f64 - 500.0) * 1e-6)
            .collect();
        let (mut fast, mut plain) = (vec![0.0; 64 * 224], vec![0.0; 64 * 224]);
        op.x_pass::<4>(&src, &mut fast);
        let mut no_periods = BlurredResample::new(&Resample::new(&from, &to), &gaussian_taps(1.0));
        no_periods.x_periods = None;
        no_periods.x_pass::<0>(&src, &mut plain);
        for (a, b) in fast.iter().zip(&plain) {
            assert!((a - b).abs() <= 1e-6 * b.abs().max(1e-3), "{a} vs {b}");
        }
        // Other grids: periods too long for the lanes, or none at all.
        let odd = Grid::covering(0.024, 0.024, 61, 61);
        assert!(
            BlurredResample::new(&Resample::new(&odd, &to), &gaussian_taps(1.0))
                .x_periods
                .is_none()
        );
    }
}
