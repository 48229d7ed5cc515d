//! [`IndentorCatalogue`]: the paper's ten indentors, read from `assets/indentors.toml`, and the
//! rapier collider of each shape.
//!
//! Colliders (parry primitives, the full solid): sphere -> ball; cylinder -> cylinder; cuboid ->
//! cuboid; prism -> convex hull of its extruded polygon; ellipsoid -> convex hull of
//! [`ELLIPSOID_MERIDIANS`] x [`ELLIPSOID_RINGS`] points sampled on its surface (poles and
//! equator included, so its extreme points along each semi-axis are exact); ring -> a solid
//! cylinder of the outer radius (a flat pad cannot tell the annular end face from a disc in
//! rigid contact; the sensors see the analytic ring through `Contact::shape`).

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use nalgebra::{UnitQuaternion, Vector3};
use rapier3d::prelude::{ColliderBuilder, Pose, Rotation, Vector};
use sensor_models::Shape;
use serde::{Deserialize, Serialize};

use crate::convert::rpy;
use crate::error::{Kind, SimError, one_line};

/// Meridians of the ellipsoid's sampled convex hull.
pub const ELLIPSOID_MERIDIANS: usize = 20;
/// Latitude bands of the ellipsoid's sampled convex hull (rings between the poles: one less).
pub const ELLIPSOID_RINGS: usize = 10;

/// The kind of touch an indentor makes on a flat pad, as the paper groups them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ContactClass {
    /// A single small contact (a small ball).
    Point,
    /// A line or curve of contact (cylinders, the ring's circle, the wedge).
    Edge,
    /// A patch (a large ball, the ellipsoid, the flat faces of the bars).
    Area,
}

/// One indentor: a rigid solid, how it sits between the pads, and its mass.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Indentor {
    /// Unique name (the paper's).
    pub name: String,
    /// Point, edge or area.
    pub contact_class: ContactClass,
    /// One line.
    pub description: String,
    /// Mass (kg).
    pub mass: f64,
    /// `[roll, pitch, yaw]` (rad), R = Rz(yaw) Ry(pitch) Rx(roll): the shape's body frame in the
    /// left pad's frame at zero randomized rotation.
    pub orientation_rpy: [f64; 3],
    /// The solid, in its body frame (m).
    pub shape: Shape,
}

impl Indentor {
    /// The body-to-left-pad rotation at zero randomized rotation.
    pub fn orientation(&self) -> UnitQuaternion<f64> {
        rpy(self.orientation_rpy)
    }

    /// How far the solid reaches from its body origin along the unit direction `dir`, when its
    /// body frame is turned by `rotation` (m).
    pub fn reach(&self, rotation: &UnitQuaternion<f64>, dir: &Vector3<f64>) -> f64 {
        let d = rotation.inverse() * dir;
        self.shape.support_point(&d).coords.dot(&d)
    }

    /// The rapier collider of the full solid, in the body frame; its mass comes from the body
    /// (density 0).
    pub(crate) fn collider(&self) -> Result<ColliderBuilder, SimError> {
        let f = |v: f64| v as f32;
        // parry's cylinder runs along y; the shapes' axial solids run along body z.
        let y_to_z = Pose::from_rotation(Rotation::from_rotation_x(std::f32::consts::FRAC_PI_2));
        let hull = |points: Vec<Vector>| {
            ColliderBuilder::convex_hull(&points).ok_or_else(|| {
                SimError::from(Kind::Scene(format!(
                    "indentor \"{}\": its convex hull is degenerate",
                    self.name
                )))
            })
        };
        let builder = match &self.shape {
            Shape::Sphere { radius } => ColliderBuilder::ball(f(*radius)),
            Shape::Ellipsoid {
                semi_axes: [a, b, c],
            } => hull(ellipsoid_points(*a, *b, *c))?,
            Shape::Cylinder {
                radius,
                half_length,
            } => ColliderBuilder::cylinder(f(*half_length), f(*radius)).position(y_to_z),
            Shape::Ring {
                outer_radius,
                half_length,
                ..
            } => ColliderBuilder::cylinder(f(*half_length), f(*outer_radius)).position(y_to_z),
            Shape::Cuboid {
                half_extents: [x, y, z],
            } => ColliderBuilder::cuboid(f(*x), f(*y), f(*z)),
            Shape::Prism {
                vertices,
                half_length,
            } => {
                let points = vertices
                    .iter()
                    .flat_map(|[x, y]| {
                        [-1.0, 1.0].map(|s| Vector::new(f(*x), f(*y), f(s * half_length)))
                    })
                    .collect();
                hull(points)?
            }
        };
        Ok(builder.density(0.0))
    }
}

