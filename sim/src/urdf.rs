//! [`GripperModel`]: a URDF gripper read with urdf-rs 0.10 and checked into what the
//! simulation needs: rigid bodies (a link together with its fixed-jointed descendants; a
//! sensor-pad link is a body of its own, its fixed joint a [`JointKind::PadMount`]), the
//! moving joints between them with their limits, efforts and `<mimic>` couplings, and the two
//! sensor-pad frames. Plain f64 data, no rapier type, so it is parsed once and shared (`Sync`)
//! by every trajectory.
//!
//! Supported: `fixed`, `prismatic`, `revolute` and `continuous` joints; `box`, `cylinder`,
//! `sphere` and `capsule` collision geometry. Anything else is an error naming the element.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};

use crate::convert::rpy;
use crate::error::{Kind, SimError, one_line};

/// The names of the links that carry the sensor pads.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PadNames {
    /// The left pad link (default: `left_sensor_pad`).
    pub left: String,
    /// The right pad link (default: `right_sensor_pad`).
    pub right: String,
}

impl Default for PadNames {
    fn default() -> Self {
        Self {
            left: "left_sensor_pad".into(),
            right: "right_sensor_pad".into(),
        }
    }
}

/// A collision primitive in its own frame (URDF conventions: cylinder and capsule along z).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CollisionShape {
    /// A box with these half-extents (m).
    Box {
        /// Half-extents along x, y, z (m).
        half_extents: [f64; 3],
    },
    /// A cylinder along z.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Half the length (m).
        half_length: f64,
    },
    /// A ball.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
    /// A capsule along z: a cylinder of `half_length` capped by two half-balls.
    Capsule {
        /// Radius (m).
        radius: f64,
        /// Half the length of the cylindrical part (m).
        half_length: f64,
    },
}

/// One collision element of a body.
#[derive(Debug, Clone, PartialEq)]
pub struct CollisionDesc {
    /// The URDF link it belongs to.
    pub link: String,
    /// Its geometry.
    pub shape: CollisionShape,
    /// Its pose in the body frame.
    pub pose: Isometry3<f64>,
}

/// A rigid body: one URDF link and every link welded to it by fixed joints (except sensor
/// pads, which are bodies of their own on a [`JointKind::PadMount`]).
#[derive(Debug, Clone, PartialEq)]
pub struct BodyDesc {
    /// The link whose frame is the body frame.
    pub name: String,
    /// All links of the body, its own first.
    pub links: Vec<String>,
    /// Total mass (kg).
    pub mass: f64,
    /// Centre of mass in the body frame (m).
    pub com: Vector3<f64>,
    /// Inertia tensor about the centre of mass, in body axes (kg m^2).
    pub inertia: Matrix3<f64>,
    /// Collision primitives.
    pub colliders: Vec<CollisionDesc>,
}

/// How a moving joint moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Translation along the axis (m).
    Prismatic,
    /// Rotation about the axis (rad), limited.
    Revolute,
    /// Rotation about the axis (rad), unlimited.
    Continuous,
    /// The URDF `fixed` joint that carries a sensor pad. The simulation gives the pad's skin
    /// its in-plane shear compliance here (pad x and y); the joint has no coordinate of its own.
    PadMount,
}

/// A URDF `<mimic>`: this joint's position is `multiplier * q(joint) + offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MimicDesc {
    /// Index (into [`GripperModel::joints`]) of the joint it follows.
    pub joint: usize,
    /// Multiplier (default 1).
    pub multiplier: f64,
    /// Offset (m or rad, default 0).
    pub offset: f64,
}

/// A moving joint between two bodies.
#[derive(Debug, Clone, PartialEq)]
pub struct JointDesc {
    /// The URDF name.
    pub name: String,
    /// Prismatic, revolute or continuous.
    pub kind: JointKind,
    /// Index of the parent body.
    pub parent: usize,
    /// Index of the child body.
    pub child: usize,
    /// The joint frame (URDF `<origin>`) in the parent body frame.
    pub frame: Isometry3<f64>,
    /// The motion axis, in the joint frame (unit).
    pub axis: Unit<Vector3<f64>>,
    /// Lower limit (m or rad; `-inf` for continuous).
    pub lower: f64,
    /// Upper limit (m or rad; `+inf` for continuous).
    pub upper: f64,
    /// Effort limit (N or N m): for a finger, its force limit.
    pub effort: f64,
    /// Velocity limit (m/s or rad/s).
    pub velocity: f64,
    /// Set when the joint mimics another.
    pub mimic: Option<MimicDesc>,
}

