//! [`Imprint`]: what a scripted expert reads from one pad's touch, the same whatever sensor
//! the pad carries.
//!
//! One physical episode is observed by all three sensor models at once, so the expert's
//! decisions cannot depend on which sensor is mounted. It reads instead what every one of
//! them resolves: where the object presses into the pad and how hard. The imprint is the set
//! of points of a 0.5 mm grid over the pad's 26 x 32 mm surface where the object's box comes
//! within [`IMPRINT_DEPTH`] of the surface (the region a gel, a magnet array or a taxel grid
//! sees pressed), its centroid and the orientation of its principal axis (second moments), and
//! the pad's normal and tangential force.

use sensor_models::{Contact, Shape};

/// Half the pad's sensing surface along pad x and y (m): 26 x 32 mm.
pub const PAD_HALF: [f64; 2] = [0.013, 0.016];

/// How close to the pad surface a point of the object must come to count as imprinted (m).
pub const IMPRINT_DEPTH: f64 = 0.5e-3;

/// Grid step of the imprint (m).
pub const STEP: f64 = 0.5e-3;

/// One pad's touch as the expert reads it, in the pad frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Imprint {
    /// Normal force (N).
    pub normal_force: f64,
    /// Tangential force along pad x and y (N): the force the object exerts along the surface.
    pub tangential_force: [f64; 2],
    /// Imprinted area (m^2): 0 without touch.
    pub area: f64,
    /// Centroid of the imprint (m, pad frame); `None` without touch.
    pub centroid: Option<[f64; 2]>,
    /// Orientation of the imprint's long axis from pad x (rad, in (-pi/2, pi/2]); `None`
    /// without touch or for a round imprint.
    pub angle: Option<f64>,
    /// The imprint's bounds along pad x and y, `[x_min, x_max, y_min, y_max]` (m, centres of
    /// the outermost grid cells); `None` without touch.
    pub bounds: Option<[f64; 4]>,
}

