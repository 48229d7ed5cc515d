//! Contact mechanics of the sensors' elastic skins, shared by the three models.
//!
//! Two limits of an elastic layer pressed by a rigid indentor (Johnson, *Contact Mechanics*,
//! 1985; formulas, signs and sources in docs/physics.md, "Contact mechanics shared by the three
//! models"):
//! - [`WinklerLayer`], a thin layer on a rigid backing, or a lattice whose cells deform on
//!   their own: a bed of springs, `p = k (d - h)` where it touches. A sphere gives `F ~ d^2`,
//!   a flat punch `F ~ d`.
//! - [`HalfSpace`], a soft gel: the Boussinesq (normal) and Cerruti (tangential) surface
//!   kernels of a half-space ([`HalfSpace::new`]), or those of an elastic layer of finite
//!   thickness bonded to a rigid base ([`HalfSpace::bonded_layer`], [`LayerFactors`]), with
//!   the frictionless normal contact solved exactly on a grid by the load-controlled
//!   conjugate-gradient method of Polonsky and Keer (Wear 231, 1999), the convolutions done by
//!   FFT. On a half-space a sphere gives Hertz, `F ~ d^(3/2)`, and the imprint spreads beyond
//!   the contact (sink-in) as `1/r`; a bonded layer is stiffer once the contact is not small
//!   against its thickness, and its far field dies out within a few thicknesses (for a nearly
//!   incompressible layer as a shallow bulge: the material pressed down flows outward).
//!
//! Grids are row-major, `ny` rows of `nx` cells, as [`Grid`] samples them. Relief values of
//! `f64::INFINITY` mark cells the indentor does not cover; they never touch.

use std::f64::consts::PI;

use crate::contact::{Contact, Grid};

mod conv;
mod layer;
mod solve;

use conv::{ConvPlans, ConvScratch};

use layer::LayerCorrection;
pub use layer::LayerFactors;

/// Pressure field and approach of a solved contact.
#[derive(Debug, Clone)]
pub struct ContactSolution {
    /// Approach of the rigid indentor into the undeformed surface (m).
    pub approach: f64,
    /// Contact pressure on each cell (Pa), row-major.
    pub pressure: Vec<f64>,
}

/// A bed of independent springs: a thin layer on a rigid backing (the Winkler foundation).
#[derive(Debug, Clone, Copy)]
pub struct WinklerLayer {
    /// Foundation modulus: pressure per unit compression (Pa/m = N/m^3); for a layer of
    /// thickness `t` and (constrained) modulus `E`, `E / t`.
    pub modulus: f64,
}

impl WinklerLayer {
    /// Normal force (N) when the indentor of `relief` has approached by `approach` (m).
    pub fn force_at(&self, relief: &[f64], cell_area: f64, approach: f64) -> f64 {
        let s: f64 = relief.iter().map(|&h| (approach - h).max(0.0)).sum();
        self.modulus * cell_area * s
    }

    /// Solves for the approach that carries `force` (N) and the resulting pressure.
    ///
    /// Exact: the force is piecewise linear in the approach, so the root is found on the
    /// sorted reliefs. A relief that covers no cell gives zero pressure.
    pub fn solve(&self, relief: &[f64], cell_area: f64, force: f64) -> ContactSolution {
        let mut sorted: Vec<f64> = relief.iter().copied().filter(|h| h.is_finite()).collect();
        if force <= 0.0 || sorted.is_empty() {
            return ContactSolution {
                approach: 0.0,
                pressure: vec![0.0; relief.len()],
            };
        }
        sorted.sort_by(f64::total_cmp);
        let target = force / (self.modulus * cell_area); // sum of (d - h_i) over touching cells
        let mut sum_h = 0.0;
        let mut approach = f64::INFINITY;
        for (k, &h) in sorted.iter().enumerate() {
            sum_h += h;
            let n = (k + 1) as f64;
            // With cells 0..=k touching, d = (target + sum_h) / n; valid if below the next relief.
            let d = (target + sum_h) / n;
            let next = sorted.get(k + 1).copied().unwrap_or(f64::INFINITY);
            if d <= next {
                approach = d;
                break;
            }
        }
        let pressure = relief
            .iter()
            .map(|&h| self.modulus * (approach - h).max(0.0))
            .collect();
        ContactSolution { approach, pressure }
    }
}

