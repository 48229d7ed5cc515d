//! How the flesh moves below its surface: the elastic displacement field of the surface
//! tractions at the magnets' depth, and the small rotation it gives each magnet.
//!
//! Point solutions of an elastic half-space (Johnson, *Contact Mechanics*, 1985), with `z`
//! the depth below the loaded surface (positive into the solid), `ρ = sqrt(x² + y² + z²)`
//! the distance from the load and `G`, `ν` the shear modulus and Poisson ratio; displacements
//! `u_x`, `u_y` along the surface axes and `u_z` positive into the solid (docs/physics.md,
//! Conventions):
//!
//! - Boussinesq, a normal force `P` pressing into the solid at the origin (§3.2, eq. 3.21):
//!   `u_x = P / (4πG) [x z / ρ³ - (1 - 2ν) x / (ρ (ρ + z))]` (and `u_y` with `y`),
//!   `u_z = P / (4πG) [z² / ρ³ + 2 (1 - ν) / ρ]`.
//! - Cerruti, a tangential force `Q` along +x at the origin (§3.3; its surface values are
//!   eq. 3.86):
//!   `u_x = Q / (4πG ρ) [1 + x² / ρ² + (1 - 2ν) (ρ / (ρ + z) - x² / (ρ + z)²)]`,
//!   `u_y = Q / (4πG ρ) [x y / ρ² - (1 - 2ν) x y / (ρ + z)²]`,
//!   `u_z = Q / (4πG ρ) [x z / ρ² + (1 - 2ν) x / (ρ + z)]`;
//!   a force along +y is the same with `x` and `y` exchanged.
//!
//! At `z = 0` these are the surface kernels of [`crate::elastic::HalfSpace`] (Johnson eq.
//! 3.19 and 3.86, the Cerruti `u_z` with the sign of docs/physics.md open point 1); the tests
//! check that limit against `HalfSpace::displacement`, and the field against the Navier
//! equations of equilibrium and the traction-free surface.
//!
//! **The board.** The flesh is bonded to the rigid board at depth `T`. The half-space field
//! is corrected for it by Steinbrenner's approximation (Steinbrenner 1934, the classical
//! settlement of a finite layer on a rigid base): the displacement of the layer at depth `z`
//! is the half-space's at `z` minus the half-space's at `T` on the same vertical,
//! `u_layer(x, y, z) = u(x, y, z) - u(x, y, T)`, applied to all three components, so nothing
//! moves at the board. It is exact for neither the stresses nor the far field (a bonded
//! layer's response dies out within a few thicknesses; this one's falls as a power of the
//! distance), and it is the closed form that keeps the cost of a model build small.
//!
//! **Rotation.** A magnet turns with the material around it by the small rotation
//! `ω = ½ ∇ × u` (the antisymmetric part of the displacement gradient), taken here by central
//! differences of the layer field over a step of a thousandth of the depth.

use nalgebra::Vector3;
use std::f64::consts::PI;

use crate::contact::Grid;
use crate::traction::Traction;

/// The loads of a point solution: a normal force into the solid, tangential forces along +x
/// and +y.
pub const LOADS: usize = 3;

/// Outputs per magnet: pad-frame displacement (x, y, z; m) and small rotation (x, y, z; rad).
pub const OUTPUTS: usize = 6;

/// Displacement (m) per newton at the point (`x`, `y`) and depth `z` (m, > 0) of a half-space
/// of shear modulus `g` (Pa) and Poisson ratio `nu`, loaded at the surface origin. Row 0: a
/// normal force pressing into the solid (Boussinesq); rows 1 and 2: a tangential force along
/// +x and +y (Cerruti). Columns: `u_x`, `u_y`, `u_z` (`u_z` positive into the solid).
pub fn point_load(x: f64, y: f64, z: f64, g: f64, nu: f64) -> [[f64; 3]; LOADS] {
    let rho = (x * x + y * y + z * z).sqrt();
    let c = 1.0 / (4.0 * PI * g);
    let m = 1.0 - 2.0 * nu;
    let rz = rho + z;
    let rho3 = rho * rho * rho;
    // Boussinesq (Johnson eq. 3.21).
    let radial = x * z / rho3 - m * x / (rho * rz);
    let normal = [
        c * radial,
        c * (y * z / rho3 - m * y / (rho * rz)),
        c * (z * z / rho3 + 2.0 * (1.0 - nu) / rho),
    ];
    // Cerruti (Johnson §3.3), along x and along y.
    let k = c / rho;
    let (r2, rz2) = (rho * rho, rz * rz);
    let cross = k * (x * y / r2 - m * x * y / rz2);
    let along_x = [
        k * (1.0 + x * x / r2 + m * (rho / rz - x * x / rz2)),
        cross,
        k * (x * z / r2 + m * x / rz),
    ];
    let along_y = [
        cross,
        k * (1.0 + y * y / r2 + m * (rho / rz - y * y / rz2)),
        k * (y * z / r2 + m * y / rz),
    ];
    [normal, along_x, along_y]
}

