//! [`Contact`]: everything a sensor model knows about one touch, in the pad's own frame.
//!
//! The pad frame: origin at the centre of the undeformed sensing surface, +z the pad's outward
//! normal (from the pad toward the object), x and y in the surface plane. Units are SI.
//! No physics-engine type appears here, so the models can be driven by closed-form test
//! contacts as easily as by the rapier grasp scene.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::geometry::Shape;

/// One finger's contact with a rigid indentor.
///
/// The indentor's *relief* (its surface height above its own lowest point, seen along the pad
/// normal) is what deforms the pad; how far it sinks in is not given here, because each sensor
/// finds that from [`Contact::normal_force`] through its own contact stiffness.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Contact {
    /// The indentor solid, in its body frame (m).
    pub shape: Shape,
    /// Pose of the indentor's body frame in the pad frame. Only the in-plane position and the
    /// orientation matter: the height along the pad normal is fixed by the touch itself.
    pub pose: Isometry3<f64>,
    /// Normal force pressing the indentor into the pad (N, >= 0; 0 means not touching).
    pub normal_force: f64,
    /// Tangential force the indentor exerts on the pad surface, along pad x and y (N).
    pub tangential_force: [f64; 2],
    /// In-plane displacement of the indentor relative to the pad since first contact (m).
    pub slip: [f64; 2],
    /// Whether the indentor is sliding on the pad (gross slip) rather than sticking.
    pub sliding: bool,
    /// Moment about the pad normal (+z) that the indentor exerts on the pad surface (N m):
    /// the grasp's torsion, resisted by the skin and by friction over the contact (see
    /// [`crate::traction::traction_of`]). 0 where nothing twists.
    #[serde(default)]
    pub torque: f64,
    /// Coulomb friction coefficient of this skin against this indentor: the one that decided
    /// `sliding` (the physics scene's), so the sensor models' sliding traction uses the same
    /// one. [`DEFAULT_FRICTION`] where a contact is made by hand.
    #[serde(default = "default_friction")]
    pub friction: f64,
}

/// The reference contacts every speed measurement of the models uses (the root crate's
/// criterion bench `benches/sensor_models.rs`, the crate's timing examples): none, a point
/// (a 4 mm ball, off-centre), an edge (a 4 mm cylinder on its side) and an area (a 12 mm
/// square punch), 3 N each, and the square twisted by 8 mN m (its rim slipping in
/// torsion), named as the bench names them.
pub fn speed_contacts() -> Vec<(&'static str, Contact)> {
    let id = UnitQuaternion::identity();
    let side = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), std::f64::consts::FRAC_PI_2);
    let ball = Shape::Sphere { radius: 0.004 };
    let cylinder = Shape::Cylinder {
        radius: 0.004,
        half_length: 0.015,
    };
    let square = Shape::Cuboid {
        half_extents: [0.006, 0.006, 0.01],
    };
    vec![
        ("none", Contact::pressed(ball.clone(), id, [0.0, 0.0], 0.0)),
        (
            "small_ball_3N",
            Contact::pressed(ball, id, [0.001, -0.002], 3.0),
        ),
        (
            "cylinder_3N",
            Contact::pressed(cylinder, side, [0.0, 0.0], 3.0),
        ),
        (
            "square_3N",
            Contact::pressed(square.clone(), id, [0.0, 0.0], 3.0),
        ),
        (
            "square_3N_twisted",
            Contact::pressed(square, id, [0.0, 0.0], 3.0).with_torque(8e-3),
        ),
    ]
}

/// The Coulomb friction coefficient of a pad skin (silicone gel, TPU skin or anti-slip tape)
/// against a 3D-printed indentor, where nothing else says: 0.8, the grasp scene's default.
/// A typical value for such soft skins on printed PLA, uncertain by about +-0.2 (the
/// project's sensor notes; no sensor publishes its own).
pub const DEFAULT_FRICTION: f64 = 0.8;

