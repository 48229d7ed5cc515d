//! Daimon (vision-based): a camera under a soft black gel; the vendor software reports the
//! gel surface's depth (normal deformation) and shear (in-plane displacement) fields.
//!
//! Physics: the gel is an elastic layer of finite thickness bonded to the rigid window
//! ([`HalfSpace::bonded_layer`], the bonded-layer surface compliances of
//! [`crate::elastic::LayerFactors`]). The frictionless normal contact is solved exactly on a
//! solver grid ([`HalfSpace::solve`], Polonsky-Keer), so the approach follows from the grasp
//! force through the layer's stiffness: Hertz-like (`F ~ d^(3/2)` for a ball) while the
//! contact is small against the thickness, stiffer as it widens. The tangential load is
//! spread over the contact ([`crate::traction`]) and the surface displacement of pressure and
//! traction together comes from the layer's normal, tangential and coupling kernels; far from
//! the contact the nearly incompressible gel bulges slightly instead of sinking as a
//! half-space would. The solver grid is then resampled to the 224 x 224 output, where the gel
//! is re-clamped to the indentor's exact relief inside the contact (the surface cannot pass
//! through the rigid body), and the camera and the vendor's reconstruction add blur, spatially
//! correlated depth and shear errors, and depth quantization.
//!
//! Cost (`examples/daimon_frames.rs` times it, `DAIMON_STAGES=1` stage by stage): a frame
//! without contact is the camera's noise alone, about a third of a millisecond on one core:
//! some 48,000 standard normal draws for three 127 x 127 white fields (the ziggurat's common
//! case inline, on words read from the stream a block at a time; generating the words is
//! some 40 % of it), their separable blur and bilinear interpolation into three correlated
//! fields, then the quantization and the interleaving into the image (together some 30 % of
//! a frame with contact). Contact adds, in shares of the cylinder's frame (the costliest of
//! the benchmark contacts): the contact solve (37 %), whose 10-15 iterations each transform
//! the conjugate direction on the FFT box over the indentor's footprint, while the
//! displacement of the next pressure follows by linearity from the two of the iteration
//! plus a direct sum over the few cells the step cut off or brought in (a transform only
//! while the contact is still settling); the camera's blur of the three fields (12 %); the
//! whole grid's displacement, one real-to-complex transform of the pressure and one inverse
//! per field (11 %); the resampling to 224 x 224 and the re-clamp to the indentor's relief,
//! traced a row at a time (10 %). The
//! convolutions are vectorized, and compiled for AVX2 where the CPU has it. The arithmetic
//! is the straightforward path's up to the rounding of the transforms and of the linear
//! update, which a test (`tests.rs`, against `reference.rs`) pins to well within the
//! quantization step; the camera's blur, noise and quantization are the reference's to the
//! bit.

use std::path::Path;

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::SensorModel;
use crate::contact::{Contact, Grid};
use crate::elastic::{ContactSolution, HalfSpace, HalfSpaceSolution};
use crate::error::ParamError;
use crate::observation::{DAIMON_SIZE, DaimonObservation, Observation, SensorKind};
use crate::params::{Checker, SensorParams};
use crate::traction::{Traction, traction_of};

mod camera;
mod composite;
mod normal;

use camera::{CameraScratch, blur_mm, correlated_noise, gaussian_taps};
pub use composite::{COMPOSITE_SHAPE, composite};