/// A Winkler bed sampled on a grid: the pad of a sensor whose skin is a bed of springs.
#[derive(Debug, Clone, Copy)]
pub struct WinklerPad {
    /// The contact grid over the pad.
    pub grid: Grid,
    /// The bed.
    pub layer: WinklerLayer,
}

impl WinklerPad {
    /// The pressure and approach under `contact` (zero when it does not touch).
    pub fn solve(&self, contact: &Contact) -> ContactSolution {
        if !contact.is_touching() {
            return ContactSolution {
                approach: 0.0,
                pressure: vec![0.0; self.grid.len()],
            };
        }
        let relief = contact.relief().sample(&self.grid);
        self.layer
            .solve(&relief, self.grid.cell_area(), contact.normal_force)
    }

    /// The approach (m) under `contact`'s normal force.
    pub fn indentation(&self, contact: &Contact) -> f64 {
        self.solve(contact).approach
    }

    /// The normal force (N) that presses `contact`'s indentor in by `depth` (m).
    pub fn force_at(&self, contact: &Contact, depth: f64) -> f64 {
        let relief = contact.relief().sample(&self.grid);
        self.layer.force_at(&relief, self.grid.cell_area(), depth)
    }
}

/// Surface displacements of a half-space, each a row-major grid (m).
#[derive(Debug, Clone)]
pub struct SurfaceDisplacement {
    /// Normal displacement, positive into the solid (depression).
    pub uz: Vec<f64>,
    /// In-plane displacement along x.
    pub ux: Vec<f64>,
    /// In-plane displacement along y.
    pub uy: Vec<f64>,
}
/// `ln(v + sqrt(u^2 + v^2))`, stable for negative v.
fn ln_v_plus_r(u: f64, v: f64) -> f64 {
    let r = u.hypot(v);
    if v >= 0.0 {
        (v + r).ln()
    } else {
        (u * u / (r - v)).ln()
    }
}

/// Primitives `P(u, v)` whose mixed second derivative is the kernel named; the integral of the
/// kernel over a cell is the usual four-corner difference of `P`.
mod prim {
    use super::*;
    /// d2/du dv = 1 / r: u ln(v + r) + v ln(u + r)
    pub(super) fn inv_r(u: f64, v: f64) -> f64 {
        u_ln(u, v) + u_ln(v, u)
    }
    fn u_ln(u: f64, v: f64) -> f64 {
        if u == 0.0 { 0.0 } else { u * ln_v_plus_r(u, v) }
    }
    /// d2/du dv = u^2 / r^3
    pub(super) fn u2_r3(u: f64, v: f64) -> f64 {
        u_ln(v, u)
    }
    /// d2/du dv = u v / r^3
    pub(super) fn uv_r3(u: f64, v: f64) -> f64 {
        -u.hypot(v)
    }
    /// d2/du dv = u / r^2
    pub(super) fn u_r2(u: f64, v: f64) -> f64 {
        let a = if u == 0.0 { 0.0 } else { u * (v / u).atan() };
        let r2 = u * u + v * v;
        let b = if v == 0.0 || r2 == 0.0 {
            0.0
        } else {
            0.5 * v * r2.ln()
        };
        a + b
    }
}

/// Integral over the cell `[-a, a] x [-b, b]` of `k(x - x', y - y')`, for the field point
/// (x, y), from the kernel's primitive.
fn cell_integral(p: fn(f64, f64) -> f64, x: f64, y: f64, a: f64, b: f64) -> f64 {
    p(x + a, y + b) - p(x - a, y + b) - p(x + a, y - b) + p(x - a, y - b)
}

/// An elastic half-space sampled on a grid: surface kernels, normal contact solver and the
/// surface displacement field of given tractions.
///
/// Also the same for an elastic layer bonded to a rigid base ([`HalfSpace::bonded_layer`]):
/// its kernels are the half-space's plus the smooth, decaying differences of
/// [`LayerFactors`], so the solver and its cost per frame are the same.
pub struct HalfSpace {
    grid: Grid,
    /// Layer thickness (m); infinite for the half-space.
    thickness: f64,
    /// FFT plans and kernel spectra per window size, over the kernels' real-space
    /// influence coefficients: [normal->uz, shear_x->ux, shear_y->uy, shear_x->uy
    /// (= shear_y->ux), normal->ux (= -(shear_x->uz): reciprocity for this odd kernel),
    /// normal->uy], each on the wrapped `2 nx x 2 ny` grid of cell offsets.
    plans: ConvPlans,
}