fn default_friction() -> f64 {
    DEFAULT_FRICTION
}

impl Contact {
    /// A contact of `shape`, rotated by `orientation` (body -> pad) and centred over
    /// `center` (pad x, y in m), pressed with `normal_force` (N); no tangential load.
    pub fn pressed(
        shape: Shape,
        orientation: UnitQuaternion<f64>,
        center: [f64; 2],
        normal_force: f64,
    ) -> Self {
        let pose = Isometry3::from_parts(Translation3::new(center[0], center[1], 0.0), orientation);
        Self {
            shape,
            pose,
            normal_force,
            tangential_force: [0.0; 2],
            slip: [0.0; 2],
            sliding: false,
            torque: 0.0,
            friction: DEFAULT_FRICTION,
        }
    }

    /// The same contact with another friction coefficient.
    pub fn with_friction(mut self, friction: f64) -> Self {
        self.friction = friction;
        self
    }

    /// The same contact twisted: `torque` (N m) about the pad normal.
    pub fn with_torque(mut self, torque: f64) -> Self {
        self.torque = torque;
        self
    }

    /// The same contact with another normal force (N).
    pub fn with_force(mut self, normal_force: f64) -> Self {
        self.normal_force = normal_force;
        self
    }

    /// Whether the indentor presses on the pad at all.
    pub fn is_touching(&self) -> bool {
        self.normal_force > 0.0
    }

    /// A sampler of the indentor's relief over the pad, built once per contact.
    pub fn relief(&self) -> Relief<'_> {
        let inv = self.pose.inverse();
        let dir = inv.rotation * Vector3::z();
        // Lowest point along the pad normal: the support point in -z, in the pad frame.
        let lowest = self.pose * self.shape.support_point(&(-dir));
        Relief {
            contact: self,
            inv,
            dir,
            lowest_z: lowest.z,
        }
    }
}

/// The indentor's relief: height of its surface above its own lowest point (m), sampled along
/// lines parallel to the pad normal.
#[derive(Debug)]
pub struct Relief<'a> {
    pub(crate) contact: &'a Contact,
    pub(crate) inv: Isometry3<f64>,
    pub(crate) dir: Vector3<f64>,
    pub(crate) lowest_z: f64,
}

impl Relief<'_> {
    /// Height (m) of the indentor's surface above its lowest point at pad position (x, y);
    /// `f64::INFINITY` where the line along the pad normal misses the indentor.
    pub fn at(&self, x: f64, y: f64) -> f64 {
        // Start the line well below the solid and walk up the pad normal.
        let start_z = self.lowest_z - 1.0;
        let o = self.inv * nalgebra::Point3::new(x, y, start_z);
        match self.contact.shape.first_entry(&o.coords, &self.dir) {
            Some(t) => (start_z + t - self.lowest_z).max(0.0),
            None => f64::INFINITY,
        }
    }

    /// The relief sampled at every cell centre of `grid`, row-major (`ny` rows of `nx`).
    ///
    /// Only the centres inside the [`Relief::footprint`] box (grown by 1 nm, far beyond the
    /// rounding of either computation) are traced; every line outside it misses the solid,
    /// so the result is the same as tracing them all.
    pub fn sample(&self, grid: &Grid) -> Vec<f64> {
        const MARGIN: f64 = 1e-9;
        let [x_min, x_max, y_min, y_max] = self.footprint();
        let mut out = vec![f64::INFINITY; grid.nx * grid.ny];
        let xs: Vec<f64> = (0..grid.nx).map(|i| grid.x(i)).collect();
        // The columns inside the box: a contiguous run, the centres being in order.
        let inside = |x: f64| x >= x_min - MARGIN && x <= x_max + MARGIN;
        let Some(i0) = xs.iter().position(|&x| inside(x)) else {
            return out;
        };
        let i1 = xs.iter().rposition(|&x| inside(x)).map_or(i0, |i| i + 1);
        for (j, row) in out.chunks_exact_mut(grid.nx).enumerate() {
            let y = grid.y(j);
            if y >= y_min - MARGIN && y <= y_max + MARGIN {
                self.at_row(&xs[i0..i1], y, &mut row[i0..i1]);
            }
        }
        out
    }

    /// The box `[x_min, x_max, y_min, y_max]` (pad frame, m) that holds the indentor's
    /// shadow on the pad along the pad normal, from the solid's support points along pad
    /// +-x and +-y: exact for the convex solids (and the ring, whose hull is its outer
    /// cylinder), so a line outside the box misses the solid.
    pub fn footprint(&self) -> [f64; 4] {
        let pose = &self.contact.pose;
        let along =
            |d: Vector3<f64>| pose * self.contact.shape.support_point(&(self.inv.rotation * d));
        [
            along(-Vector3::x()).x,
            along(Vector3::x()).x,
            along(-Vector3::y()).y,
            along(Vector3::y()).y,
        ]
    }
}

