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
//! without contact is the camera's noise alone, about a fifth of a millisecond on one core:
//! some 22,000 standard normal draws for three 86 x 86 white fields on a lattice 3 px coarse
//! (the ziggurat's common case inline, on words read from the stream a block at a time), their
//! separable blur and bilinear interpolation into three correlated fields, then the
//! quantization and the interleaving into the image. Contact adds, in shares of the flat
//! square's frame (a time profile; docs/speed.md): the contact solve (30 %), whose 10
//! iterations each transform the conjugate direction on the FFT box over the indentor's
//! footprint, while the displacement of the next pressure follows by linearity from the two
//! of the iteration plus a direct sum over the few cells the step cut off or brought in (a
//! transform only while the contact is still settling); the optics (27 %, `optics.rs`): the
//! solver grid's three fields resampled and blurred into the 224 x 224 image as one separable
//! operator, the indentor's relief traced over the contact and the depth it raises the gel
//! by blurred over its own box; the whole grid's displacement (17 %), one real-to-complex
//! transform per load, every field's spectrum in one pass and one inverse per field. The
//! convolutions are vectorized, and compiled for AVX2 where the CPU has it. The arithmetic
//! is the straightforward path's up to the rounding of the transforms, of the linear update
//! and of the optics' order, which tests (`tests.rs`, against `reference.rs` and the public
//! `image(field(..))`) pin to well within the quantization step; the camera's noise and
//! quantization are the reference's to the bit.

use std::path::Path;

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::SensorModel;
use crate::contact::{Contact, Grid};
use crate::elastic::{ContactSolution, HalfSpace, HalfSpaceSolution, SurfaceDisplacement};
use crate::error::ParamError;
use crate::observation::{DAIMON_SIZE, DaimonObservation, Observation, SensorKind};
use crate::params::{Checker, SensorParams};
use crate::traction::{Traction, traction_of};

mod camera;
mod composite;
mod normal;
mod optics;