impl std::fmt::Debug for HalfSpace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("HalfSpace")
            .field("grid", &self.grid)
            .field("thickness", &self.thickness)
            .finish_non_exhaustive()
    }
}

/// Outcome of the iterative normal-contact solve.
#[derive(Debug, Clone)]
pub struct HalfSpaceSolution {
    /// Pressure and approach.
    pub contact: ContactSolution,
    /// Normal surface displacement produced by that pressure (m, positive into the gel).
    pub uz: Vec<f64>,
    /// Conjugate-gradient iterations used.
    pub iterations: usize,
}

impl HalfSpace {
    /// A half-space of Young's modulus `youngs` (Pa) and Poisson ratio `poisson` on `grid`.
    pub fn new(grid: Grid, youngs: f64, poisson: f64) -> Self {
        Self::build(grid, youngs, poisson, None)
    }

    /// An elastic layer of `thickness` (m) bonded to a rigid base, of Young's modulus
    /// `youngs` (Pa) and Poisson ratio `poisson`, on `grid`: the kernels of [`LayerFactors`].
    ///
    /// The bonded-layer compliances are closed forms in the Fourier domain. They are not
    /// sampled directly on the padded FFT grid: that grid is periodic (its transform would
    /// give the response of a lattice of contacts 2 grid widths apart) and the half-space's
    /// `1/k` at `k = 0` has no finite sample. Instead the difference from the half-space,
    /// which is smooth and free of the `1/r` singularity, is transformed to real space once
    /// (Hankel transforms, `LayerCorrection`) and added to the exact cell integrals of the
    /// half-space kernels; the sum is the bonded layer's influence coefficient of each cell,
    /// and the FFT then does the linear convolution as before. For thickness -> infinity the
    /// correction vanishes (test `a_thick_layer_is_the_half_space`).
    pub fn bonded_layer(grid: Grid, youngs: f64, poisson: f64, thickness: f64) -> Self {
        Self::build(grid, youngs, poisson, Some(thickness))
    }

    /// Layer thickness (m); infinite for the half-space.
    pub fn thickness(&self) -> f64 {
        self.thickness
    }

    fn build(grid: Grid, youngs: f64, poisson: f64, thickness: Option<f64>) -> Self {
        let (w, h) = (2 * grid.nx, 2 * grid.ny);
        let nu = poisson;
        let shear_mod = youngs / (2.0 * (1.0 + nu));
        let (a, b) = (0.5 * grid.dx, 0.5 * grid.dy);
        // Coefficients of the Boussinesq and Cerruti point-load solutions (Johnson 3.19, 3.86).
        let c_nn = (1.0 - nu * nu) / (PI * youngs);
        let c_tt_r = (1.0 - nu) / (2.0 * PI * shear_mod);
        let c_tt_u2 = nu / (2.0 * PI * shear_mod);
        let c_couple = -(1.0 - 2.0 * nu) / (4.0 * PI * shear_mod);
        let layer = thickness.map(|t| LayerCorrection::new(&grid, youngs, nu, t));
        let mut spatial: Vec<Vec<f64>> = vec![vec![0.0; w * h]; 6];
        for iy in 0..h {
            // Offsets -(ny-1)..=(ny-1) wrap around; the offset of +-ny is never read.
            let oy = if iy < grid.ny {
                iy as f64
            } else if iy > grid.ny {
                iy as f64 - h as f64
            } else {
                continue;
            };
            for ix in 0..w {
                let ox = if ix < grid.nx {
                    ix as f64
                } else if ix > grid.nx {
                    ix as f64 - w as f64
                } else {
                    continue;
                };
                let (x, y) = (ox * grid.dx, oy * grid.dy);
                let i_r = cell_integral(prim::inv_r, x, y, a, b);
                // u^2/r^3 along x, and its mirror along y (swap the roles of x and y).
                let i_xx = cell_integral(prim::u2_r3, x, y, a, b);
                let i_yy = cell_integral(|u, v| prim::u2_r3(v, u), x, y, a, b);
                let i_xy = cell_integral(prim::uv_r3, x, y, a, b);
                let i_x = cell_integral(prim::u_r2, x, y, a, b);
                let i_y = cell_integral(|u, v| prim::u_r2(v, u), x, y, a, b);
                let k = iy * w + ix;
                spatial[0][k] = c_nn * i_r;
                spatial[1][k] = c_tt_r * i_r + c_tt_u2 * i_xx;
                spatial[2][k] = c_tt_r * i_r + c_tt_u2 * i_yy;
                spatial[3][k] = c_tt_u2 * i_xy;
                spatial[4][k] = c_couple * i_x;
                spatial[5][k] = c_couple * i_y;
                if let Some(layer) = &layer {
                    let d = layer.kernels(x, y, grid.cell_area());
                    for (s, d) in spatial.iter_mut().zip(d) {
                        s[k] += d;
                    }
                }
            }
        }
        let plans = ConvPlans::new(spatial, grid.nx, grid.ny);
        // Every frame with contact needs the whole-grid plan: build it now, not in a frame.
        plans.full();
        Self {
            grid,
            thickness: thickness.unwrap_or(f64::INFINITY),
            plans,
        }
    }