/// Every Daimon model parameter (`assets/sensors/daimon.toml` documents each).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DaimonParams {
    /// Side of the square sensing area imaged into the 224 x 224 frame (m).
    pub width: f64,
    /// Young's modulus of the gel (Pa).
    pub youngs_modulus: f64,
    /// Poisson ratio of the gel (nearly incompressible silicone: ~0.45-0.5).
    pub poisson_ratio: f64,
    /// Gel thickness over the rigid window (m), to which the gel is bonded.
    pub thickness: f64,
    /// Cells per side of the contact-solver grid.
    pub solver_cells: usize,
    /// Relative complementarity tolerance of the contact solve.
    pub solver_tolerance: f64,
    /// Iteration cap of the contact solve.
    pub solver_max_iterations: usize,
    /// Standard deviation of the optical blur, in output pixels.
    pub blur_px: f64,
    /// Depth quantization step of the vendor output (mm).
    pub depth_step_mm: f64,
    /// Standard deviation of the depth error of the reconstructed field (mm).
    pub depth_noise_mm: f64,
    /// Standard deviation of the shear error of the reconstructed field (mm).
    pub shear_noise_mm: f64,
    /// Correlation length of the depth and shear errors (mm): the lag at which their
    /// autocorrelation falls to 1/e (Gaussian autocorrelation). 0 gives white noise.
    pub noise_correlation_mm: f64,
    /// Depth mapped to full intensity in the composite visualization (mm).
    pub composite_depth_full_scale_mm: f64,
    /// Shear magnitude mapped to full intensity in the composite visualization (mm).
    pub composite_shear_full_scale_mm: f64,
}

impl SensorParams for DaimonParams {
    const FILE: &'static str = "daimon.toml";
    const SHIPPED: &'static str = include_str!("../../../assets/sensors/daimon.toml");

    fn validate(&self, origin: &Path) -> Result<(), ParamError> {
        Checker::new(origin)
            .positive("width", self.width, 0.2, "m")
            .within("youngs_modulus", self.youngs_modulus, 1e3, 1e9, "Pa")
            .within(
                "poisson_ratio",
                self.poisson_ratio,
                0.0,
                0.499,
                "(dimensionless; 0.5 is singular for Cerruti's shear terms)",
            )
            .positive("thickness", self.thickness, 0.05, "m")
            .count("solver_cells", self.solver_cells, 8, 512)
            .positive("solver_tolerance", self.solver_tolerance, 0.1, "")
            .count(
                "solver_max_iterations",
                self.solver_max_iterations,
                1,
                100_000,
            )
            .within("blur_px", self.blur_px, 0.0, 20.0, "px")
            .within("depth_step_mm", self.depth_step_mm, 0.0, 1.0, "mm")
            .within("depth_noise_mm", self.depth_noise_mm, 0.0, 1.0, "mm")
            .within("shear_noise_mm", self.shear_noise_mm, 0.0, 1.0, "mm")
            .within(
                "noise_correlation_mm",
                self.noise_correlation_mm,
                0.0,
                5.0,
                "mm",
            )
            .positive(
                "composite_depth_full_scale_mm",
                self.composite_depth_full_scale_mm,
                100.0,
                "mm",
            )
            .positive(
                "composite_shear_full_scale_mm",
                self.composite_shear_full_scale_mm,
                100.0,
                "mm",
            )
            .finish()
    }
}

/// The Daimon model, with its solver kernels precomputed.
#[derive(Debug)]
pub struct Daimon {
    params: DaimonParams,
    solver: HalfSpace,
    blur: Vec<f32>,
}

/// Everything the model computed for one contact, before the camera.
#[derive(Debug, Clone)]
pub struct DaimonField {
    /// The contact solve on the solver grid.
    pub solution: HalfSpaceSolution,
    /// Depth, shear x, shear y on the 224 x 224 output grid (m), noise-free.
    pub depth: Vec<f64>,
    /// In-plane displacement along x (m).
    pub shear_x: Vec<f64>,
    /// In-plane displacement along y (m).
    pub shear_y: Vec<f64>,
}

impl Daimon {
    /// Builds the model (precomputes the bonded-layer kernels).
    pub fn new(params: DaimonParams) -> Self {
        let n = params.solver_cells;
        let grid = Grid::covering(params.width, params.width, n, n);
        let solver = HalfSpace::bonded_layer(
            grid,
            params.youngs_modulus,
            params.poisson_ratio,
            params.thickness,
        );
        let blur = gaussian_taps(params.blur_px);
        Self {
            params,
            solver,
            blur,
        }
    }

    /// The model's parameters.
    pub fn params(&self) -> &DaimonParams {
        &self.params
    }

    /// The 224 x 224 output grid over the sensing area.
    pub fn output_grid(&self) -> Grid {
        Grid::covering(
            self.params.width,
            self.params.width,
            DAIMON_SIZE,
            DAIMON_SIZE,
        )
    }

