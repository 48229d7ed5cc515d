//! [`TaskWorld`]: the Panda with the hand on a table, the task's objects, and what the pads
//! touch after every control step.
//!
//! Frames: world z up, the table's top surface the plane z = 0, `panda_link0` at the world
//! origin standing on it. Every object is a box (a [`Shape::Cuboid`] for the sensor models,
//! its body frame at its centre); fixed boxes are fixtures (socket walls, the wiping board),
//! dynamic ones are what the hand moves.

use nalgebra::{Isometry3, Vector3};
use rapier3d::prelude::*;
use sensor_models::{Contact, Shape};

use crate::arm::{ArmAction, ArmConfig, ArmSim, ArmState, PandaArm};
use crate::convert::{pose_from_rapier, pose_to_rapier};
use crate::error::SimError;
use crate::gripper::Side;
use crate::pad_contact::{ContactTracker, PadForce, pad_force};

/// The table: a 0.8 x 1.2 m top, 5 cm thick, its top face at z = 0, from x = 0.15 m (clear of
/// the arm's base) outward.
pub const TABLE_HALF_EXTENTS: [f64; 3] = [0.4, 0.6, 0.025];

/// Where the table's centre is (m, world).
pub const TABLE_CENTRE: [f64; 3] = [0.55, 0.0, -0.025];

/// RGB albedo of the table (0..1): light grey laminate.
pub const TABLE_COLOUR: [f32; 3] = [0.62, 0.6, 0.56];

/// One box of the scene.
#[derive(Debug, Clone)]
pub struct TaskObject {
    /// Its name in the task (`"object"`, `"socket_wall_0"`, ...).
    pub name: String,
    /// Half-extents along its body axes (m).
    pub half_extents: [f64; 3],
    /// RGB albedo (0..1), for the cameras.
    pub colour: [f32; 3],
    /// Whether it moves (a dynamic body) or is fixed to the table.
    pub dynamic: bool,
    /// Its rigid body.
    pub body: RigidBodyHandle,
    /// Its collider.
    pub collider: ColliderHandle,
}

impl TaskObject {
    /// The box as the sensor models see it.
    pub fn shape(&self) -> Shape {
        Shape::Cuboid {
            half_extents: self.half_extents,
        }
    }
}

/// What one pad touches after a control step.
#[derive(Debug, Clone)]
pub struct PadTouch {
    /// The contact the sensor models observe (zero force when nothing touches; then its pose
    /// is the task's main object's).
    pub contact: Contact,
    /// The object touched (index into [`TaskWorld::objects`]), if any.
    pub object: Option<usize>,
}

/// The arm, the table and the task's boxes in one rapier world.
pub struct TaskWorld {
    sim: ArmSim,
    table: ColliderHandle,
    objects: Vec<TaskObject>,
    /// The object a pad's untouched contact describes (the task's main object).
    main: usize,
    trackers: [ContactTracker; 2],
    touches: [Option<PadTouch>; 2],
}

impl TaskWorld {
    /// The arm (base at the world origin) at `start`, on the table, no objects yet.
    pub fn new(arm: &PandaArm, start: &ArmState, cfg: &ArmConfig) -> Result<Self, SimError> {
        let mut sim = ArmSim::new(arm, &Isometry3::identity(), start, cfg)?;
        let friction = cfg.physics.friction;
        let world = sim.world_mut();
        let [hx, hy, hz] = TABLE_HALF_EXTENTS.map(|v| v as f32);
        let [cx, cy, cz] = TABLE_CENTRE.map(|v| v as f32);
        let table = world.insert_collider(
            ColliderBuilder::cuboid(hx, hy, hz)
                .translation(Vector::new(cx, cy, cz))
                .friction(friction as f32),
            None,
        );
        Ok(Self {
            sim,
            table,
            objects: Vec::new(),
            main: 0,
            trackers: [ContactTracker::new(friction), ContactTracker::new(friction)],
            touches: [None, None],
        })
    }

    /// Adds a box fixed to the world at `pose`; returns its index.
    pub fn add_fixed(
        &mut self,
        name: &str,
        half_extents: [f64; 3],
        pose: &Isometry3<f64>,
        colour: [f32; 3],
    ) -> usize {
        self.add(name, half_extents, pose, colour, None)
    }

    /// Adds a free box of `mass` (kg, uniform density) at `pose`, at rest; returns its index.
    pub fn add_dynamic(
        &mut self,
        name: &str,
        half_extents: [f64; 3],
        pose: &Isometry3<f64>,
        mass: f64,
        colour: [f32; 3],
    ) -> usize {
        self.add(name, half_extents, pose, colour, Some(mass))
    }