/// A regular grid of square-or-rectangular cells centred on the pad origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    /// Cells along x.
    pub nx: usize,
    /// Cells along y.
    pub ny: usize,
    /// Cell width along x (m).
    pub dx: f64,
    /// Cell height along y (m).
    pub dy: f64,
}

impl Grid {
    /// A grid of `nx` x `ny` cells covering `width` x `height` (m), centred on the origin.
    pub fn covering(width: f64, height: f64, nx: usize, ny: usize) -> Self {
        Self {
            nx,
            ny,
            dx: width / nx as f64,
            dy: height / ny as f64,
        }
    }

    /// Centre x of column `i` (m).
    pub fn x(&self, i: usize) -> f64 {
        (i as f64 + 0.5) * self.dx - 0.5 * self.nx as f64 * self.dx
    }

    /// Centre y of row `j` (m).
    pub fn y(&self, j: usize) -> f64 {
        (j as f64 + 0.5) * self.dy - 0.5 * self.ny as f64 * self.dy
    }

    /// Area of one cell (m^2).
    pub fn cell_area(&self) -> f64 {
        self.dx * self.dy
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.nx * self.ny
    }

    /// Whether the grid has no cells.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn sphere_relief_is_its_cap() {
        let c = Contact::pressed(
            Shape::Sphere { radius: 0.005 },
            UnitQuaternion::identity(),
            [0.001, 0.0],
            1.0,
        );
        let r = c.relief();
        assert!(r.at(0.001, 0.0).abs() < 1e-12);
        let expect = 0.005 - (0.005f64.powi(2) - 0.003f64.powi(2)).sqrt();
        assert!((r.at(0.004, 0.0) - expect).abs() < 1e-12);
        assert!(r.at(0.007, 0.0).is_infinite());
    }

    #[test]
    fn a_cylinder_on_its_side_has_a_line_of_lowest_points() {
        // Body z (the axis) turned onto pad x.
        let rot = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), FRAC_PI_2);
        let c = Contact::pressed(
            Shape::Cylinder {
                radius: 0.004,
                half_length: 0.015,
            },
            rot,
            [0.0, 0.0],
            1.0,
        );
        let r = c.relief();
        for x in [-0.01, 0.0, 0.012] {
            assert!(r.at(x, 0.0).abs() < 1e-9, "x = {x}: {}", r.at(x, 0.0));
        }
        assert!(r.at(0.0, 0.002) > 0.0);
        assert!(r.at(0.02, 0.0).is_infinite());
    }

    #[test]
    fn grid_centres_are_symmetric() {
        let g = Grid::covering(0.024, 0.032, 12, 16);
        assert!((g.x(0) + g.x(11)).abs() < 1e-15);
        assert!((g.y(0) + 0.015).abs() < 1e-15);
        assert!((g.cell_area() - 4e-6).abs() < 1e-18);
    }
}