    /// The contact's pressure and approach on the solver grid, and the solve's iterations.
    fn solve(&self, contact: &Contact) -> (ContactSolution, usize) {
        let grid = self.solver.grid();
        if !contact.is_touching() {
            // No load: no pressure, whatever the relief.
            return self.solver.solve_pressure(&[], 0.0, 0.0, 0);
        }
        let relief = contact.relief().sample(grid);
        self.solver.solve_pressure(
            &relief,
            contact.normal_force,
            self.params.solver_tolerance,
            self.params.solver_max_iterations,
        )
    }

    /// The noise-free deformation field of `contact`.
    pub fn field(&self, contact: &Contact) -> DaimonField {
        let n_out = DAIMON_SIZE * DAIMON_SIZE;
        let mut f = Frame::default();
        let (solved, iterations) = self.deform(contact, &mut f);
        let uz = if iterations == 0 {
            vec![0.0; self.solver.grid().len()]
        } else {
            self.solver.normal_displacement(&solved.pressure)
        };
        let field = |v: Vec<f64>| if iterations == 0 { vec![0.0; n_out] } else { v };
        DaimonField {
            solution: HalfSpaceSolution {
                contact: solved,
                uz,
                iterations,
            },
            depth: field(f.depth),
            shear_x: field(f.shear_x),
            shear_y: field(f.shear_y),
        }
    }

    /// The contact solve and, when it touches (iterations > 0), the noise-free depth and
    /// shear on the output grid, into `f` (left as it was otherwise).
    fn deform(&self, contact: &Contact, f: &mut Frame) -> (ContactSolution, usize) {
        let (solved, iterations) = self.solve(contact);
        if iterations == 0 {
            return (solved, iterations);
        }
        let p = &solved.pressure;
        // A traction in proportion to the pressure (no torsion) transforms the pressure
        // alone; a twisted contact's traction is a field of its own.
        let disp = match traction_of(contact, self.solver.grid(), p) {
            Traction::Proportional(c) => self.solver.displacement_of_pressure(p, c),
            Traction::Field { qx, qy } => self.solver.displacement(p, &qx, &qy),
        };
        let coarse = *self.solver.grid();
        let out = self.output_grid();
        let resample = Resample::new(&coarse, &out);
        resample.apply(&disp.uz, &mut f.along_x, &mut f.depth);
        resample.apply(&disp.ux, &mut f.along_x, &mut f.shear_x);
        resample.apply(&disp.uy, &mut f.along_x, &mut f.shear_y);
        // Inside (and just around) the contact the gel takes the indentor's exact shape at the
        // output resolution: depth >= approach - relief wherever the indentor is lower.
        let touching = dilate(
            &p.iter().map(|&v| v > 0.0).collect::<Vec<_>>(),
            coarse.nx,
            coarse.ny,
        );
        let relief = contact.relief();
        let approach = solved.approach;
        let scale = coarse.nx as f64 / out.nx as f64;
        let depth = &mut f.depth;
        let xs: Vec<f64> = (0..out.nx).map(|i| out.x(i)).collect();
        // Per output column, its coarse column.
        let cols: Vec<usize> = (0..out.nx)
            .map(|i| (((i as f64 + 0.5) * scale) as usize).min(coarse.nx - 1))
            .collect();
        let mut relief_row = vec![0.0; out.nx];
        for (j, depth) in depth.chunks_exact_mut(out.nx).enumerate() {
            let cj = ((j as f64 + 0.5) * scale) as usize;
            let row = &touching[cj.min(coarse.ny - 1) * coarse.nx..][..coarse.nx];
            // The run of output columns over touching coarse cells (in order, as `cols` is).
            let Some(i0) = cols.iter().position(|&c| row[c]) else {
                continue;
            };
            let i1 = cols.iter().rposition(|&c| row[c]).map_or(i0, |i| i + 1);
            relief.at_row(&xs[i0..i1], out.y(j), &mut relief_row[i0..i1]);
            for i in i0..i1 {
                if row[cols[i]] {
                    depth[i] = depth[i].max(approach - relief_row[i]);
                }
            }
        }
        (solved, iterations)
    }