/// The flesh as an elastic layer bonded to the rigid board (Steinbrenner's correction of the
/// half-space, module docs).
#[derive(Debug, Clone, Copy)]
pub struct Layer {
    /// Thickness from the surface to the board (m).
    pub thickness: f64,
    /// Shear modulus (Pa).
    pub shear_modulus: f64,
    /// Poisson ratio.
    pub poisson: f64,
}

impl Layer {
    /// Displacement (m) per newton at (`x`, `y`) and depth `z` (m, in (0, thickness]) of a
    /// point force at the surface origin, as [`point_load`], less the half-space's at the
    /// board on the same vertical.
    pub fn displacement(&self, x: f64, y: f64, z: f64) -> [[f64; 3]; LOADS] {
        let (g, nu) = (self.shear_modulus, self.poisson);
        let at = point_load(x, y, z, g, nu);
        let base = point_load(x, y, self.thickness, g, nu);
        std::array::from_fn(|l| std::array::from_fn(|i| at[l][i] - base[l][i]))
    }

    /// Pad-frame response per newton at (`x`, `y`) and depth `z` of each load: displacement
    /// (x, y, z with +z the pad's outward normal; m) and small rotation `½ ∇ × u` (rad).
    pub fn pad_response(&self, x: f64, y: f64, z: f64) -> [[f64; OUTPUTS]; LOADS] {
        // Pad-frame displacement: z flips (u_z is positive into the solid).
        let pad = |x: f64, y: f64, z: f64| {
            let u = self.displacement(x, y, z);
            u.map(|u| Vector3::new(u[0], u[1], -u[2]))
        };
        let h = 1e-3 * z;
        let at = pad(x, y, z);
        let (xp, xm) = (pad(x + h, y, z), pad(x - h, y, z));
        let (yp, ym) = (pad(x, y + h, z), pad(x, y - h, z));
        // Pad Z points out of the solid: +Z is a smaller depth.
        let (zp, zm) = (pad(x, y, z - h), pad(x, y, z + h));
        std::array::from_fn(|l| {
            let dx = (xp[l] - xm[l]) / (2.0 * h);
            let dy = (yp[l] - ym[l]) / (2.0 * h);
            let dz = (zp[l] - zm[l]) / (2.0 * h);
            let w = Vector3::new(dy.z - dz.y, dz.x - dx.z, dx.y - dy.x) * 0.5;
            let u = at[l];
            [u.x, u.y, u.z, w.x, w.y, w.z]
        })
    }
}

/// The response of every magnet to a unit traction on every cell of the contact grid, built
/// once per model: a frame is then one pass over the cells that carry pressure.
#[derive(Clone)]
pub struct Influence {
    /// Per pascal on a cell: index `((cell * magnets + magnet) * OUTPUTS + output) * LOADS +
    /// load`.
    k: Vec<f64>,
    magnets: usize,
}

impl std::fmt::Debug for Influence {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Influence")
            .field("magnets", &self.magnets)
            .field("coefficients", &self.k.len())
            .finish()
    }
}

