//! Analytic indentor solids and the one query the sensor models need of them: where a line
//! along the pad normal first enters the solid.
//!
//! Every solid is convex, or a convex solid minus a convex hole (the ring), so the part of a
//! line inside it is one interval (or an interval minus an interval). The query is closed
//! form for every shape: a few hundred nanoseconds per line, which keeps a 224x224 depth map
//! in the tens of microseconds (generic GJK ray casts cost 16-68 ms per frame; see
//! docs/crate-notes.md, rapier).

use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

/// A rigid indentor solid in its own body frame, dimensions in metres.
///
/// The body frame's origin is the solid's centre; axial shapes (cylinder, ring, prism) have
/// their axis along the body z axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Shape {
    /// A ball of `radius` (m).
    Sphere {
        /// Radius (m).
        radius: f64,
    },
    /// An ellipsoid with semi-axes along body x, y, z (m).
    Ellipsoid {
        /// Semi-axes (m).
        semi_axes: [f64; 3],
    },
    /// A solid cylinder along body z.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Half the length along z (m).
        half_length: f64,
    },
    /// A thick-walled tube along body z: its end face is an annulus, whose contact is the
    /// circumference of a circle.
    Ring {
        /// Outer radius (m).
        outer_radius: f64,
        /// Inner (bore) radius (m), smaller than `outer_radius`.
        inner_radius: f64,
        /// Half the length along z (m).
        half_length: f64,
    },
    /// A box with half-extents along body x, y, z (m).
    Cuboid {
        /// Half-extents (m).
        half_extents: [f64; 3],
    },
    /// A convex polygon in the body xy plane (counter-clockwise, m) extruded along body z.
    Prism {
        /// Polygon vertices, counter-clockwise (m).
        vertices: Vec<[f64; 2]>,
        /// Half the extrusion length along z (m).
        half_length: f64,
    },
}

/// A closed parameter interval `[enter, exit]` along a line.
type Interval = (f64, f64);

const EMPTY: Interval = (f64::INFINITY, f64::NEG_INFINITY);
const ALL: Interval = (f64::NEG_INFINITY, f64::INFINITY);

fn intersect(a: Interval, b: Interval) -> Interval {
    (a.0.max(b.0), a.1.min(b.1))
}

/// Interval of `o + t d` inside the slab `|x_axis| <= h` for one coordinate.
fn slab(o: f64, d: f64, h: f64) -> Interval {
    if d.abs() < 1e-15 {
        if o.abs() <= h { ALL } else { EMPTY }
    } else {
        let t0 = (-h - o) / d;
        let t1 = (h - o) / d;
        (t0.min(t1), t0.max(t1))
    }
}

/// Interval of `o + t d` inside the quadric `a t^2 + 2 b t + c <= 0` with `a >= 0`.
fn quadric(a: f64, b: f64, c: f64) -> Interval {
    if a < 1e-18 {
        // The line runs parallel to the quadric's free direction: inside everywhere or nowhere.
        return if c <= 0.0 { ALL } else { EMPTY };
    }
    let disc = b * b - a * c;
    if disc < 0.0 {
        return EMPTY;
    }
    let s = disc.sqrt();
    ((-b - s) / a, (-b + s) / a)
}

/// Interval inside the infinite circular cylinder of radius `r` about body z.
fn round_column(o: &Vector3<f64>, d: &Vector3<f64>, r: f64) -> Interval {
    let a = d.x * d.x + d.y * d.y;
    let b = o.x * d.x + o.y * d.y;
    let c = o.x * o.x + o.y * o.y - r * r;
    quadric(a, b, c)
}