    /// The observation the camera and vendor software would report for `field`.
    pub fn image(&self, field: &DaimonField, rng: &mut ChaCha8Rng) -> DaimonObservation {
        let mut f = Frame::default();
        let fields = [&field.depth[..], &field.shear_x, &field.shear_y];
        self.camera(Some(fields), rng, &mut f.channels, &mut f.camera)
    }

    /// The camera and the reconstruction over the noise-free depth and shear `fields` (m;
    /// `None`: all zero), with the buffers `channels` and `s`.
    ///
    /// Compiled twice, for the baseline x86-64 (SSE2) and for AVX2, and the AVX2 build run
    /// where the CPU has it: twice the vector width for the convolutions, the same results
    /// to the bit (IEEE operations lane by lane, and Rust never fuses a multiply and an add).
    fn camera(
        &self,
        fields: Option<[&[f64]; 3]>,
        rng: &mut ChaCha8Rng,
        channels: &mut Vec<f32>,
        s: &mut CameraScratch,
    ) -> DaimonObservation {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, checked just above.
            return unsafe { self.camera_avx2(fields, rng, channels, s) };
        }
        self.camera_generic(fields, rng, channels, s)
    }

    /// [`Daimon::camera`] compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn camera_avx2(
        &self,
        fields: Option<[&[f64]; 3]>,
        rng: &mut ChaCha8Rng,
        channels: &mut Vec<f32>,
        s: &mut CameraScratch,
    ) -> DaimonObservation {
        self.camera_generic(fields, rng, channels, s)
    }

    /// The body of [`Daimon::camera`], inlined into each build.
    #[inline(always)]
    fn camera_generic(
        &self,
        fields: Option<[&[f64]; 3]>,
        rng: &mut ChaCha8Rng,
        channels: &mut Vec<f32>,
        s: &mut CameraScratch,
    ) -> DaimonObservation {
        let n = DAIMON_SIZE;
        let p = &self.params;
        channels.resize(3 * n * n, 0.0);
        let (depth, shear) = channels.split_at_mut(n * n);
        let (sx, sy) = shear.split_at_mut(n * n);
        match fields {
            Some(fields) => {
                for (src, dst) in fields.into_iter().zip([&mut *depth, &mut *sx, &mut *sy]) {
                    blur_mm(src, n, &self.blur, dst, s);
                }
            }
            None => {
                for dst in [&mut *depth, &mut *sx, &mut *sy] {
                    dst.fill(0.0);
                }
            }
        }
        // The reconstruction's errors: one correlated field per channel, drawn in the order
        // depth, shear x, shear y.
        let px_mm = p.width * 1e3 / n as f64;
        let sigma_px = 0.5 * p.noise_correlation_mm / px_mm;
        let mut noise = std::mem::take(&mut s.noise);
        noise.resize(3 * n * n, 0.0);
        let (depth_e, shear_e) = noise.split_at_mut(n * n);
        let (sx_e, sy_e) = shear_e.split_at_mut(n * n);
        for e in [&mut *depth_e, &mut *sx_e, &mut *sy_e] {
            correlated_noise(n, sigma_px, rng, e, s);
        }
        // Depth: its error added, then quantized.
        let step = p.depth_step_mm as f32;
        let depth_noise = p.depth_noise_mm as f32;
        if step > 0.0 {
            for (v, &e) in depth.iter_mut().zip(&*depth_e) {
                *v = camera::round((*v + depth_noise * e) / step) * step;
            }
        } else {
            for (v, &e) in depth.iter_mut().zip(&*depth_e) {
                *v += depth_noise * e;
            }
        }
        // Shear: its errors added as the channels are interleaved into the image.
        let shear_noise = p.shear_noise_mm as f32;
        let mut image = Vec::with_capacity(3 * n * n);
        image.extend(
            depth
                .iter()
                .zip(sx.iter().zip(&*sx_e))
                .zip(sy.iter().zip(&*sy_e))
                .flat_map(|((&d, (&x, &ex)), (&y, &ey))| {
                    [d, x + shear_noise * ex, y + shear_noise * ey]
                }),
        );
        s.noise = noise;
        DaimonObservation { image }
    }

    /// The 240 x 320 x 3 composite visualization (RGB bytes, row-major) that the paper's
    /// raw-Daimon policy consumes: 2 x 2 panels of 120 x 160 px, depth (top left), total
    /// deformation magnitude (top right), shear as hue = direction and value = magnitude
    /// (bottom left), and the printed marker grid displaced by the shear field, as the
    /// camera sees it (bottom right). Fixed full scales (parameters), not per-frame
    /// normalization, so intensities are comparable across frames. Not part of
    /// [`SensorModel::observe`]: computed only when asked for.
    pub fn composite(&self, obs: &DaimonObservation) -> Vec<u8> {
        composite(obs, &self.params)
    }
}

