//! The frictionless normal contact solve of a [`HalfSpace`] (Polonsky and Keer, Wear 231,
//! 1999), iterated on the window of the grid that the indentor covers.

use super::{
    ContactSolution, HalfSpace, HalfSpaceSolution, WinklerLayer, nonzero_rows, with_scratch,
};

impl HalfSpace {
    /// The normal displacement at a cell's centre under a unit pressure on that cell alone
    /// (the normal kernel at offset zero, m/Pa): what [`winkler_start`] sets its bed's
    /// stiffness from.
    pub(super) fn self_compliance(&self) -> f64 {
        self.plans.spatial()[0][0]
    }

    /// Solves the frictionless normal contact of the rigid indentor of `relief` (m) pressed
    /// with `force` (N): pressure >= 0, surface conforming to the indentor where it touches,
    /// free elsewhere. Polonsky-Keer conjugate gradients, load-controlled, to a relative
    /// complementarity error `tol`. The returned `uz` is the normal displacement of the
    /// returned pressure.
    pub fn solve(
        &self,
        relief: &[f64],
        force: f64,
        tol: f64,
        max_iter: usize,
    ) -> HalfSpaceSolution {
        let (contact, iterations) = self.solve_pressure(relief, force, tol, max_iter);
        let uz = if iterations == 0 {
            vec![0.0; self.grid.len()]
        } else {
            self.normal_displacement(&contact.pressure)
        };
        HalfSpaceSolution {
            contact,
            uz,
            iterations,
        }
    }

    /// The pressure and approach of [`HalfSpace::solve`] and its iteration count (0 when
    /// nothing touches), without the displacement field. `relief` is not read when `force`
    /// is not positive (it may then be empty).
    ///
    /// Only the cells the indentor covers (finite relief) can ever carry pressure, and only
    /// the gap on those cells enters the iteration, so it runs on their bounding box alone,
    /// with FFTs sized to the box (`elastic/conv.rs`): the same iterates as on the whole grid
    /// (up to the rounding of the transforms) for a fraction of the work when the footprint
    /// is small.
    pub fn solve_pressure(
        &self,
        relief: &[f64],
        force: f64,
        tol: f64,
        max_iter: usize,
    ) -> (ContactSolution, usize) {
        let (nx, ny) = (self.grid.nx, self.grid.ny);
        let (mut i0, mut i1, mut j0, mut j1) = (nx, 0, ny, 0);
        // Without load nothing touches, whatever `relief` holds (it is not read).
        if force > 0.0 {
            for j in 0..ny {
                for i in 0..nx {
                    if relief[j * nx + i].is_finite() {
                        (i0, i1, j0, j1) = (i0.min(i), i1.max(i + 1), j0.min(j), j1.max(j + 1));
                    }
                }
            }
        }
        let mut pressure = vec![0.0; nx * ny];
        if i1 == 0 {
            return (
                ContactSolution {
                    approach: 0.0,
                    pressure,
                },
                0,
            );
        }
        let (bx, by) = (i1 - i0, j1 - j0);
        let window: Vec<f64> = (j0..j1)
            .flat_map(|j| relief[j * nx + i0..j * nx + i1].iter().copied())
            .collect();
        let plan = self.plans.window(bx, by);
        let area = self.grid.cell_area();
        let (approach, p, iterations) = with_scratch(|s| {
            let conv = |field: &[f64], out: &mut [f64]| {
                plan.forward(field, bx, nonzero_rows(field, bx), s);
                plan.multiply_in_place(0, &mut s.spec);
                std::mem::swap(&mut s.spec, &mut s.acc);
                plan.inverse(by, bx, out, s);
            };
            // The window's kernel at every offset, laid out on the first direct sum (a
            // solve whose steps never take one does without it).
            let kernel = std::cell::OnceCell::new();
            let sparse = |delta: &[(usize, f64)], out: &mut [f64]| {
                let kernel = kernel.get_or_init(|| self.plans.window_kernel(bx, by));
                add_kernels(kernel, bx, by, delta, out)
            };
            // A transform of the window costs about as much as adding the kernels of 8 cells
            // per cell of its padded buffer over the window (measured on the shipped grid).
            let budget = 8 * plan.cells() / window.len();
            let mut ops = WindowOps {
                conv,
                sparse,
                budget,
            };
            polonsky_keer(
                self.self_compliance(),
                &window,
                area,
                force,
                tol,
                max_iter,
                &mut ops,
            )
        });
        for (j, row) in p.chunks(bx).enumerate() {
            pressure[(j0 + j) * nx + i0..(j0 + j) * nx + i1].copy_from_slice(row);
        }
        (ContactSolution { approach, pressure }, iterations)
    }
}