impl Influence {
    /// The influence of each cell of `grid` on magnets at the pad-frame positions `magnets`
    /// (below the surface) in `layer`.
    ///
    /// Each cell's traction acts as a point force at its centre. The magnets sit well below
    /// the surface (3.5 mm under 0.5 mm cells, where the point force and the cell's uniform
    /// load differ by about `(a / ρ)² / 12`, under 0.2 %); a field point closer to the
    /// surface than half a cell is evaluated at half a cell, the regularization that keeps the
    /// point solutions finite.
    pub fn new(grid: &Grid, magnets: &[Vector3<f64>], layer: &Layer) -> Self {
        let area = grid.cell_area();
        let min_depth = 0.5 * grid.dx.min(grid.dy);
        let mut k = Vec::with_capacity(grid.len() * magnets.len() * OUTPUTS * LOADS);
        for j in 0..grid.ny {
            for i in 0..grid.nx {
                let (cx, cy) = (grid.x(i), grid.y(j));
                for m in magnets {
                    let depth = (-m.z).clamp(min_depth, layer.thickness);
                    let r = layer.pad_response(m.x - cx, m.y - cy, depth);
                    for o in 0..OUTPUTS {
                        for load in &r {
                            k.push(load[o] * area);
                        }
                    }
                }
            }
        }
        Self {
            k,
            magnets: magnets.len(),
        }
    }