impl SensorModel for Daimon {
    fn kind(&self) -> SensorKind {
        SensorKind::Daimon
    }

    fn observe(&self, contact: &Contact, rng: &mut ChaCha8Rng) -> Observation {
        // `image(&field(contact))`, on this thread's buffers and without the parts of the
        // field that the observation does not show (the solver grid's normal displacement).
        FRAME.with(|cell| {
            let mut fresh = Frame::default();
            let mut held = cell.try_borrow_mut();
            let f = match held.as_mut() {
                Ok(f) => &mut **f,
                Err(_) => &mut fresh,
            };
            let (_, iterations) = self.deform(contact, f);
            let Frame {
                depth,
                shear_x,
                shear_y,
                channels,
                camera,
                ..
            } = f;
            let fields = (iterations > 0).then_some([&depth[..], &shear_x[..], &shear_y[..]]);
            Observation::Daimon(self.camera(fields, rng, channels, camera))
        })
    }

    fn indentation(&self, contact: &Contact) -> f64 {
        self.solve(contact).0.approach
    }

    fn force_at_indentation(&self, contact: &Contact, depth: f64) -> f64 {
        // The solve is load-controlled and the approach grows monotonically with the load:
        // bisect on log(force).
        bisect_force(|f| self.indentation(&contact.clone().with_force(f)), depth)
    }
}

/// Finds the force whose approach is `depth` for a monotone `approach(force)`.
pub(crate) fn bisect_force(approach: impl Fn(f64) -> f64, depth: f64) -> f64 {
    if depth <= 0.0 {
        return 0.0;
    }
    let (mut lo, mut hi) = (1e-6f64.ln(), 1e4f64.ln());
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if approach(mid.exp()) < depth {
            lo = mid
        } else {
            hi = mid
        }
        if hi - lo < 1e-6 {
            break;
        }
    }
    (0.5 * (lo + hi)).exp()
}

/// The buffers of one frame, some 3 MB, kept per thread between frames ([`FRAME`]): fresh
/// allocations of that size cost more in page faults than the frame's arithmetic.
#[derive(Debug, Default)]
struct Frame {
    /// Noise-free depth and shear on the output grid (m).
    depth: Vec<f64>,
    shear_x: Vec<f64>,
    shear_y: Vec<f64>,
    /// Resampling's rows interpolated along x.
    along_x: Vec<f64>,
    /// The three camera channels (mm), one after the other.
    channels: Vec<f32>,
    camera: CameraScratch,
}

thread_local! {
    /// This thread's frame buffers.
    static FRAME: std::cell::RefCell<Frame> = std::cell::RefCell::default();
}

/// Bilinear resampling of cell-centred fields from one grid to another of the same extent,
/// with the weights of each output row and column computed once.
struct Resample {
    from: Grid,
    to: Grid,
    /// Per output column: the two source columns and the weight of the second.
    cols: Vec<(usize, usize, f64)>,
    /// Per output row: the two source rows and the weight of the second.
    rows: Vec<(usize, usize, f64)>,
}

impl Resample {
    fn new(from: &Grid, to: &Grid) -> Self {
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
    fn apply(&self, v: &[f64], along_x: &mut Vec<f64>, out: &mut Vec<f64>) {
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

#[cfg(test)]
mod reference;
#[cfg(test)]
mod tests;