    /// The grid this half-space is sampled on.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// For each term list of `fields`, the inverse transform of `sum_k kernel_k * factor_k *
    /// load_k` on the whole grid (a term is `(kernel, factor, index into loads)`). Each load
    /// is transformed once, over its rows with non-zero values, and serves every field; the
    /// fields' spectra are formed in one pass over them.
    fn combine<const F: usize, const T: usize>(
        &self,
        loads: &[&[f64]],
        fields: [[(usize, f64, usize); T]; F],
    ) -> [Vec<f64>; F] {
        let plan = self.plans.full();
        let nx = self.grid.nx;
        with_scratch(|s| {
            let mut spectra = std::mem::take(&mut s.loads);
            spectra.resize_with(loads.len().max(spectra.len()), Vec::new);
            for (f, spectrum) in loads.iter().zip(spectra.iter_mut()) {
                plan.forward(f, nx, nonzero_rows(f, nx), s);
                std::mem::swap(&mut s.spec, spectrum);
            }
            let views: Vec<&[_]> = spectra.iter().map(Vec::as_slice).collect();
            let mut products = take_products::<F>(s);
            plan.multiply_fields(&fields, &views, &mut products);
            let out = self.inverse_all(&plan, &mut products, s);
            s.products = products.into();
            s.loads = spectra;
            out
        })
    }

    /// The fields of the product spectra `products` on the whole grid (each is consumed by
    /// its inverse transform).
    fn inverse_all<const F: usize>(
        &self,
        plan: &conv::ConvPlan,
        products: &mut [Vec<rustfft::num_complex::Complex64>; F],
        s: &mut ConvScratch,
    ) -> [Vec<f64>; F] {
        let (nx, ny) = (self.grid.nx, self.grid.ny);
        std::array::from_fn(|f| {
            std::mem::swap(&mut s.acc, &mut products[f]);
            let mut out = vec![0.0; nx * ny];
            plan.inverse(ny, nx, &mut out, s);
            std::mem::swap(&mut s.acc, &mut products[f]);
            out
        })
    }

    /// Normal displacement (m, into the solid) under the pressure field `p` (Pa).
    pub fn normal_displacement(&self, p: &[f64]) -> Vec<f64> {
        let [uz] = self.combine(&[p], [[(0, 1.0, 0)]]);
        uz
    }