/// The linear operators of the iteration on one window.
struct WindowOps<C, S> {
    /// The normal displacement of a pressure field on the window (by transforms).
    conv: C,
    /// Adds the displacement of the pressures `(cell, value)` (a few cells) to a field.
    sparse: S,
    /// The most cells for which `sparse` costs less than `conv`.
    budget: usize,
}

/// The load-controlled conjugate-gradient iteration on one window: `relief` (m, infinite
/// where uncovered) on cells of `area` (m^2), `conv` the normal displacement of a pressure
/// field on the window. Returns the approach, the pressure and the iterations used.
///
/// The sums over the contact (the cells of positive pressure) run over the list of its
/// cells, and the sums over the whole window skip the cells of zero pressure, which add
/// nothing: the same terms as looping over every cell and testing each, summed four at a
/// time ([`sum_over`]), so they differ from the serial sums of the reference by rounding.
///
/// Each iteration transforms the conjugate direction `t` (`r = K * t`); the displacement of
/// the next pressure is transformed only when the step changed many cells: the new pressure
/// is `scale (p - tau t + delta)`, with `delta` non-zero only where the step was cut off at
/// zero or a free cell was brought into the contact (none once the contact has settled), so
/// its displacement is `scale (uz - tau r + K * delta)`, the last term summed directly over
/// those few cells. The same iterates up to rounding: on the speed benchmark's contacts and
/// forty random ones, the same iterations, fields within 2e-18 m of transforming every time
/// and the same observations to the bit (measured when it was introduced). Once the contact
/// has settled (`delta` empty) the update is `scale (uz - tau r)` alone.
fn polonsky_keer(
    self_compliance: f64,
    relief: &[f64],
    area: f64,
    force: f64,
    tol: f64,
    max_iter: usize,
    ops: &mut WindowOps<impl FnMut(&[f64], &mut [f64]), impl FnMut(&[(usize, f64)], &mut [f64])>,
) -> (f64, Vec<f64>, usize) {
    let n = relief.len();
    let covered: Vec<bool> = relief.iter().map(|h| h.is_finite()).collect();
    let h_fin: Vec<f64> = relief
        .iter()
        .map(|&h| if h.is_finite() { h } else { 1.0 })
        .collect();
    let mut p = winkler_start(self_compliance, relief, area, force);
    let mut t = vec![0.0; n];
    let mut g = vec![0.0; n];
    let mut uz = vec![0.0; n];
    let mut r = vec![0.0; n];
    // The contact: the cells of positive pressure, in order; and those of non-zero pressure.
    let mut active: Vec<usize> = (0..n).filter(|&i| p[i] > 0.0).collect();
    let mut nonzero = vec![0; n];
    let mut g_old_norm = 1.0;
    let mut conj = false;
    let mut approach = 0.0;
    let mut iterations = 0;
    // Whether `uz` holds the displacement of `p` already (updated at the end of the previous
    // iteration), and the pressure steps off the linear one.
    let mut uz_known = false;
    let mut delta: Vec<(usize, f64)> = Vec::new();
    let mut corr = vec![0.0; n];
    for it in 0..max_iter {
        iterations = it + 1;
        if !uz_known {
            (ops.conv)(&p, &mut uz);
        }
        // Gap without the approach; its mean over the contact is the approach itself.
        let sum = sum_over(&active, |i| uz[i] + h_fin[i]);
        approach = sum / active.len().max(1) as f64;
        for ((g, &u), &h) in g.iter_mut().zip(&uz).zip(&h_fin) {
            *g = (u + h) - approach;
        }
        let g_norm = sum_over(&active, |i| g[i] * g[i]);
        // The conjugate direction: on the contact, zero elsewhere.
        let beta = if conj { g_norm / g_old_norm } else { 0.0 };
        for ((t, &g), &p) in t.iter_mut().zip(&g).zip(&p) {
            *t = if p > 0.0 { g + beta * *t } else { 0.0 };
        }
        g_old_norm = g_norm.max(1e-300);
        (ops.conv)(&t, &mut r);
        let rmean = sum_over(&active, |i| r[i]) / active.len().max(1) as f64;
        let num = sum_over(&active, |i| g[i] * t[i]);
        let den = sum_over(&active, |i| (r[i] - rmean) * t[i]);
        let tau = if den.abs() > 0.0 { num / den } else { 0.0 };
        let mut overlap = false;
        delta.clear();
        let mut nonzeros = 0;
        for i in 0..n {
            // The linear step, whose displacement is `uz - tau r`.
            let q = p[i] - tau * t[i];
            if p[i] > 0.0 {
                p[i] = q.max(0.0);
            } else if covered[i] && g[i] < 0.0 {
                // Penetrating a free cell: bring it into the contact.
                p[i] = -tau * g[i];
                overlap = true;
            }
            let d = p[i] - q;
            if d != 0.0 {
                delta.push((i, d));
            }
            nonzero[nonzeros] = i;
            nonzeros += usize::from(p[i] != 0.0);
        }
        let nonzero = &nonzero[..nonzeros];
        conj = !overlap;
        // The total load: the sum over the cells of non-zero pressure (a cell brought in with
        // a negative step would be negative).
        let total = sum_over(nonzero, |i| p[i]) * area;
        if total <= 0.0 {
            break;
        }
        let scale = force / total;
        for &i in nonzero {
            p[i] *= scale;
        }
        active.clear();
        active.extend(nonzero.iter().copied().filter(|&i| p[i] > 0.0));
        // Complementarity error: pressure times gap, relative to the load times approach.
        let err = sum_over(&active, |i| p[i] * g[i].abs());
        if err * area <= tol * force * approach.abs().max(1e-9) && it > 0 {
            break;
        }
        // The next displacement by linearity, `scale (uz - tau r + K * delta)`, when the
        // cells off the linear step are few enough for the sum over them to cost less than
        // a transform.
        uz_known = delta.len() <= ops.budget;
        if uz_known && delta.is_empty() {
            for (u, &r) in uz.iter_mut().zip(&r) {
                *u = scale * (*u - tau * r);
            }
        } else if uz_known {
            corr.fill(0.0);
            (ops.sparse)(&delta, &mut corr);
            for ((u, &r), &c) in uz.iter_mut().zip(&r).zip(&corr) {
                *u = scale * ((*u - tau * r) + c);
            }
        }
    }
    (approach, p, iterations)
}