impl JointDesc {
    /// The child body's pose in the joint frame at position `q`.
    pub fn motion(&self, q: f64) -> Isometry3<f64> {
        match self.kind {
            JointKind::Prismatic => Isometry3::from_parts(
                Translation3::from(self.axis.into_inner() * q),
                UnitQuaternion::identity(),
            ),
            JointKind::Revolute | JointKind::Continuous => Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&self.axis, q),
            ),
            JointKind::PadMount => Isometry3::identity(),
        }
    }

    /// The position the joint rests at when nothing commands it: 0 clamped into its limits.
    pub fn rest(&self) -> f64 {
        0.0f64.clamp(self.lower, self.upper)
    }
}

/// A sensor pad: a frame on a body (origin at the centre of the sensing surface, +z out of the
/// pad) and the collision elements that form its skin.
#[derive(Debug, Clone, PartialEq)]
pub struct PadDesc {
    /// The pad link.
    pub link: String,
    /// Index of the body carrying it.
    pub body: usize,
    /// The pad frame in the body frame.
    pub pose: Isometry3<f64>,
    /// Indices into that body's `colliders` of the pad link's own collision elements.
    pub colliders: Vec<usize>,
}

/// A gripper read from a URDF: bodies, moving joints in parent-before-child order, and the
/// two sensor pads `[left, right]`.
#[derive(Debug, Clone, PartialEq)]
pub struct GripperModel {
    /// The file it was read from.
    pub path: PathBuf,
    /// The `<robot name>`.
    pub name: String,
    /// Rigid bodies; `bodies[0]` is the root (the hand).
    pub bodies: Vec<BodyDesc>,
    /// Moving joints, each listed after the joint that moves its parent.
    pub joints: Vec<JointDesc>,
    /// The left and right sensor pads.
    pub pads: [PadDesc; 2],
}

impl GripperModel {
    /// Reads the URDF at `path`, with the pads on the links named in `pads`.
    pub fn load(path: &Path, pads: &PadNames) -> Result<Self, SimError> {
        let text = std::fs::read_to_string(path).map_err(|e| SimError::io(path, &e))?;
        Self::from_str(path, &text, pads)
    }

    /// Reads a URDF held in `text`; `path` is only used to name it in errors.
    pub fn from_str(path: &Path, text: &str, pads: &PadNames) -> Result<Self, SimError> {
        let robot = urdf_rs::read_from_string(text).map_err(|e| {
            SimError::from(Kind::Parse {
                path: path.to_path_buf(),
                format: "URDF",
                reason: one_line(&e.to_string()),
            })
        })?;
        Builder {
            path,
            robot: &robot,
        }
        .build(pads)
    }

    /// The index of the joint named `name`.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// The body poses in the root frame with the joints at `q` (one value per joint, in
    /// [`Self::joints`] order; a joint without a value rests at [`JointDesc::rest`]).
    pub fn body_poses(&self, q: &[f64]) -> Vec<Isometry3<f64>> {
        let mut poses = vec![Isometry3::identity(); self.bodies.len()];
        for (j, joint) in self.joints.iter().enumerate() {
            let qj = q.get(j).copied().unwrap_or_else(|| joint.rest());
            poses[joint.child] = poses[joint.parent] * joint.frame * joint.motion(qj);
        }
        poses
    }
}

/// A link's inertial in its body: mass (kg), centre of mass (m), inertia about it (kg m^2).
type PointInertial = (f64, Vector3<f64>, Matrix3<f64>);

/// Turns the parsed `urdf_rs::Robot` into a [`GripperModel`], checking it on the way.
struct Builder<'a> {
    path: &'a Path,
    robot: &'a urdf_rs::Robot,
}