    /// All three surface displacements under pressure `p` and tangential tractions `qx`, `qy`
    /// (Pa; the traction the indentor applies to the surface).
    pub fn displacement(&self, p: &[f64], qx: &[f64], qy: &[f64]) -> SurfaceDisplacement {
        // Boussinesq: a normal load pulls the surface toward it, u_x = -(1 - 2 nu) P x /
        // (4 pi G r^2) (kernel 4). Cerruti: a tangential load along x sinks the surface ahead
        // of it and lifts it behind, u_z = +(1 - 2 nu) Q x / (4 pi G r^2) (z into the solid;
        // docs/physics.md, Conventions): by reciprocity K_zx(r) = K_xz(-r), which for this
        // odd kernel is the same kernel with the opposite sign. The bonded layer's coupling
        // obeys the same reciprocity. Loads: 0 = p, 1 = qx, 2 = qy.
        let [uz, ux, uy] = self.combine(
            &[p, qx, qy],
            [
                [(0, 1.0, 0), (4, -1.0, 1), (5, -1.0, 2)],
                [(1, 1.0, 1), (3, 1.0, 2), (4, 1.0, 0)],
                [(2, 1.0, 2), (3, 1.0, 1), (5, 1.0, 0)],
            ],
        );
        SurfaceDisplacement { uz, ux, uy }
    }

    /// The surface displacements of [`HalfSpace::displacement`] when the tangential traction
    /// is proportional to the pressure, `q = c p` with `c = traction_per_pressure` (the
    /// uniform-stick and gross-slip tractions of [`crate::traction`] both are).
    ///
    /// The same fields for a fraction of the work: every load is a multiple of one field, so
    /// one forward transform serves all three (only the rows where `p` is non-zero are
    /// transformed), and the kernels are combined in the Fourier domain (for instance
    /// `u_z = (K_zz - c_x K_4 - c_y K_5) * p`, with the coupling kernels of `displacement`).
    pub fn displacement_of_pressure(
        &self,
        p: &[f64],
        traction_per_pressure: [f64; 2],
    ) -> SurfaceDisplacement {
        let plan = self.plans.full();
        let nx = self.grid.nx;
        let [cx, cy] = traction_per_pressure;
        with_scratch(|s| {
            plan.forward(p, nx, nonzero_rows(p, nx), s);
            // The kernel combinations of `displacement`, with qx = cx p and qy = cy p.
            let fields = [
                [(0, 1.0), (4, -cx), (5, -cy)],
                [(1, cx), (3, cy), (4, 1.0)],
                [(2, cy), (3, cx), (5, 1.0)],
            ];
            let mut products = take_products::<3>(s);
            plan.multiply_one_fields(&fields, &s.spec, &mut products);
            let [uz, ux, uy] = self.inverse_all(&plan, &mut products, s);
            s.products = products.into();
            SurfaceDisplacement { uz, ux, uy }
        })
    }
}

/// The scratch's product spectra, `F` of them, taken out of it (put back as `s.products`).
fn take_products<const F: usize>(s: &mut ConvScratch) -> [Vec<rustfft::num_complex::Complex64>; F] {
    let mut held = std::mem::take(&mut s.products);
    held.resize_with(F.max(held.len()), Vec::new);
    let mut held = held.into_iter();
    std::array::from_fn(|_| held.next().unwrap_or_default())
}

thread_local! {
    /// The transforms' buffers, kept per thread between calls: a whole-grid spectrum is over
    /// 100 kB, and a fresh allocation of that size costs more in page faults than the
    /// transform.
    static SCRATCH: std::cell::RefCell<ConvScratch> = std::cell::RefCell::default();
}

/// Runs `f` with this thread's transform buffers (fresh ones if they are in use already).
fn with_scratch<T>(f: impl FnOnce(&mut ConvScratch) -> T) -> T {
    SCRATCH.with(|cell| match cell.try_borrow_mut() {
        Ok(mut s) => f(&mut s),
        Err(_) => f(&mut ConvScratch::default()),
    })
}

/// The range of rows of an `nx`-wide row-major field that holds its non-zero values (an
/// empty range at 0 when there are none).
fn nonzero_rows(v: &[f64], nx: usize) -> (usize, usize) {
    let row_nonzero = |j: &usize| v[j * nx..(j + 1) * nx].iter().any(|&x| x != 0.0);
    let ny = v.len() / nx;
    match (0..ny).find(row_nonzero) {
        Some(first) => (first, (0..ny).rfind(row_nonzero).unwrap_or(first) + 1),
        None => (0, 0),
    }
}

#[cfg(test)]
pub(crate) mod reference;
#[cfg(test)]
mod tests;