    /// Displacement and rotation of each magnet (the [`OUTPUTS`]) under the pressure `p` (Pa,
    /// one per cell) and the tangential traction `q` (from
    /// [`crate::traction::traction_of`]), added to `out`.
    pub fn apply(&self, p: &[f64], q: &Traction, out: &mut [[f64; OUTPUTS]]) {
        let block = self.magnets * OUTPUTS * LOADS;
        for (cell, &pc) in p.iter().enumerate() {
            if pc == 0.0 {
                continue;
            }
            let load = match q {
                Traction::Proportional(c) => [pc, c[0] * pc, c[1] * pc],
                Traction::Field { qx, qy } => [pc, qx[cell], qy[cell]],
            };
            let k = &self.k[cell * block..(cell + 1) * block];
            for (m, acc) in out.iter_mut().enumerate() {
                for (o, a) in acc.iter_mut().enumerate() {
                    let kk = &k[(m * OUTPUTS + o) * LOADS..(m * OUTPUTS + o + 1) * LOADS];
                    *a += kk[0] * load[0] + kk[1] * load[1] + kk[2] * load[2];
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::elastic::HalfSpace;

    const E: f64 = 1.5e6;
    const NU: f64 = 0.3;

    fn g() -> f64 {
        E / (2.0 * (1.0 + NU))
    }

    #[test]
    fn point_solutions_meet_the_surface_kernels_of_the_half_space() {
        // One loaded cell on a 32 x 32 grid of 0.5 mm cells; the surface displacements of
        // HalfSpace (exact cell integrals, Johnson eq. 3.19 and 3.86) against the point
        // solutions at the surface, a few millimetres away (a point force and a uniformly
        // loaded cell differ there by (a / r)^2 / 12, under 0.2 %).
        let grid = Grid::covering(0.016, 0.016, 32, 32);
        let hs = HalfSpace::new(grid, E, NU);
        let centre = 16 * 32 + 16;
        let (cx, cy) = (grid.x(16), grid.y(16));
        let force = 1000.0 * grid.cell_area();
        for load in 0..LOADS {
            let mut f = [
                vec![0.0; grid.len()],
                vec![0.0; grid.len()],
                vec![0.0; grid.len()],
            ];
            f[load][centre] = 1000.0;
            let s = hs.displacement(&f[0], &f[1], &f[2]);
            for (di, dj) in [(6i32, 0i32), (0, 7), (-5, 4), (4, -6), (-7, -3)] {
                let (i, j) = ((16 + di) as usize, (16 + dj) as usize);
                let k = j * 32 + i;
                let u = point_load(grid.x(i) - cx, grid.y(j) - cy, 0.0, g(), NU)[load];
                let surface = [s.ux[k], s.uy[k], s.uz[k]];
                let scale = surface.iter().fold(0.0f64, |a, v| a.max(v.abs()));
                for c in 0..3 {
                    let point = u[c] * force;
                    assert!(
                        (point - surface[c]).abs() < 0.01 * scale,
                        "load {load}, offset ({di}, {dj}), component {c}: point {point:e} vs \
                         surface {:e}",
                        surface[c]
                    );
                }
            }
        }
    }

    /// Displacement gradient `d u_i / d x_j` of load `l` at depth `z`, by central
    /// differences (x_2 is the depth).
    fn gradient(f: &dyn Fn(f64, f64, f64) -> [f64; 3], p: [f64; 3], h: f64) -> [[f64; 3]; 3] {
        let mut out = [[0.0; 3]; 3];
        for j in 0..3 {
            let (mut a, mut b) = (p, p);
            a[j] += h;
            b[j] -= h;
            let (ua, ub) = (f(a[0], a[1], a[2]), f(b[0], b[1], b[2]));
            for i in 0..3 {
                out[i][j] = (ua[i] - ub[i]) / (2.0 * h);
            }
        }
        out
    }

    #[test]
    fn point_solutions_are_in_equilibrium_with_a_traction_free_surface() {
        let (gm, nu) = (g(), NU);
        let lam = 2.0 * gm * nu / (1.0 - 2.0 * nu);
        for l in 0..LOADS {
            let f = move |x: f64, y: f64, z: f64| point_load(x, y, z, gm, nu)[l];
            // Navier: G lap u + (lambda + G) grad div u = 0 inside, by second differences.
            for p in [[1.1e-3f64, -0.6e-3, 2.0e-3], [-2.5e-3, 1.5e-3, 3.5e-3]] {
                let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
                let h = 1e-3 * r;
                let (mut lap, mut grad_div) = ([0.0; 3], [0.0; 3]);
                for j in 0..3 {
                    let (mut a, mut b) = (p, p);
                    a[j] += h;
                    b[j] -= h;
                    let (ga, gb) = (gradient(&f, a, h), gradient(&f, b, h));
                    for i in 0..3 {
                        // d/dx_j of d u_i / d x_j (the Laplacian) and of d u_j / d x_i.
                        lap[i] += gm * (ga[i][j] - gb[i][j]) / (2.0 * h);
                        grad_div[i] += (lam + gm) * (ga[j][i] - gb[j][i]) / (2.0 * h);
                    }
                }
                for i in 0..3 {
                    let (n, size) = (lap[i] + grad_div[i], lap[i].abs() + grad_div[i].abs());
                    assert!(
                        n.abs() < 1e-3 * size,
                        "load {l}, {p:?}, row {i}: {n:e} of {size:e}"
                    );
                }
            }
            // The surface away from the load carries no traction: sigma_zx, sigma_zy, sigma_zz
            // vanish at z -> 0.
            let p = [1.3e-3, -0.8e-3, 1e-9];
            let gr = gradient(&f, p, 1e-10);
            let div = gr[0][0] + gr[1][1] + gr[2][2];
            let r = (p[0] * p[0] + p[1] * p[1]).sqrt();
            let scale = 1.0 / (4.0 * std::f64::consts::PI * r * r);
            let szx = gm * (gr[2][0] + gr[0][2]);
            let szy = gm * (gr[2][1] + gr[1][2]);
            let szz = 2.0 * gm * gr[2][2] + lam * div;
            for (name, s) in [("zx", szx), ("zy", szy), ("zz", szz)] {
                assert!(s.abs() < 1e-3 * scale, "load {l}: sigma_{name} {s:e}");
            }
        }
    }

    #[test]
    fn the_layer_is_clamped_at_the_board_and_free_above_it() {
        let layer = Layer {
            thickness: 0.008,
            shear_modulus: g(),
            poisson: NU,
        };
        let at_board = layer.displacement(1e-3, -2e-3, 0.008);
        assert!(at_board.iter().flatten().all(|v| *v == 0.0));
        // Below the load it still moves the way the half-space does: down under pressure,
        // along the load under shear.
        let u = layer.displacement(0.0, 0.0, 0.0035);
        assert!(u[0][2] > 0.0 && u[1][0] > 0.0 && u[2][1] > 0.0, "{u:?}");
        // A pressure 2 mm along +x of a point pushes the material there away from it (-x)
        // and turns it about +y, its top toward the load (w_y = (du_X/dZ - du_Z/dX) / 2: the
        // push away weakens toward the surface, which is pulled in, and the material sinks
        // more toward the load).
        let r = layer.pad_response(-2e-3, 0.0, 0.0035);
        assert!(r[0][0] < 0.0 && r[0][4] > 0.0, "{:?}", r[0]);
        // Under the load's axis (x = y = 0) the normal load turns nothing.
        let on_axis = layer.pad_response(0.0, 0.0, 0.0035);
        let scale = on_axis[0][2].abs() / 0.0035;
        for w in &on_axis[0][3..] {
            assert!(w.abs() < 1e-9 * scale, "{w:e} vs {scale:e}");
        }
    }
}