    fn add(
        &mut self,
        name: &str,
        half_extents: [f64; 3],
        pose: &Isometry3<f64>,
        colour: [f32; 3],
        mass: Option<f64>,
    ) -> usize {
        let friction = self.sim.config().physics.friction as f32;
        let world = self.sim.world_mut();
        let rb = match mass {
            Some(_) => RigidBodyBuilder::dynamic().can_sleep(false),
            None => RigidBodyBuilder::fixed(),
        }
        .pose(pose_to_rapier(pose));
        let body = world.insert_body(rb);
        let [x, y, z] = half_extents.map(|v| v as f32);
        let mut c = ColliderBuilder::cuboid(x, y, z).friction(friction);
        if let Some(m) = mass {
            c = c.mass(m as f32);
        }
        let collider = world.insert_collider(c, Some(body));
        self.objects.push(TaskObject {
            name: name.to_string(),
            half_extents,
            colour,
            dynamic: mass.is_some(),
            body,
            collider,
        });
        self.objects.len() - 1
    }

    /// Makes object `i` the one an untouched pad's contact describes.
    pub fn set_main(&mut self, i: usize) {
        self.main = i;
    }

    /// One control step toward `action`, then reads both pads' touch.
    pub fn step(&mut self, action: &ArmAction) {
        self.sim.step(action);
        self.touches = [None, None];
    }

    /// What pad `side` touches after the last step (read lazily, once per step).
    pub fn touch(&mut self, side: Side) -> PadTouch {
        if let Some(t) = &self.touches[side.index()] {
            return t.clone();
        }
        let t = self.read_touch(side);
        self.touches[side.index()] = Some(t.clone());
        t
    }

    /// Both pads' touch, `[left, right]`.
    pub fn touches(&mut self) -> [PadTouch; 2] {
        [self.touch(Side::Left), self.touch(Side::Right)]
    }

    fn read_touch(&mut self, side: Side) -> PadTouch {
        let dt = self.sim.dt();
        let world = self.sim.world();
        let pad = &self.sim.pad_colliders()[side.index()];
        let mut best: Option<(usize, PadForce, f64)> = None;
        for (i, o) in self.objects.iter().enumerate() {
            let f = pad_force(world, pad, o.collider, dt);
            let n = f.force.norm();
            if n > best.as_ref().map_or(0.0, |b| b.2) {
                best = Some((i, f, n));
            }
        }
        let pad_pose = self.sim.pad_pose(side);
        let skin = self.sim.skin_pose(side);
        let none = PadForce {
            force: Vector3::zeros(),
            friction_limit: 0.0,
            friction: 0.0,
        };
        let (i, force) = match best {
            Some((i, f, _)) => (i, f),
            None => (self.main.min(self.objects.len().saturating_sub(1)), none),
        };
        let (shape, pose) = match self.objects.get(i) {
            Some(o) => (o.shape(), self.object_pose(i)),
            None => (
                Shape::Sphere { radius: 0.01 },
                pad_pose * Isometry3::translation(0.0, 0.0, 1.0),
            ),
        };
        let contact = self.trackers[side.index()].read(&shape, &pad_pose, &skin, &pose, &force);
        let object = (contact.normal_force > 0.0).then_some(i);
        PadTouch { contact, object }
    }

    /// The force object `a` receives from object `b` (or the table, `None`) over the last
    /// physics step (N, world frame).
    pub fn force_on(&self, a: usize, b: Option<usize>) -> Vector3<f64> {
        let other = b.map_or(self.table, |b| self.objects[b].collider);
        pad_force(
            self.sim.world(),
            &[self.objects[a].collider],
            other,
            self.sim.dt(),
        )
        .force
    }

    /// The world pose of object `i`.
    pub fn object_pose(&self, i: usize) -> Isometry3<f64> {
        pose_from_rapier(self.sim.world().bodies[self.objects[i].body].position())
    }

    /// The linear velocity of object `i` (m/s).
    pub fn object_velocity(&self, i: usize) -> Vector3<f64> {
        let v = self.sim.world().bodies[self.objects[i].body].linvel();
        Vector3::new(v.x as f64, v.y as f64, v.z as f64)
    }

    /// The angular speed of object `i` (rad/s).
    pub fn object_angular_speed(&self, i: usize) -> f64 {
        let w = self.sim.world().bodies[self.objects[i].body].angvel();
        (w.x as f64).hypot(w.y as f64).hypot(w.z as f64)
    }

    /// The scene's boxes.
    pub fn objects(&self) -> &[TaskObject] {
        &self.objects
    }

    /// The table's collider.
    pub fn table(&self) -> ColliderHandle {
        self.table
    }

    /// The arm.
    pub fn arm(&self) -> &ArmSim {
        &self.sim
    }

    /// The measured state.
    pub fn state(&self) -> ArmState {
        self.sim.state()
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.sim.time()
    }

    /// The rapier world, for the cameras.
    pub fn physics(&self) -> &PhysicsWorld {
        self.sim.world()
    }
}

/// The two cameras of the policy stage: `cam0` on the wrist, `cam1` third-person.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Cameras {
    /// The wrist camera: on the hand, 7 cm off its axis, looking past the fingertips.
    pub cam0: crate::camera::CameraSpec,
    /// The third-person camera: beside the table, looking at the workspace from the side.
    pub cam1: crate::camera::CameraSpec,
}