impl Shape {
    /// Checks that every dimension is positive and finite and the polygon is convex;
    /// returns a description of the first violation.
    pub fn check(&self) -> Result<(), String> {
        let pos = |name: &str, v: f64| -> Result<(), String> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(format!(
                    "{name} must be a positive length in metres, got {v}"
                ))
            }
        };
        match self {
            Shape::Sphere { radius } => pos("radius", *radius),
            Shape::Ellipsoid { semi_axes } => {
                semi_axes.iter().try_for_each(|&v| pos("semi_axes", v))
            }
            Shape::Cylinder {
                radius,
                half_length,
            } => {
                pos("radius", *radius)?;
                pos("half_length", *half_length)
            }
            Shape::Ring {
                outer_radius,
                inner_radius,
                half_length,
            } => {
                pos("outer_radius", *outer_radius)?;
                pos("inner_radius", *inner_radius)?;
                pos("half_length", *half_length)?;
                if inner_radius >= outer_radius {
                    return Err(format!(
                        "inner_radius ({inner_radius}) must be smaller than outer_radius ({outer_radius})"
                    ));
                }
                Ok(())
            }
            Shape::Cuboid { half_extents } => half_extents
                .iter()
                .try_for_each(|&v| pos("half_extents", v)),
            Shape::Prism {
                vertices,
                half_length,
            } => {
                pos("half_length", *half_length)?;
                if vertices.len() < 3 {
                    return Err(format!(
                        "a prism needs at least 3 vertices, got {}",
                        vertices.len()
                    ));
                }
                let n = vertices.len();
                for i in 0..n {
                    let [ax, ay] = vertices[i];
                    let [bx, by] = vertices[(i + 1) % n];
                    let [cx, cy] = vertices[(i + 2) % n];
                    let cross = (bx - ax) * (cy - by) - (by - ay) * (cx - bx);
                    if cross <= 0.0 || cross.is_nan() {
                        return Err(
                            "prism vertices must form a convex polygon, counter-clockwise".into(),
                        );
                    }
                }
                Ok(())
            }
        }
    }

    /// The parameter interval where the line `o + t d` (body frame) lies inside the solid,
    /// as the first entry; `None` when the line misses it.
    ///
    /// `d` need not be normalized; `t` is in units of `|d|`.
    pub fn first_entry(&self, o: &Vector3<f64>, d: &Vector3<f64>) -> Option<f64> {
        let iv = match self {
            Shape::Sphere { radius } => quadric(d.dot(d), o.dot(d), o.dot(o) - radius * radius),
            Shape::Ellipsoid { semi_axes } => {
                let s = Vector3::from(*semi_axes);
                let os = o.component_div(&s);
                let ds = d.component_div(&s);
                quadric(ds.dot(&ds), os.dot(&ds), os.dot(&os) - 1.0)
            }
            Shape::Cylinder {
                radius,
                half_length,
            } => intersect(round_column(o, d, *radius), slab(o.z, d.z, *half_length)),
            Shape::Ring {
                outer_radius,
                inner_radius,
                half_length,
            } => {
                let outer = intersect(
                    round_column(o, d, *outer_radius),
                    slab(o.z, d.z, *half_length),
                );
                if outer.0 > outer.1 {
                    return None;
                }
                let bore = round_column(o, d, *inner_radius);
                // Solid = outer minus the open bore: the entry is outer's entry unless that lies
                // inside the bore, in which case the line leaves the bore and enters the wall.
                if bore.0 < outer.0 && outer.0 < bore.1 {
                    if bore.1 < outer.1 {
                        (bore.1, outer.1)
                    } else {
                        EMPTY
                    }
                } else {
                    outer
                }
            }
            Shape::Cuboid { half_extents: h } => intersect(
                intersect(slab(o.x, d.x, h[0]), slab(o.y, d.y, h[1])),
                slab(o.z, d.z, h[2]),
            ),
            Shape::Prism {
                vertices,
                half_length,
            } => {
                let mut iv = slab(o.z, d.z, *half_length);
                let n = vertices.len();
                for i in 0..n {
                    let [ax, ay] = vertices[i];
                    let [bx, by] = vertices[(i + 1) % n];
                    // Outward normal of edge a->b of a counter-clockwise polygon.
                    let (nx, ny) = (by - ay, -(bx - ax));
                    // Inside when n . (p - a) <= 0.
                    let num = nx * (o.x - ax) + ny * (o.y - ay);
                    let den = nx * d.x + ny * d.y;
                    let half = if den.abs() < 1e-18 {
                        if num <= 0.0 { ALL } else { EMPTY }
                    } else if den > 0.0 {
                        (f64::NEG_INFINITY, -num / den)
                    } else {
                        (-num / den, f64::INFINITY)
                    };
                    iv = intersect(iv, half);
                    if iv.0 > iv.1 {
                        return None;
                    }
                }
                iv
            }
        };
        (iv.0 <= iv.1 && iv.0.is_finite()).then_some(iv.0)
    }

    /// The point of the solid furthest along `dir` (body frame, need not be unit).
    pub fn support_point(&self, dir: &Vector3<f64>) -> Point3<f64> {
        let unit = |v: Vector3<f64>| {
            let n = v.norm();
            if n > 0.0 { v / n } else { Vector3::zeros() }
        };
        match self {
            Shape::Sphere { radius } => Point3::from(unit(*dir) * *radius),
            Shape::Ellipsoid { semi_axes } => {
                // Support of the ellipsoid x = S u, |u| = 1: u along S d.
                let s = Vector3::from(*semi_axes);
                let u = unit(dir.component_mul(&s));
                Point3::from(u.component_mul(&s))
            }
            Shape::Cylinder {
                radius,
                half_length,
            }
            | Shape::Ring {
                outer_radius: radius,
                half_length,
                ..
            } => {
                let radial = unit(Vector3::new(dir.x, dir.y, 0.0)) * *radius;
                Point3::new(radial.x, radial.y, half_length.copysign(dir.z))
            }
            Shape::Cuboid { half_extents: h } => Point3::new(
                h[0].copysign(dir.x),
                h[1].copysign(dir.y),
                h[2].copysign(dir.z),
            ),
            Shape::Prism {
                vertices,
                half_length,
            } => {
                let best = vertices
                    .iter()
                    .max_by(|a, b| {
                        (a[0] * dir.x + a[1] * dir.y).total_cmp(&(b[0] * dir.x + b[1] * dir.y))
                    })
                    .expect("a checked prism has vertices");
                Point3::new(best[0], best[1], half_length.copysign(dir.z))
            }
        }
    }

    /// Radius of the smallest ball about the body origin that holds the solid (m).
    pub fn bounding_radius(&self) -> f64 {
        match self {
            Shape::Sphere { radius } => *radius,
            Shape::Ellipsoid { semi_axes } => semi_axes.iter().cloned().fold(0.0, f64::max),
            Shape::Cylinder {
                radius,
                half_length,
            }
            | Shape::Ring {
                outer_radius: radius,
                half_length,
                ..
            } => radius.hypot(*half_length),
            Shape::Cuboid { half_extents: h } => Vector3::from(*h).norm(),
            Shape::Prism {
                vertices,
                half_length,
            } => vertices
                .iter()
                .map(|v| v[0].hypot(v[1]).hypot(*half_length))
                .fold(0.0, f64::max),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn down_line(x: f64, y: f64) -> (Vector3<f64>, Vector3<f64>) {
        (Vector3::new(x, y, -1.0), Vector3::new(0.0, 0.0, 1.0))
    }

    #[test]
    fn sphere_entry_is_the_lower_cap() {
        let s = Shape::Sphere { radius: 0.01 };
        let (o, d) = down_line(0.006, 0.0);
        let t = s.first_entry(&o, &d).unwrap();
        assert!((o.z + t - (-0.008)).abs() < 1e-12);
        assert!(s.first_entry(&Vector3::new(0.02, 0.0, -1.0), &d).is_none());
    }

    #[test]
    fn ring_line_through_the_bore_enters_nothing_and_the_wall_enters_the_face() {
        let r = Shape::Ring {
            outer_radius: 0.007,
            inner_radius: 0.005,
            half_length: 0.01,
        };
        let d = Vector3::new(0.0, 0.0, 1.0);
        assert!(r.first_entry(&Vector3::new(0.0, 0.0, -1.0), &d).is_none());
        let t = r.first_entry(&Vector3::new(0.006, 0.0, -1.0), &d).unwrap();
        assert!((-1.0 + t + 0.01).abs() < 1e-12);
        // A tilted line through the bore meets the inner wall.
        let tilted = Vector3::new(1.0, 0.0, 1.0);
        let t = r
            .first_entry(&Vector3::new(-0.001 - 0.02, 0.0, -0.01 - 0.02), &tilted)
            .unwrap();
        let x = -0.021 + t;
        assert!((x - 0.005).abs() < 1e-9, "entered the bore wall at x = {x}");
    }

    #[test]
    fn prism_and_cuboid_agree_on_a_square() {
        let h = 0.004;
        let sq = Shape::Prism {
            vertices: vec![[-h, -h], [h, -h], [h, h], [-h, h]],
            half_length: 0.01,
        };
        let bx = Shape::Cuboid {
            half_extents: [h, h, 0.01],
        };
        let d = Vector3::new(0.3, -0.2, 1.0);
        for &(x, y) in &[(0.0, 0.0), (0.003, -0.0039), (0.0045, 0.0), (-0.01, 0.002)] {
            let o = Vector3::new(x, y, -0.05);
            let (a, b) = (sq.first_entry(&o, &d), bx.first_entry(&o, &d));
            match (a, b) {
                (Some(a), Some(b)) => assert!((a - b).abs() < 1e-12),
                (None, None) => {}
                _ => panic!("prism {a:?} and cuboid {b:?} disagree at ({x}, {y})"),
            }
        }
    }

    #[test]
    fn support_points_are_on_the_surface_and_extreme() {
        let shapes = [
            Shape::Sphere { radius: 0.004 },
            Shape::Ellipsoid {
                semi_axes: [0.01, 0.006, 0.005],
            },
            Shape::Cylinder {
                radius: 0.004,
                half_length: 0.015,
            },
            Shape::Cuboid {
                half_extents: [0.01, 0.003, 0.002],
            },
        ];
        let dir = Vector3::new(0.2, -0.5, -1.0).normalize();
        let side = dir.cross(&Vector3::x()).normalize();
        for s in &shapes {
            let p = s.support_point(&dir);
            // Coming back along -dir from outside, the first point of the solid met is the
            // support point, since it is the solid's furthest point along dir.
            let t = s.first_entry(&(p.coords + dir * 10.0), &(-dir)).unwrap();
            assert!((t - 10.0).abs() < 1e-9, "{s:?}: entry {t}");
            // Nothing of the solid lies beyond the support plane.
            let beyond = p.coords + dir * 1e-6 - side * 10.0;
            assert!(
                s.first_entry(&beyond, &side).is_none(),
                "{s:?} reaches past its support"
            );
        }
    }

    #[test]
    fn check_rejects_bad_dimensions() {
        assert!(Shape::Sphere { radius: -1.0 }.check().is_err());
        assert!(
            Shape::Ring {
                outer_radius: 0.003,
                inner_radius: 0.004,
                half_length: 0.01
            }
            .check()
            .is_err()
        );
        let cw = Shape::Prism {
            vertices: vec![[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]],
            half_length: 1.0,
        };
        assert!(cw.check().is_err());
    }
}