/// Points on the ellipsoid with semi-axes (a, b, c): both poles and `ELLIPSOID_RINGS - 1` rings
/// of `ELLIPSOID_MERIDIANS` points.
fn ellipsoid_points(a: f64, b: f64, c: f64) -> Vec<Vector> {
    let mut pts = vec![
        Vector::new(0.0, 0.0, c as f32),
        Vector::new(0.0, 0.0, -c as f32),
    ];
    for i in 1..ELLIPSOID_RINGS {
        let theta = std::f64::consts::PI * i as f64 / ELLIPSOID_RINGS as f64;
        for j in 0..ELLIPSOID_MERIDIANS {
            let phi = std::f64::consts::TAU * j as f64 / ELLIPSOID_MERIDIANS as f64;
            pts.push(Vector::new(
                (a * theta.sin() * phi.cos()) as f32,
                (b * theta.sin() * phi.sin()) as f32,
                (c * theta.cos()) as f32,
            ));
        }
    }
    pts
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CatalogueFile {
    indentor: Vec<Indentor>,
}

/// The indentors of a catalogue file, in file order, names unique.
#[derive(Debug, Clone, PartialEq)]
pub struct IndentorCatalogue {
    path: PathBuf,
    indentors: Vec<Indentor>,
}

impl IndentorCatalogue {
    /// Reads and checks the catalogue at `path`.
    pub fn load(path: &Path) -> Result<Self, SimError> {
        let text = std::fs::read_to_string(path).map_err(|e| SimError::io(path, &e))?;
        Self::from_str(path, &text)
    }

    /// Reads and checks a catalogue held in `text`; `path` names it in errors.
    pub fn from_str(path: &Path, text: &str) -> Result<Self, SimError> {
        let file: CatalogueFile = toml::from_str(text).map_err(|e| {
            let line = e
                .span()
                .map(|s| text[..s.start.min(text.len())].lines().count().max(1));
            SimError::from(Kind::Parse {
                path: path.to_path_buf(),
                format: "TOML",
                reason: match line {
                    Some(l) => format!("line {l}: {}", one_line(e.message())),
                    None => one_line(e.message()),
                },
            })
        })?;
        let mut seen = HashSet::new();
        for (i, ind) in file.indentor.iter().enumerate() {
            let field = |f: &str| format!("indentor[{i}] (\"{}\").{f}", ind.name);
            if ind.name.trim().is_empty() {
                return Err(SimError::invalid(
                    path,
                    format!("indentor[{i}].name"),
                    "a non-empty name",
                ));
            }
            if !seen.insert(ind.name.as_str()) {
                return Err(SimError::invalid(
                    path,
                    field("name"),
                    "a name used by no other indentor",
                ));
            }
            if !(ind.mass > 0.0 && ind.mass.is_finite()) {
                return Err(SimError::invalid(
                    path,
                    field("mass"),
                    format!("a positive mass in kg, got {}", ind.mass),
                ));
            }
            if ind.orientation_rpy.iter().any(|v| !v.is_finite()) {
                return Err(SimError::invalid(
                    path,
                    field("orientation_rpy"),
                    "three finite angles in radians",
                ));
            }
            ind.shape.check().map_err(|why| {
                SimError::invalid(path, field("shape"), format!("a valid solid, but {why}"))
            })?;
        }
        if file.indentor.is_empty() {
            return Err(SimError::invalid(
                path,
                "indentor",
                "at least one [[indentor]] table",
            ));
        }
        Ok(Self {
            path: path.to_path_buf(),
            indentors: file.indentor,
        })
    }

    /// The file it was read from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The indentor named `name`, or an error listing the known names.
    pub fn get(&self, name: &str) -> Result<&Indentor, SimError> {
        self.indentors
            .iter()
            .find(|i| i.name == name)
            .ok_or_else(|| {
                SimError::from(Kind::UnknownIndentor {
                    path: self.path.clone(),
                    name: name.to_string(),
                    known: self.names().map(str::to_string).collect(),
                })
            })
    }

    /// All indentors, in file order.
    pub fn iter(&self) -> impl Iterator<Item = &Indentor> {
        self.indentors.iter()
    }

    /// All names, in file order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.indentors.iter().map(|i| i.name.as_str())
    }

    /// The object id of indentor `name`: its index in the catalogue (what datasets store).
    pub fn id(&self, name: &str) -> Result<usize, SimError> {
        self.get(name)?;
        Ok(self.names().position(|n| n == name).expect("found by get"))
    }

    /// `names` checked against the catalogue, or every name of the catalogue when `names`
    /// is empty (what a preset's or a command's indentor list means).
    pub fn names_or_all(&self, names: &[String]) -> Result<Vec<String>, SimError> {
        if names.is_empty() {
            return Ok(self.names().map(String::from).collect());
        }
        for n in names {
            self.get(n)?;
        }
        Ok(names.to_vec())
    }

    /// How many indentors.
    pub fn len(&self) -> usize {
        self.indentors.len()
    }

    /// Whether there are none (never true for a loaded catalogue).
    pub fn is_empty(&self) -> bool {
        self.indentors.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn catalogue() -> IndentorCatalogue {
        IndentorCatalogue::load(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/indentors.toml"),
        )
        .unwrap()
    }

    const PAPER: [&str; 10] = [
        "small_ball",
        "large_ball",
        "ellipse",
        "cylinder",
        "cylinder_vertical",
        "circle",
        "triangle",
        "square",
        "plane",
        "plane_horizontal",
    ];

    #[test]
    fn the_catalogue_holds_the_ten_paper_indentors() {
        let c = catalogue();
        let names: Vec<&str> = c.names().collect();
        assert_eq!(names, PAPER);
        for i in c.iter() {
            assert!(
                (0.02..=0.06).contains(&i.mass),
                "{}: mass {}",
                i.name,
                i.mass
            );
            let _ = i.collider().unwrap();
        }
    }

    #[test]
    fn every_indentor_is_mirror_symmetric_about_the_mid_plane() {
        // Same reach toward both pads, and it fits in a 20-30 mm-ish opening or less.
        for i in catalogue().iter() {
            let r = i.orientation();
            let up = i.reach(&r, &Vector3::z());
            let down = i.reach(&r, &-Vector3::z());
            assert!((up - down).abs() < 1e-12, "{}: {up} vs {down}", i.name);
            assert!(
                2.0 * up <= 0.031,
                "{}: {} m across the grasp axis",
                i.name,
                2.0 * up
            );
        }
    }

    #[test]
    fn axes_lie_where_the_catalogue_says() {
        let c = catalogue();
        let axis = |name: &str| c.get(name).unwrap().orientation() * Vector3::z();
        assert!((axis("cylinder") - Vector3::x()).norm() < 1e-12);
        assert!((axis("cylinder_vertical") - Vector3::y()).norm() < 1e-12);
        assert!((axis("circle") - Vector3::z()).norm() < 1e-12);
        assert!(
            (axis("triangle") - Vector3::x()).norm() < 1e-12,
            "wedge apex edge along pad x"
        );
        // The rectangular bars: narrow side along pad x ("plane") or pad y ("plane_horizontal").
        let narrow = |name: &str| c.get(name).unwrap().orientation() * Vector3::x();
        assert!((narrow("plane") - Vector3::x()).norm() < 1e-12);
        assert!((narrow("plane_horizontal") - Vector3::y()).norm() < 1e-12);
        // The wedge's apex points at the pad: 60-degree edge, 10.39 mm from the centre.
        let t = c.get("triangle").unwrap();
        assert!(
            (t.reach(&t.orientation(), &Vector3::z()) - 0.012 * 3f64.sqrt() / 2.0).abs() < 1e-12
        );
    }

    #[test]
    fn unknown_names_list_the_known_ones() {
        let err = catalogue().get("banana").unwrap_err().to_string();
        assert!(
            err.contains("indentors.toml") && err.contains("banana"),
            "{err}"
        );
        for n in PAPER {
            assert!(err.contains(n), "{err}");
        }
        assert!(!err.contains('\n'));
    }

    #[test]
    fn bad_catalogues_name_the_file_and_the_field() {
        let p = Path::new("bad/indentors.toml");
        let cases = [
            ("[[indentor]]\nname = \"a\"\n", "contact_class"),
            (
                "[[indentor]]\nname=\"a\"\ncontact_class=\"blob\"\ndescription=\"\"\nmass=0.02\norientation_rpy=[0,0,0]\nshape={type=\"sphere\",radius=0.004}\n",
                "blob",
            ),
            (
                "[[indentor]]\nname=\"a\"\ncontact_class=\"point\"\ndescription=\"\"\nmass=-1.0\norientation_rpy=[0,0,0]\nshape={type=\"sphere\",radius=0.004}\n",
                "mass",
            ),
            (
                "[[indentor]]\nname=\"a\"\ncontact_class=\"point\"\ndescription=\"\"\nmass=0.02\norientation_rpy=[0,0,0]\nshape={type=\"sphere\",radius=-0.004}\n",
                "radius",
            ),
            (
                "[[indentor]]\nname=\"a\"\ncontact_class=\"point\"\ndescription=\"\"\nmass=0.02\norientation_rpy=[0,0,0]\nshape={type=\"sphere\",radius=0.004}\n[[indentor]]\nname=\"a\"\ncontact_class=\"point\"\ndescription=\"\"\nmass=0.02\norientation_rpy=[0,0,0]\nshape={type=\"sphere\",radius=0.004}\n",
                "indentor[1] (\"a\").name",
            ),
            ("indentor = 3", "indentor"),
            ("[[indentor]\n", "TOML"),
        ];
        for (text, needle) in cases {
            let err = IndentorCatalogue::from_str(p, text)
                .unwrap_err()
                .to_string();
            assert!(err.starts_with("bad/indentors.toml: "), "{err}");
            assert!(err.contains(needle), "expected {needle:?} in: {err}");
            assert!(!err.contains('\n'), "one line: {err}");
        }
        let missing =
            IndentorCatalogue::load(Path::new("/nonexistent/indentors.toml")).unwrap_err();
        assert!(
            missing
                .to_string()
                .starts_with("/nonexistent/indentors.toml: cannot read"),
            "{missing}"
        );
    }
}