/// `sum of f(i)` over `cells`, in four interleaved partial sums (cells `4k`, `4k + 1`, ...
/// of the list) added at the end: the reductions of the iteration are chains of dependent
/// additions otherwise, one addition's latency per cell. The same terms, summed in another
/// order, so the result differs from the serial sum by rounding alone.
#[inline(always)]
fn sum_over(cells: &[usize], f: impl Fn(usize) -> f64) -> f64 {
    let mut acc = [0.0f64; 4];
    let mut blocks = cells.chunks_exact(4);
    for b in &mut blocks {
        for (a, &i) in acc.iter_mut().zip(b) {
            *a += f(i);
        }
    }
    for (a, &i) in acc.iter_mut().zip(blocks.remainder()) {
        *a += f(i);
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3])
}

/// The iteration's starting pressure: the contact of a Winkler bed whose springs are as stiff
/// as a cell of the solid is on its own (pressure over the normal displacement it causes at
/// its own centre, `1 / self_compliance`, the kernel at offset zero, m/Pa).
///
/// A bed of that stiffness sinks about as far as the solid under the same load, so its
/// contact is close to the solid's: on the speed benchmark's ball and cylinder the solve then
/// takes 9 iterations instead of 11 and 12 from a bed of unit stiffness, whose contact covers
/// every cell the indentor covers. The solution is the same problem's, to the same tolerance.
pub(super) fn winkler_start(
    self_compliance: f64,
    relief: &[f64],
    area: f64,
    force: f64,
) -> Vec<f64> {
    // A solid's own cell always gives way under its own load; a bed of unit stiffness (every
    // covered cell touching) is the start should a kernel ever say otherwise.
    let modulus = if self_compliance > 0.0 && self_compliance.is_finite() {
        1.0 / self_compliance
    } else {
        1.0
    };
    WinklerLayer { modulus }.solve(relief, area, force).pressure
}

/// `out += sum_j d_j K(. - j)` on a `bx x by` window for the cells and values `(j, d_j)` of
/// `delta`, with `kernel` the window's kernel at every offset ([`super::conv::ConvPlans::window_kernel`]).
fn add_kernels(kernel: &[f64], bx: usize, by: usize, delta: &[(usize, f64)], out: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        return unsafe { add_kernels_avx2(kernel, bx, by, delta, out) };
    }
    add_kernels_generic(kernel, bx, by, delta, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn add_kernels_avx2(kernel: &[f64], bx: usize, by: usize, delta: &[(usize, f64)], out: &mut [f64]) {
    add_kernels_generic(kernel, bx, by, delta, out)
}

#[inline(always)]
fn add_kernels_generic(
    kernel: &[f64],
    bx: usize,
    by: usize,
    delta: &[(usize, f64)],
    out: &mut [f64],
) {
    let wk = 2 * bx - 1;
    for &(j, d) in delta {
        let (jy, jx) = (j / bx, j % bx);
        for (iy, row) in out.chunks_exact_mut(bx).enumerate() {
            let k = &kernel[(iy + by - 1 - jy) * wk + (bx - 1 - jx)..][..bx];
            for (o, &kv) in row.iter_mut().zip(k) {
                *o += d * kv;
            }
        }
    }
}