use camera::{CameraScratch, blur_mm, correlated_noise, gaussian_taps};
pub use composite::{COMPOSITE_SHAPE, composite};
use optics::{BlurredResample, Footprint, Resample, add_blurred_box};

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
    /// The solver grid's fields onto the output grid.
    resample: Resample,
    /// The same followed by the blur, as one separable operator.
    optics: BlurredResample,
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
        let out = Grid::covering(params.width, params.width, DAIMON_SIZE, DAIMON_SIZE);
        let resample = Resample::new(&grid, &out);
        let optics = BlurredResample::new(&resample, &blur);
        Self {
            params,
            solver,
            blur,
            resample,
            optics,
        }
    }

    /// The model's parameters.
    pub fn params(&self) -> &DaimonParams {
        &self.params
    }

    /// The 224 x 224 output grid over the sensing area.
    pub fn output_grid(&self) -> Grid {
        self.resample.to()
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
        let (solved, iterations, disp) = self.deform(contact);
        let Some(disp) = disp else {
            return DaimonField {
                solution: HalfSpaceSolution {
                    contact: solved,
                    uz: vec![0.0; self.solver.grid().len()],
                    iterations,
                },
                depth: vec![0.0; n_out],
                shear_x: vec![0.0; n_out],
                shear_y: vec![0.0; n_out],
            };
        };
        let mut along_x = Vec::new();
        let [mut depth, mut shear_x, mut shear_y] = [vec![], vec![], vec![]];
        self.resample.apply(&disp.uz, &mut along_x, &mut depth);
        self.resample.apply(&disp.ux, &mut along_x, &mut shear_x);
        self.resample.apply(&disp.uy, &mut along_x, &mut shear_y);
        // Inside (and just around) the contact the gel takes the indentor's exact shape at the
        // output resolution: depth >= approach - relief wherever the indentor is lower.
        let (coarse, out) = (*self.solver.grid(), self.output_grid());
        let footprint = Footprint::new(&solved.pressure, &coarse, &out);
        footprint.floors(contact, solved.approach, &out, |j, i0, floors| {
            for (d, &f) in depth[j * out.nx + i0..].iter_mut().zip(floors) {
                *d = d.max(f);
            }
        });
        DaimonField {
            solution: HalfSpaceSolution {
                uz: self.solver.normal_displacement(&solved.pressure),
                contact: solved,
                iterations,
            },
            depth,
            shear_x,
            shear_y,
        }
    }

    /// The contact solve and, when it touches (iterations > 0), the surface displacement on
    /// the solver grid.
    fn deform(&self, contact: &Contact) -> (ContactSolution, usize, Option<SurfaceDisplacement>) {
        let (solved, iterations) = self.solve(contact);
        if iterations == 0 {
            return (solved, iterations, None);
        }
        let p = &solved.pressure;
        // A traction in proportion to the pressure (no torsion) transforms the pressure
        // alone; a twisted contact's traction is a field of its own.
        let disp = match traction_of(contact, self.solver.grid(), p) {
            Traction::Proportional(c) => self.solver.displacement_of_pressure(p, c),
            Traction::Field { qx, qy } => self.solver.displacement(p, &qx, &qy),
        };
        (solved, iterations, Some(disp))
    }

    /// The observation the camera and vendor software would report for `field`.
    pub fn image(&self, field: &DaimonField, rng: &mut ChaCha8Rng) -> DaimonObservation {
        let mut f = Frame::default();
        let fields = [&field.depth[..], &field.shear_x, &field.shear_y];
        self.blur_field(fields, &mut f.channels, &mut f.camera);
        self.camera(rng, &mut f.channels, &mut f.camera)
    }

    /// The blurred depth and shear (mm) of the output-grid `fields` (m) into `channels`, one
    /// after the other: the camera's optics over the public field.
    fn blur_field(&self, fields: [&[f64]; 3], channels: &mut Vec<f32>, s: &mut CameraScratch) {
        channels.resize(3 * DAIMON_SIZE * DAIMON_SIZE, 0.0);
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, checked just above.
            return unsafe { self.blur_field_avx2(fields, channels, s) };
        }
        self.blur_field_generic(fields, channels, s)
    }

    /// [`Daimon::blur_field`] compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn blur_field_avx2(&self, fields: [&[f64]; 3], channels: &mut [f32], s: &mut CameraScratch) {
        self.blur_field_generic(fields, channels, s)
    }

    #[inline(always)]
    fn blur_field_generic(&self, fields: [&[f64]; 3], channels: &mut [f32], s: &mut CameraScratch) {
        let n = DAIMON_SIZE;
        for (src, dst) in fields.into_iter().zip(channels.chunks_exact_mut(n * n)) {
            blur_mm(src, n, &self.blur, dst, s);
        }
    }

    /// The blurred depth and shear (mm) of a contact into `channels`, straight from the
    /// solver grid's displacement `disp` (`optics.rs`): the same optics as
    /// [`Daimon::blur_field`] of [`Daimon::field`], in another order.
    fn blur_contact(
        &self,
        contact: &Contact,
        solved: &ContactSolution,
        disp: &SurfaceDisplacement,
        f: &mut Frame,
    ) {
        let n = DAIMON_SIZE;
        let Frame {
            channels,
            camera: s,
            gel,
            along_x,
            boxed,
        } = f;
        channels.resize(3 * n * n, 0.0);
        let (coarse, out) = (*self.solver.grid(), self.output_grid());
        // Where the indentor is above the interpolated gel, the depth it raises the gel by,
        // over the box of output pixels the contact spans.
        let footprint = Footprint::new(&solved.pressure, &coarse, &out);
        let (rows, cols) = (footprint.rows.clone(), footprint.cols.clone());
        boxed.clear();
        boxed.resize(rows.len() * cols.len(), 0.0);
        self.resample
            .apply_box(&disp.uz, rows.clone(), cols.clone(), along_x, gel);
        footprint.floors(contact, solved.approach, &out, |j, i0, floors| {
            let at = (j - rows.start) * cols.len() + i0 - cols.start;
            for ((b, &f), &v) in boxed[at..].iter_mut().zip(floors).zip(&gel[at..]) {
                *b = if f > v { ((f - v) * 1e3) as f32 } else { 0.0 };
            }
        });
        let fields = [&disp.uz[..], &disp.ux, &disp.uy];
        let raised = Raised { boxed, rows, cols };
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, checked just above.
            return unsafe { self.blur_contact_avx2(fields, raised, channels, s) };
        }
        self.blur_contact_generic(fields, raised, channels, s)
    }

    /// The linear part of [`Daimon::blur_contact`] compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn blur_contact_avx2(
        &self,
        fields: [&[f64]; 3],
        raised: Raised<'_>,
        channels: &mut [f32],
        s: &mut CameraScratch,
    ) {
        self.blur_contact_generic(fields, raised, channels, s)
    }

    /// The solver grid's `fields` resampled and blurred into `channels`, and the blur of
    /// the depth the indentor raises added to the depth.
    #[inline(always)]
    fn blur_contact_generic(
        &self,
        fields: [&[f64]; 3],
        raised: Raised<'_>,
        channels: &mut [f32],
        s: &mut CameraScratch,
    ) {
        let n = DAIMON_SIZE;
        for (src, dst) in fields.into_iter().zip(channels.chunks_exact_mut(n * n)) {
            self.optics.apply(src, dst, s);
        }
        let Raised { boxed, rows, cols } = raised;
        add_blurred_box(boxed, rows, cols, n, &self.blur, &mut channels[..n * n], s);
    }

    /// The camera and the reconstruction over the blurred depth and shear `channels` (mm):
    /// spatially correlated errors, the depth quantized, the channels interleaved.
    ///
    /// Compiled twice, for the baseline x86-64 (SSE2) and for AVX2, and the AVX2 build run
    /// where the CPU has it: twice the vector width for the convolutions, the same results
    /// to the bit (IEEE operations lane by lane, and Rust never fuses a multiply and an add).
    fn camera(
        &self,
        rng: &mut ChaCha8Rng,
        channels: &mut [f32],
        s: &mut CameraScratch,
    ) -> DaimonObservation {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, checked just above.
            return unsafe { self.camera_avx2(rng, channels, s) };
        }
        self.camera_generic(rng, channels, s)
    }

    /// [`Daimon::camera`] compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn camera_avx2(
        &self,
        rng: &mut ChaCha8Rng,
        channels: &mut [f32],
        s: &mut CameraScratch,
    ) -> DaimonObservation {
        self.camera_generic(rng, channels, s)
    }

    /// The body of [`Daimon::camera`], inlined into each build.
    #[inline(always)]
    fn camera_generic(
        &self,
        rng: &mut ChaCha8Rng,
        channels: &mut [f32],
        s: &mut CameraScratch,
    ) -> DaimonObservation {
        let n = DAIMON_SIZE;
        let p = &self.params;
        let (depth, shear) = channels.split_at_mut(n * n);
        let (sx, sy) = shear.split_at_mut(n * n);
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
        // `image(&field(contact))`, on this thread's buffers and without the unblurred
        // field, which the observation does not show (`optics.rs`).
        FRAME.with(|cell| {
            let mut fresh = Frame::default();
            let mut held = cell.try_borrow_mut();
            let f = match held.as_mut() {
                Ok(f) => &mut **f,
                Err(_) => &mut fresh,
            };
            let (solved, _, disp) = self.deform(contact);
            match disp {
                Some(disp) => self.blur_contact(contact, &solved, &disp, f),
                None => {
                    f.channels.clear();
                    f.channels.resize(3 * DAIMON_SIZE * DAIMON_SIZE, 0.0);
                }
            }
            Observation::Daimon(self.camera(rng, &mut f.channels, &mut f.camera))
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

/// The buffers of one frame, some 1.5 MB, kept per thread between frames ([`FRAME`]): fresh
/// allocations of that size cost more in page faults than the frame's arithmetic.
#[derive(Debug, Default)]
struct Frame {
    /// The three camera channels (mm), one after the other.
    channels: Vec<f32>,
    camera: CameraScratch,
    /// The interpolated gel's depth over the box of output pixels the contact spans (m).
    gel: Vec<f64>,
    /// The source rows of that box interpolated along x.
    along_x: Vec<f64>,
    /// The depth the indentor raises the interpolated gel by (mm), over the box of output
    /// pixels the contact spans (zero where it does not).
    boxed: Vec<f32>,
}

/// The depth the indentor raises the gel by, over the box of the output image where it is
/// non-zero.
struct Raised<'a> {
    boxed: &'a [f32],
    rows: std::ops::Range<usize>,
    cols: std::ops::Range<usize>,
}

thread_local! {
    /// This thread's frame buffers.
    static FRAME: std::cell::RefCell<Frame> = std::cell::RefCell::default();
}

#[cfg(test)]
mod reference;
#[cfg(test)]
mod tests;
