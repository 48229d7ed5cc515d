//! [`Relief::at_row`]: the relief along a row of points at once, the same values as
//! [`Relief::at`] point by point, to the bit, for a fraction of the time.
//!
//! `Relief::at` rotates each point into the body frame (nalgebra's quaternion rotation) and
//! intersects the line along the pad normal with the solid ([`Shape::first_entry`]). Along a
//! row the shape and the line's direction are the same for every point, so here the shape is
//! matched once, the direction's branches are taken once, and the loop over the points is
//! written branch-free, with nalgebra's and `first_entry`'s operations in their order, so that
//! the compiler vectorizes it (compiled for AVX2 too, as the camera is). Shapes without such a
//! loop (the ring and the prism) are traced point by point.

use nalgebra::Vector3;

use crate::contact::Relief;
use crate::geometry::Shape;

/// An interval along the line, `[enter, exit]` (`first_entry`'s).
type Interval = (f64, f64);

/// `Shape::first_entry`'s slab interval, with its test of the (uniform) direction done by
/// the caller: `None` for a direction along the slab.
#[inline(always)]
fn slab(o: f64, d: f64, h: f64) -> Interval {
    let t0 = (-h - o) / d;
    let t1 = (h - o) / d;
    (t0.min(t1), t0.max(t1))
}

/// The slab interval when the direction runs along the slab (`|d| < 1e-15`).
#[inline(always)]
fn slab_parallel(o: f64, h: f64) -> Interval {
    if o.abs() <= h {
        (f64::NEG_INFINITY, f64::INFINITY)
    } else {
        (f64::INFINITY, f64::NEG_INFINITY)
    }
}

#[inline(always)]
fn intersect(a: Interval, b: Interval) -> Interval {
    (a.0.max(b.0), a.1.min(b.1))
}

/// `Shape::first_entry`'s quadric interval for `a >= 1e-18` (tested by the caller).
#[inline(always)]
fn quadric(a: f64, b: f64, c: f64) -> Interval {
    let disc = b * b - a * c;
    let s = disc.sqrt();
    let iv = ((-b - s) / a, (-b + s) / a);
    if disc < 0.0 {
        (f64::INFINITY, f64::NEG_INFINITY)
    } else {
        iv
    }
}

/// The quadric interval for `a < 1e-18`.
#[inline(always)]
fn quadric_flat(c: f64) -> Interval {
    if c <= 0.0 {
        (f64::NEG_INFINITY, f64::INFINITY)
    } else {
        (f64::INFINITY, f64::NEG_INFINITY)
    }
}