impl Builder<'_> {
    fn invalid(&self, field: impl Into<String>, expected: impl Into<String>) -> SimError {
        SimError::invalid(self.path, field, expected)
    }

    fn build(&self, pad_names: &PadNames) -> Result<GripperModel, SimError> {
        let robot = self.robot;
        let mut link_index = HashMap::new();
        for (i, link) in robot.links.iter().enumerate() {
            if link_index.insert(link.name.as_str(), i).is_some() {
                return Err(self.invalid(format!("link \"{}\"", link.name), "unique link names"));
            }
        }
        if robot.links.is_empty() {
            return Err(self.invalid("robot", "at least one <link>"));
        }

        // Parent joint of each link, checking names and the tree shape.
        let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
        let mut joint_names = HashMap::new();
        for (j, joint) in robot.joints.iter().enumerate() {
            let field = |f: &str| format!("joint \"{}\".{f}", joint.name);
            if joint_names.insert(joint.name.as_str(), j).is_some() {
                return Err(self.invalid(format!("joint \"{}\"", joint.name), "unique joint names"));
            }
            let parent = *link_index.get(joint.parent.link.as_str()).ok_or_else(|| {
                self.invalid(
                    field("parent.link"),
                    format!("a link of this robot, got \"{}\"", joint.parent.link),
                )
            })?;
            let child = *link_index.get(joint.child.link.as_str()).ok_or_else(|| {
                self.invalid(
                    field("child.link"),
                    format!("a link of this robot, got \"{}\"", joint.child.link),
                )
            })?;
            if parent_joint[child].is_some() {
                return Err(self.invalid(
                    field("child.link"),
                    format!("a link with one parent joint, but \"{}\" has two (the URDF must be a tree)", joint.child.link),
                ));
            }
            parent_joint[child] = Some(j);
            children[parent].push(j);
        }
        let roots: Vec<usize> = (0..robot.links.len())
            .filter(|&l| parent_joint[l].is_none())
            .collect();
        if roots.len() != 1 {
            let names: Vec<&str> = roots
                .iter()
                .map(|&l| robot.links[l].name.as_str())
                .collect();
            return Err(self.invalid(
                "robot",
                format!(
                    "a single root link (a tree), found {} root(s): [{}]",
                    roots.len(),
                    names.join(", ")
                ),
            ));
        }

        // Walk the tree from the root, parents first, welding fixed joints into bodies.
        let mut bodies: Vec<BodyDesc> = Vec::new();
        let mut link_body = vec![usize::MAX; robot.links.len()];
        let mut link_pose = vec![Isometry3::identity(); robot.links.len()];
        let mut joints: Vec<JointDesc> = Vec::new();
        let mut urdf_joint_to_model: HashMap<usize, usize> = HashMap::new();
        let mut queue = std::collections::VecDeque::from([roots[0]]);
        let mut link_masses: Vec<Vec<PointInertial>> = Vec::new();
        bodies.push(self.new_body(roots[0]));
        link_masses.push(Vec::new());
        link_body[roots[0]] = 0;
        let mut visited = 0;
        while let Some(l) = queue.pop_front() {
            visited += 1;
            let body = link_body[l];
            self.add_link(l, &link_pose[l], &mut bodies[body], &mut link_masses[body])?;
            for &j in &children[l] {
                let joint = &robot.joints[j];
                let child = link_index[joint.child.link.as_str()];
                let origin = pose_of(&joint.origin);
                let is_pad = [&pad_names.left, &pad_names.right].contains(&&joint.child.link);
                match joint.joint_type {
                    // A pad's skin is its own body on the finger, so that it can shear.
                    urdf_rs::JointType::Fixed if is_pad => {
                        let child_body = bodies.len();
                        bodies.push(self.new_body(child));
                        link_masses.push(Vec::new());
                        link_body[child] = child_body;
                        link_pose[child] = Isometry3::identity();
                        joints.push(JointDesc {
                            name: joint.name.clone(),
                            kind: JointKind::PadMount,
                            parent: body,
                            child: child_body,
                            frame: link_pose[l] * origin,
                            axis: Vector3::z_axis(),
                            lower: 0.0,
                            upper: 0.0,
                            effort: f64::INFINITY,
                            velocity: 0.0,
                            mimic: None,
                        });
                    }
                    urdf_rs::JointType::Fixed => {
                        link_body[child] = body;
                        link_pose[child] = link_pose[l] * origin;
                        bodies[body].links.push(robot.links[child].name.clone());
                    }
                    urdf_rs::JointType::Prismatic
                    | urdf_rs::JointType::Revolute
                    | urdf_rs::JointType::Continuous => {
                        let child_body = bodies.len();
                        bodies.push(self.new_body(child));
                        link_masses.push(Vec::new());
                        link_body[child] = child_body;
                        link_pose[child] = Isometry3::identity();
                        urdf_joint_to_model.insert(j, joints.len());
                        joints.push(self.moving_joint(
                            joint,
                            body,
                            child_body,
                            link_pose[l] * origin,
                        )?);
                    }
                    ref other => {
                        return Err(self.invalid(
                            format!("joint \"{}\".type", joint.name),
                            format!("fixed, prismatic, revolute or continuous, got {other:?}"),
                        ));
                    }
                }
                queue.push_back(child);
            }
        }
        if visited != robot.links.len() {
            return Err(self.invalid(
                "robot",
                "every link connected to the root (the URDF must be a tree)",
            ));
        }
        for (b, masses) in link_masses.iter().enumerate() {
            let (m, c, i) = combine_inertials(masses);
            if !(m > 0.0 && m.is_finite()) {
                return Err(self.invalid(
                    format!("link \"{}\".inertial.mass", bodies[b].name),
                    format!(
                        "a positive mass (kg) for the rigid body [{}], got {m}",
                        bodies[b].links.join(", ")
                    ),
                ));
            }
            bodies[b].mass = m;
            bodies[b].com = c;
            bodies[b].inertia = i;
        }

        // Mimic couplings, resolved to model joint indices.
        for (j, joint) in robot.joints.iter().enumerate() {
            let (Some(mimic), Some(&mj)) = (&joint.mimic, urdf_joint_to_model.get(&j)) else {
                if joint.mimic.is_some() {
                    return Err(self.invalid(
                        format!("joint \"{}\".mimic", joint.name),
                        "a mimic only on a moving joint",
                    ));
                }
                continue;
            };
            let field = format!("joint \"{}\".mimic.joint", joint.name);
            let target = robot
                .joints
                .iter()
                .position(|o| o.name == mimic.joint)
                .and_then(|o| urdf_joint_to_model.get(&o).copied())
                .ok_or_else(|| {
                    self.invalid(
                        &field,
                        format!("the name of a moving joint, got \"{}\"", mimic.joint),
                    )
                })?;
            if target == mj {
                return Err(self.invalid(&field, "another joint than itself"));
            }
            if joints[target].kind == JointKind::Prismatic
                && joints[mj].kind != JointKind::Prismatic
                || joints[target].kind != JointKind::Prismatic
                    && joints[mj].kind == JointKind::Prismatic
            {
                return Err(self.invalid(&field, "a joint of the same kind (linear or angular)"));
            }
            let multiplier = mimic.multiplier.unwrap_or(1.0);
            let offset = mimic.offset.unwrap_or(0.0);
            if !multiplier.is_finite() || !offset.is_finite() {
                return Err(self.invalid(&field, "a finite multiplier and offset"));
            }
            joints[mj].mimic = Some(MimicDesc {
                joint: target,
                multiplier,
                offset,
            });
        }
        for joint in &joints {
            if let Some(m) = joint.mimic
                && joints[m.joint].mimic.is_some()
            {
                return Err(self.invalid(
                    format!("joint \"{}\".mimic.joint", joint.name),
                    format!(
                        "a joint that is not itself a mimic (\"{}\" is)",
                        joints[m.joint].name
                    ),
                ));
            }
        }

        let pad = |name: &str| -> Result<PadDesc, SimError> {
            let l = *link_index.get(name).ok_or_else(|| {
                let names: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
                self.invalid(
                    format!("link \"{name}\""),
                    format!(
                        "a sensor-pad link of this name; links: [{}]",
                        names.join(", ")
                    ),
                )
            })?;
            let body = link_body[l];
            let colliders: Vec<usize> = bodies[body]
                .colliders
                .iter()
                .enumerate()
                .filter(|(_, c)| c.link == name)
                .map(|(i, _)| i)
                .collect();
            if colliders.is_empty() {
                return Err(self.invalid(
                    format!("link \"{name}\".collision"),
                    "a collision element (the pad's skin)",
                ));
            }
            Ok(PadDesc {
                link: name.to_string(),
                body,
                pose: link_pose[l],
                colliders,
            })
        };
        let pads = [pad(&pad_names.left)?, pad(&pad_names.right)?];
        if pads[0].body == pads[1].body {
            return Err(self.invalid(
                format!("link \"{}\"", pads[1].link),
                format!(
                    "a pad on another finger than \"{}\" (both sit on one rigid body)",
                    pads[0].link
                ),
            ));
        }

        Ok(GripperModel {
            path: self.path.to_path_buf(),
            name: robot.name.clone(),
            bodies,
            joints,
            pads,
        })
    }

    fn new_body(&self, link: usize) -> BodyDesc {
        let name = self.robot.links[link].name.clone();
        BodyDesc {
            name: name.clone(),
            links: vec![name],
            mass: 0.0,
            com: Vector3::zeros(),
            inertia: Matrix3::zeros(),
            colliders: Vec::new(),
        }
    }

    /// Adds link `l` (at `pose` in the body frame) to `body`: its collisions and inertial.
    fn add_link(
        &self,
        l: usize,
        pose: &Isometry3<f64>,
        body: &mut BodyDesc,
        masses: &mut Vec<PointInertial>,
    ) -> Result<(), SimError> {
        let link = &self.robot.links[l];
        for (k, col) in link.collision.iter().enumerate() {
            let field = format!("link \"{}\".collision[{k}].geometry", link.name);
            let shape = self.collision_shape(&col.geometry, &field)?;
            body.colliders.push(CollisionDesc {
                link: link.name.clone(),
                shape,
                pose: pose * pose_of(&col.origin),
            });
        }
        let inertial = &link.inertial;
        let m = inertial.mass.value;
        if !(m >= 0.0 && m.is_finite()) {
            return Err(self.invalid(
                format!("link \"{}\".inertial.mass", link.name),
                format!("a mass >= 0 (kg), got {m}"),
            ));
        }
        if m > 0.0 {
            let frame = pose * pose_of(&inertial.origin);
            let i = &inertial.inertia;
            let local = Matrix3::new(
                i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
            );
            if local.iter().any(|v| !v.is_finite()) {
                return Err(self.invalid(
                    format!("link \"{}\".inertial.inertia", link.name),
                    "finite values",
                ));
            }
            let r = frame.rotation.to_rotation_matrix();
            masses.push((
                m,
                frame.translation.vector,
                r.matrix() * local * r.matrix().transpose(),
            ));
        }
        Ok(())
    }

    fn collision_shape(
        &self,
        g: &urdf_rs::Geometry,
        field: &str,
    ) -> Result<CollisionShape, SimError> {
        let positive = |name: &str, v: f64| -> Result<f64, SimError> {
            if v > 0.0 && v.is_finite() {
                Ok(v)
            } else {
                Err(self.invalid(
                    format!("{field}.{name}"),
                    format!("a positive length (m), got {v}"),
                ))
            }
        };
        Ok(match g {
            urdf_rs::Geometry::Box { size } => CollisionShape::Box {
                half_extents: [
                    positive("size", size.0[0])? / 2.0,
                    positive("size", size.0[1])? / 2.0,
                    positive("size", size.0[2])? / 2.0,
                ],
            },
            urdf_rs::Geometry::Cylinder { radius, length } => CollisionShape::Cylinder {
                radius: positive("radius", *radius)?,
                half_length: positive("length", *length)? / 2.0,
            },
            urdf_rs::Geometry::Sphere { radius } => CollisionShape::Sphere {
                radius: positive("radius", *radius)?,
            },
            urdf_rs::Geometry::Capsule { radius, length } => CollisionShape::Capsule {
                radius: positive("radius", *radius)?,
                half_length: positive("length", *length)? / 2.0,
            },
            urdf_rs::Geometry::Mesh { filename, .. } => {
                return Err(self.invalid(
                    field,
                    format!("a box, cylinder, sphere or capsule (meshes are not supported), got mesh \"{filename}\""),
                ));
            }
        })
    }

    fn moving_joint(
        &self,
        joint: &urdf_rs::Joint,
        parent: usize,
        child: usize,
        frame: Isometry3<f64>,
    ) -> Result<JointDesc, SimError> {
        let field = |f: &str| format!("joint \"{}\".{f}", joint.name);
        let axis = Vector3::from(joint.axis.xyz.0);
        let axis = Unit::try_new(axis, 1e-9)
            .filter(|a| a.iter().all(|v| v.is_finite()))
            .ok_or_else(|| {
                self.invalid(
                    field("axis.xyz"),
                    format!("a non-zero axis, got {:?}", joint.axis.xyz.0),
                )
            })?;
        let kind = match joint.joint_type {
            urdf_rs::JointType::Prismatic => JointKind::Prismatic,
            urdf_rs::JointType::Revolute => JointKind::Revolute,
            _ => JointKind::Continuous,
        };
        let lim = &joint.limit;
        let (lower, upper) = if kind == JointKind::Continuous {
            (f64::NEG_INFINITY, f64::INFINITY)
        } else {
            if !(lim.lower.is_finite() && lim.upper.is_finite() && lim.lower <= lim.upper) {
                return Err(self.invalid(
                    field("limit"),
                    format!(
                        "finite lower <= upper limits, got lower = {}, upper = {}",
                        lim.lower, lim.upper
                    ),
                ));
            }
            (lim.lower, lim.upper)
        };
        if !(lim.effort > 0.0 && lim.effort.is_finite()) {
            return Err(self.invalid(
                field("limit.effort"),
                format!("a positive effort limit, got {}", lim.effort),
            ));
        }
        Ok(JointDesc {
            name: joint.name.clone(),
            kind,
            parent,
            child,
            frame,
            axis,
            lower,
            upper,
            effort: lim.effort,
            velocity: lim.velocity,
            mimic: None,
        })
    }
}