impl Imprint {
    /// Reads `contact` (a box or any shape whose extent the contact's pose locates).
    pub fn of(contact: &Contact) -> Self {
        let none = Self {
            normal_force: 0.0,
            tangential_force: [0.0; 2],
            area: 0.0,
            centroid: None,
            angle: None,
            bounds: None,
        };
        if contact.normal_force <= 0.0 {
            return none;
        }
        let mask = Mask::of(contact);
        let (mut n, mut sx, mut sy, mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        let mut b = [
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        for i in 0..mask.nx {
            for j in 0..mask.ny {
                if mask.at(i, j) {
                    let [x, y] = Mask::centre(i, j);
                    n += 1.0;
                    sx += x;
                    sy += y;
                    sxx += x * x;
                    syy += y * y;
                    sxy += x * y;
                    b = [b[0].min(x), b[1].max(x), b[2].min(y), b[3].max(y)];
                }
            }
        }
        if n == 0.0 {
            return Self {
                normal_force: contact.normal_force,
                tangential_force: contact.tangential_force,
                ..none
            };
        }
        let (cx, cy) = (sx / n, sy / n);
        let (vxx, vyy, vxy) = (sxx / n - cx * cx, syy / n - cy * cy, sxy / n - cx * cy);
        // The principal axis of the second moments; undefined when they are isotropic.
        let aniso = ((vxx - vyy).powi(2) + 4.0 * vxy * vxy).sqrt();
        let angle = (aniso > 0.05 * (vxx + vyy)).then(|| fold(0.5 * (2.0 * vxy).atan2(vxx - vyy)));
        Self {
            normal_force: contact.normal_force,
            tangential_force: contact.tangential_force,
            area: n * STEP * STEP,
            centroid: Some([cx, cy]),
            angle,
            bounds: Some(b),
        }
    }
}

/// The orientation of the imprint's edges (rad, from pad x, in (-pi/2, pi/2]): from the
/// structure tensor of the imprint's mask (the summed outer products of its Sobel
/// gradients) over the grid's interior, so the pad's own border, where the imprint is
/// clipped, contributes no edge. It is what an edge detector on a tactile image gives for an
/// object that crosses the pad (a bar held near its end, whose long edges run across it),
/// unbiased by the pad's rectangle where the principal axis of a clipped strip is not.
/// With `near = Some((angle, window))` only edges within `window` of `angle` count: an
/// edge tracked from one frame to the next. `None` without touch or without edges.
pub fn edge_angle(contact: &Contact, near: Option<(f64, f64)>) -> Option<f64> {
    if contact.normal_force <= 0.0 {
        return None;
    }
    let mask = Mask::of(contact);
    let m = |i: usize, j: usize| f64::from(u8::from(mask.at(i, j)));
    let (nx, ny) = (mask.nx, mask.ny);
    let (mut jxx, mut jyy, mut jxy) = (0.0, 0.0, 0.0);
    for i in 1..nx - 1 {
        for j in 1..ny - 1 {
            // Sobel: central differences smoothed across, which keeps a staircase edge's
            // gradient close to the true normal.
            let gx = (m(i + 1, j - 1) + 2.0 * m(i + 1, j) + m(i + 1, j + 1))
                - (m(i - 1, j - 1) + 2.0 * m(i - 1, j) + m(i - 1, j + 1));
            let gy = (m(i - 1, j + 1) + 2.0 * m(i, j + 1) + m(i + 1, j + 1))
                - (m(i - 1, j - 1) + 2.0 * m(i, j - 1) + m(i + 1, j - 1));
            if gx == 0.0 && gy == 0.0 {
                continue;
            }
            // Only edges within `window` of `near` (an object's end, at right angles to its
            // long edges, is left out while the edge is tracked).
            let edge = gy.atan2(gx) + std::f64::consts::FRAC_PI_2;
            if let Some((near, window)) = near
                && fold(edge - near).abs() > window
            {
                continue;
            }
            jxx += gx * gx;
            jyy += gy * gy;
            jxy += gx * gy;
        }
    }
    if jxx + jyy < 64.0 {
        return None;
    }
    // The dominant gradient is normal to the edges.
    let normal = 0.5 * (2.0 * jxy).atan2(jxx - jyy);
    Some(fold(normal + std::f64::consts::FRAC_PI_2))
}

/// Which cells of the pad's grid the object imprints: cell `(i, j)` (column along pad x,
/// row along pad y) where the object's shape comes within [`IMPRINT_DEPTH`] of the surface.
struct Mask {
    nx: usize,
    ny: usize,
    cells: Vec<bool>,
}

impl Mask {
    fn of(contact: &Contact) -> Self {
        let inv = contact.pose.inverse();
        let nx = (2.0 * PAD_HALF[0] / STEP).round() as usize;
        let ny = (2.0 * PAD_HALF[1] / STEP).round() as usize;
        let cells = (0..nx * ny)
            .map(|k| {
                let [x, y] = Self::centre(k / ny, k % ny);
                let p = inv * nalgebra::Point3::new(x, y, IMPRINT_DEPTH);
                inside(&contact.shape, &p.coords)
            })
            .collect();
        Self { nx, ny, cells }
    }

    /// The centre of cell `(i, j)` (m, pad frame).
    fn centre(i: usize, j: usize) -> [f64; 2] {
        [
            -PAD_HALF[0] + (i as f64 + 0.5) * STEP,
            -PAD_HALF[1] + (j as f64 + 0.5) * STEP,
        ]
    }

    fn at(&self, i: usize, j: usize) -> bool {
        self.cells[i * self.ny + j]
    }
}

/// An orientation (rad) folded into (-pi/2, pi/2].
fn fold(a: f64) -> f64 {
    let pi = std::f64::consts::PI;
    let r = a.rem_euclid(pi);
    if r > 0.5 * pi { r - pi } else { r }
}

/// Whether the body-frame point `p` lies inside `shape`.
fn inside(shape: &Shape, p: &nalgebra::Vector3<f64>) -> bool {
    match shape {
        Shape::Cuboid { half_extents: h } => {
            p.x.abs() <= h[0] && p.y.abs() <= h[1] && p.z.abs() <= h[2]
        }
        Shape::Sphere { radius } => p.norm() <= *radius,
        Shape::Ellipsoid { semi_axes: a } => {
            (p.x / a[0]).powi(2) + (p.y / a[1]).powi(2) + (p.z / a[2]).powi(2) <= 1.0
        }
        Shape::Cylinder {
            radius,
            half_length,
        } => p.x.hypot(p.y) <= *radius && p.z.abs() <= *half_length,
        Shape::Ring {
            outer_radius,
            inner_radius,
            half_length,
        } => {
            let r = p.x.hypot(p.y);
            r <= *outer_radius && r >= *inner_radius && p.z.abs() <= *half_length
        }
        Shape::Prism {
            vertices,
            half_length,
        } => {
            p.z.abs() <= *half_length
                && vertices
                    .iter()
                    .zip(vertices.iter().cycle().skip(1))
                    .all(|(a, b)| {
                        (b[0] - a[0]) * (p.y - a[1]) - (b[1] - a[1]) * (p.x - a[0]) >= 0.0
                    })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Isometry3, UnitQuaternion, Vector3};

    fn bar_contact(x: f64, angle: f64) -> Contact {
        // A 60 x 10 x 10 mm bar pressed flat on the pad, its centre at pad x = `x`, its long
        // axis turned by `angle` about the pad normal.
        Contact {
            shape: Shape::Cuboid {
                half_extents: [0.03, 0.005, 0.005],
            },
            pose: Isometry3::from_parts(
                Vector3::new(x, 0.0, 0.005 - 0.1e-3).into(),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), angle),
            ),
            normal_force: 5.0,
            tangential_force: [0.0; 2],
            slip: [0.0; 2],
            sliding: false,
            torque: 0.0,
            friction: 0.8,
        }
    }

    #[test]
    fn a_bar_s_imprint_gives_its_angle_and_a_small_cube_s_its_centre() {
        for deg in [-60.0f64, -20.0, 0.0, 35.0, 80.0] {
            let im = Imprint::of(&bar_contact(0.0, deg.to_radians()));
            let a = im.angle.expect("a bar's imprint is elongated").to_degrees();
            // The pad's rectangle clips the strip, which pulls the axis a few degrees
            // toward the rectangle's diagonal.
            assert!((a - deg).abs() < 5.0, "{deg} deg read as {a}");
        }
        // A 16 mm cube off centre by 4 mm along pad x: its whole face is on the pad.
        let mut c = bar_contact(0.004, 0.0);
        c.shape = Shape::Cuboid {
            half_extents: [0.008, 0.008, 0.008],
        };
        c.pose.translation.z = 0.008 - 0.1e-3;
        let im = Imprint::of(&c);
        let [cx, cy] = im.centroid.unwrap();
        assert!(
            (cx - 0.004).abs() < 0.3e-3 && cy.abs() < 0.3e-3,
            "{cx} {cy}"
        );
        assert!((im.area - 0.016 * 0.016).abs() < 0.2 * 0.016 * 0.016);
        // The edge of a bar crossing the pad gives its angle without the clipping's bias.
        for deg in [-60.0f64, -30.0, 0.0, 20.0, 45.0, 70.0] {
            let mut c = bar_contact(0.0, deg.to_radians());
            c.pose.translation.y = 0.008;
            let a = edge_angle(&c, None)
                .expect("the bar's edge crosses the pad")
                .to_degrees();
            assert!((a - deg).abs() < 2.0, "{deg} deg read as {a} from the edge");
        }
        // No force, no imprint.
        c.normal_force = 0.0;
        assert_eq!(Imprint::of(&c).centroid, None);
    }
}