/// nalgebra's `a.dot(b)` of 3-vectors.
#[inline(always)]
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl Relief<'_> {
    /// `out[i] = self.at(xs[i], y)` for every `i` (to the bit).
    pub fn at_row(&self, xs: &[f64], y: f64, out: &mut [f64]) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, checked just above.
            return unsafe { self.at_row_avx2(xs, y, out) };
        }
        self.at_row_generic(xs, y, out)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn at_row_avx2(&self, xs: &[f64], y: f64, out: &mut [f64]) {
        self.at_row_generic(xs, y, out)
    }

    #[inline(always)]
    fn at_row_generic(&self, xs: &[f64], y: f64, out: &mut [f64]) {
        let d = self.dir;
        let dv = [d.x, d.y, d.z];
        match &self.contact.shape {
            Shape::Sphere { radius } => {
                let a = d.dot(&d);
                if a < 1e-18 {
                    self.trace(xs, y, out, |o| quadric_flat(dot(o, o) - radius * radius));
                } else {
                    self.trace(xs, y, out, |o| {
                        quadric(a, dot(o, dv), dot(o, o) - radius * radius)
                    });
                }
            }
            Shape::Ellipsoid { semi_axes: s } => {
                let ds = d.component_div(&Vector3::from(*s));
                let dsv = [ds.x, ds.y, ds.z];
                let a = ds.dot(&ds);
                let scaled = |o: [f64; 3]| [o[0] / s[0], o[1] / s[1], o[2] / s[2]];
                if a < 1e-18 {
                    self.trace(xs, y, out, |o| {
                        let os = scaled(o);
                        quadric_flat(dot(os, os) - 1.0)
                    });
                } else {
                    self.trace(xs, y, out, |o| {
                        let os = scaled(o);
                        quadric(a, dot(os, dsv), dot(os, os) - 1.0)
                    });
                }
            }
            Shape::Cylinder {
                radius,
                half_length,
            } => {
                let a = d.x * d.x + d.y * d.y;
                let column = |o: [f64; 3]| {
                    let b = o[0] * d.x + o[1] * d.y;
                    let c = o[0] * o[0] + o[1] * o[1] - radius * radius;
                    if a < 1e-18 {
                        quadric_flat(c)
                    } else {
                        quadric(a, b, c)
                    }
                };
                if d.z.abs() < 1e-15 {
                    self.trace(xs, y, out, |o| {
                        intersect(column(o), slab_parallel(o[2], *half_length))
                    });
                } else {
                    self.trace(xs, y, out, |o| {
                        intersect(column(o), slab(o[2], d.z, *half_length))
                    });
                }
            }
            Shape::Cuboid { half_extents: h } => {
                let par = dv.map(|v| v.abs() < 1e-15);
                let side = |o: [f64; 3], k: usize| {
                    if par[k] {
                        slab_parallel(o[k], h[k])
                    } else {
                        slab(o[k], dv[k], h[k])
                    }
                };
                self.trace(xs, y, out, |o| {
                    intersect(intersect(side(o, 0), side(o, 1)), side(o, 2))
                });
            }
            Shape::Ring { .. } | Shape::Prism { .. } => {
                for (o, &x) in out.iter_mut().zip(xs) {
                    *o = self.at(x, y);
                }
            }
        }
    }

    /// `out[i]`: the relief at `(xs[i], y)` from the interval `inside(o)` of the line from
    /// the body-frame point `o` along the pad normal inside the solid (as `Relief::at` and
    /// `Shape::first_entry` finish it).
    #[inline(always)]
    fn trace(&self, xs: &[f64], y: f64, out: &mut [f64], inside: impl Fn([f64; 3]) -> Interval) {
        let start_z = self.lowest_z - 1.0;
        // nalgebra's isometry of a point: the unit quaternion's rotation
        // `t = 2 (v x p)`, `p + w t + v x t` (summed as `(w t + v x t) + p`), then the
        // translation.
        let q = self.inv.rotation.as_ref();
        let (v, w) = ([q.i, q.j, q.k], q.w);
        let tr = self.inv.translation.vector;
        let cross = |a: [f64; 3], b: [f64; 3]| {
            [
                a[1] * b[2] - a[2] * b[1],
                a[2] * b[0] - a[0] * b[2],
                a[0] * b[1] - a[1] * b[0],
            ]
        };
        for (out, &x) in out.iter_mut().zip(xs) {
            let p = [x, y, start_z];
            let t = cross(v, p).map(|c| c * 2.0);
            let c = cross(v, t);
            let o = [
                t[0] * w + c[0] + p[0] + tr.x,
                t[1] * w + c[1] + p[1] + tr.y,
                t[2] * w + c[2] + p[2] + tr.z,
            ];
            let iv = inside(o);
            *out = if iv.0 <= iv.1 && iv.0.is_finite() {
                (start_z + iv.0 - self.lowest_z).max(0.0)
            } else {
                f64::INFINITY
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::UnitQuaternion;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use crate::contact::Contact;
    use crate::geometry::Shape;

    #[test]
    fn rows_are_the_points_to_the_bit() {
        let mut g = ChaCha8Rng::seed_from_u64(9);
        let shapes = [
            Shape::Sphere { radius: 0.004 },
            Shape::Ellipsoid {
                semi_axes: [0.006, 0.003, 0.004],
            },
            Shape::Cylinder {
                radius: 0.004,
                half_length: 0.015,
            },
            Shape::Cuboid {
                half_extents: [0.006, 0.004, 0.01],
            },
            Shape::Ring {
                outer_radius: 0.006,
                inner_radius: 0.004,
                half_length: 0.01,
            },
            Shape::Prism {
                vertices: vec![[-0.004, -0.003], [0.005, -0.002], [0.0, 0.005]],
                half_length: 0.008,
            },
        ];
        let side = UnitQuaternion::from_axis_angle(
            &nalgebra::Vector3::y_axis(),
            std::f64::consts::FRAC_PI_2,
        );
        let xs: Vec<f64> = (0..224)
            .map(|i| (i as f64 + 0.5) * 24e-3 / 224.0 - 12e-3)
            .collect();
        let mut row = vec![0.0; xs.len()];
        for shape in &shapes {
            for k in 0..12 {
                // Upright, on the side (directions along the body axes), and tilted.
                let q = match k % 3 {
                    0 => UnitQuaternion::identity(),
                    1 => side,
                    _ => UnitQuaternion::from_euler_angles(
                        g.random_range(-0.4..0.4),
                        g.random_range(-0.4..0.4),
                        g.random_range(-3.0..3.0),
                    ),
                };
                let centre = [g.random_range(-0.01..0.01), g.random_range(-0.01..0.01)];
                let c = Contact::pressed(shape.clone(), q, centre, 1.0);
                let r = c.relief();
                for j in 0..224 {
                    let y = xs[j];
                    r.at_row(&xs, y, &mut row);
                    for (&x, &v) in xs.iter().zip(&row) {
                        let want = r.at(x, y);
                        assert_eq!(v.to_bits(), want.to_bits(), "{shape:?} {k} at ({x}, {y})");
                    }
                }
            }
        }
    }
}