fn pose_of(p: &urdf_rs::Pose) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::from(Vector3::from(p.xyz.0)), rpy(p.rpy.0))
}

/// Total mass, centre of mass and inertia about it of point-located inertials (parallel axes).
fn combine_inertials(parts: &[PointInertial]) -> PointInertial {
    let m: f64 = parts.iter().map(|p| p.0).sum();
    if m <= 0.0 {
        return (0.0, Vector3::zeros(), Matrix3::zeros());
    }
    let c = parts.iter().map(|p| p.1 * p.0).sum::<Vector3<f64>>() / m;
    let mut i = Matrix3::zeros();
    for (mi, ci, ii) in parts {
        let d = ci - c;
        i += ii + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * *mi;
    }
    (m, c, i)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hand() -> GripperModel {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/franka_hand.urdf");
        GripperModel::load(&path, &PadNames::default()).unwrap()
    }

    #[test]
    fn franka_hand_has_three_bodies_and_two_prismatic_fingers() {
        let g = hand();
        assert_eq!(g.bodies.len(), 5, "hand, two fingers, two pad skins");
        let prismatic: Vec<&JointDesc> = g
            .joints
            .iter()
            .filter(|j| j.kind == JointKind::Prismatic)
            .collect();
        assert_eq!(prismatic.len(), 2);
        for j in prismatic {
            assert_eq!((j.lower, j.upper), (0.0, 0.04));
            assert_eq!(j.effort, 70.0);
        }
        assert_eq!(
            g.joints
                .iter()
                .filter(|j| j.kind == JointKind::PadMount)
                .count(),
            2
        );
        let j2 = &g.joints[g.joint_index("panda_finger_joint2").unwrap()];
        let m = j2.mimic.expect("finger 2 mimics finger 1");
        assert_eq!(g.joints[m.joint].name, "panda_finger_joint1");
        assert_eq!((m.multiplier, m.offset), (1.0, 0.0));
        assert!((g.bodies[0].mass - 0.73).abs() < 1e-12);
        let finger = g.joints[g.joint_index("panda_finger_joint1").unwrap()].child;
        assert!((g.bodies[finger].mass - 0.015).abs() < 1e-12);
        assert!((g.bodies[g.pads[0].body].mass - 0.004).abs() < 1e-12);
        assert_eq!(
            g.pads[0].pose,
            Isometry3::identity(),
            "a pad's frame is its skin body's"
        );
    }

    #[test]
    fn pads_face_each_other_across_the_opening() {
        let g = hand();
        for q in [0.0, 0.01, 0.04] {
            let poses = g.body_poses(&[q, q, 0.0, 0.0]);
            let l = poses[g.pads[0].body] * g.pads[0].pose;
            let r = poses[g.pads[1].body] * g.pads[1].pose;
            let zl = l.rotation * Vector3::z();
            let zr = r.rotation * Vector3::z();
            assert!((zl + zr).norm() < 1e-9, "pad normals are opposite");
            let opening = (r.translation.vector - l.translation.vector).dot(&zl);
            assert!(
                (opening - (0.002 + 2.0 * q)).abs() < 1e-12,
                "opening {opening} at q = {q}"
            );
            // Both pads' y axes point along the fingers, toward the tips (hand +z).
            assert!(((l.rotation * Vector3::y()) - Vector3::z()).norm() < 1e-9);
            assert!(((r.rotation * Vector3::y()) - Vector3::z()).norm() < 1e-9);
        }
    }

    #[test]
    fn inertials_combine_by_parallel_axes() {
        let two = [
            (1.0, Vector3::new(1.0, 0.0, 0.0), Matrix3::zeros()),
            (1.0, Vector3::new(-1.0, 0.0, 0.0), Matrix3::zeros()),
        ];
        let (m, c, i) = combine_inertials(&two);
        assert_eq!(m, 2.0);
        assert!(c.norm() < 1e-15);
        assert!((i - Matrix3::from_diagonal(&Vector3::new(0.0, 2.0, 2.0))).norm() < 1e-12);
    }
}