impl Default for Cameras {
    fn default() -> Self {
        Self {
            cam0: crate::camera::CameraSpec::CI,
            cam1: crate::camera::CameraSpec::CI,
        }
    }
}

impl Cameras {
    /// Checks both specs.
    pub fn validate(&self) -> Result<(), SimError> {
        self.cam0.validate()?;
        self.cam1.validate()
    }
}

impl TaskWorld {
    /// Every collider's colour for the cameras: the table's, each object's; the robot keeps
    /// the default light grey.
    pub fn appearance(&self) -> crate::camera::Appearance {
        let mut a = crate::camera::Appearance::default().with_albedo(self.table, TABLE_COLOUR);
        for o in &self.objects {
            a = a.with_albedo(o.collider, o.colour);
        }
        a
    }

    /// Renders `cam0` and `cam1` of the current state.
    pub fn render(
        &self,
        cams: &Cameras,
        appearance: &crate::camera::Appearance,
    ) -> [crate::camera::RgbImage; 2] {
        use crate::arm::EndEffector;
        use nalgebra::Point3;
        let hand = self.sim.pose(EndEffector::Hand);
        let tcp = self.sim.pose(EndEffector::Tcp);
        let eye0 = hand * Point3::new(0.07, 0.0, 0.03);
        let target0 = tcp * Point3::new(0.0, 0.0, 0.06);
        let up0 = hand.rotation * Vector3::x();
        let pose0 = crate::camera::look_at(&eye0, &target0, &up0)
            .expect("the wrist camera's eye is off its line of sight");
        let pose1 = crate::camera::look_at(
            &Point3::new(0.55, -0.75, 0.45),
            &Point3::new(0.52, 0.0, 0.03),
            &Vector3::z(),
        )
        .expect("a fixed, valid pose");
        let world = self.sim.world();
        [
            crate::camera::render(world, &pose0, &cams.cam0, appearance),
            crate::camera::render(world, &pose1, &cams.cam1, appearance),
        ]
    }
}

/// A collider's primitive, for drawing the scene (rerun).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum VisualShape {
    /// A box of half-extents (m).
    Box([f64; 3]),
    /// A ball of radius (m).
    Sphere(f64),
    /// A cylinder along its pose's z: radius and half-length (m).
    Cylinder(f64, f64),
    /// A capsule along its pose's z: radius and half-length of its segment (m).
    Capsule(f64, f64),
}

/// One drawable collider: its world pose, primitive and albedo.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Visual {
    /// World pose (the primitive's axis along its z where it has one).
    pub pose: Isometry3<f64>,
    /// The primitive.
    pub shape: VisualShape,
    /// RGB albedo (0..1).
    pub colour: [f32; 3],
}

impl TaskWorld {
    /// Every collider of the scene that is a box, ball, cylinder or capsule (the robot's
    /// links, the pads, the table, the objects), with the cameras' colours.
    pub fn visuals(&self, appearance: &crate::camera::Appearance) -> Vec<Visual> {
        use crate::convert::vec_from_rapier;
        let y_to_z = nalgebra::UnitQuaternion::from_axis_angle(
            &Vector3::x_axis(),
            -std::f64::consts::FRAC_PI_2,
        );
        let mut out = Vec::new();
        for (h, c) in self.sim.world().colliders.iter() {
            if c.is_sensor() {
                continue;
            }
            let pose = pose_from_rapier(c.position());
            let colour = appearance.albedo_of(h);
            let s = c.shape();
            let (pose, shape) = if let Some(b) = s.as_cuboid() {
                let e = vec_from_rapier(b.half_extents);
                (pose, VisualShape::Box([e.x, e.y, e.z]))
            } else if let Some(b) = s.as_ball() {
                (pose, VisualShape::Sphere(b.radius as f64))
            } else if let Some(cy) = s.as_cylinder() {
                // parry's cylinders run along y.
                (
                    pose * Isometry3::from_parts(nalgebra::Translation3::identity(), y_to_z),
                    VisualShape::Cylinder(cy.radius as f64, cy.half_height as f64),
                )
            } else if let Some(cap) = s.as_capsule() {
                let (a, b) = (
                    vec_from_rapier(cap.segment.a),
                    vec_from_rapier(cap.segment.b),
                );
                let axis = b - a;
                let rot = nalgebra::UnitQuaternion::rotation_between(&Vector3::z(), &axis)
                    .unwrap_or_else(|| {
                        nalgebra::UnitQuaternion::from_axis_angle(
                            &Vector3::x_axis(),
                            std::f64::consts::PI,
                        )
                    });
                (
                    pose * Isometry3::from_parts(((a + b) * 0.5).into(), rot),
                    VisualShape::Capsule(cap.radius as f64, 0.5 * axis.norm()),
                )
            } else {
                continue;
            };
            out.push(Visual {
                pose,
                shape,
                colour,
            });
        }
        out
    }
}
