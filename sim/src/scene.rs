//! [`PhysicsConfig`] and the grasp scene: one rapier world holding the gripper and one
//! indentor on its fixture.
//!
//! World frame: the grasp frame at the start, turned so that world x is the left pad's x, world
//! y the grasp axis (from the left pad toward the right) and world z up (the fingers point
//! down, pad y = world -z). Gravity acts along -z.
//!
//! The fixture holds the indentor as a lab clamp on a compliant post would: it slides freely
//! along the grasp axis, so the two fingers' normal forces balance (equal and opposite, as
//! when a free object is squeezed); along the vertical it sits on a spring preloaded with its
//! weight, so a small lift of the hand during the stable grasp loads the pads tangentially
//! (real shear, up to sliding); its rotations are locked (rapier's locked axes, exact) and its
//! remaining horizontal translation by the fixture joint.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rapier3d::prelude::*;
use serde::{Deserialize, Serialize};

use crate::convert::{pose_from_rapier, pose_to_rapier};
use crate::error::SimError;
use crate::gripper::{Gripper, GripperInWorld, GripperParams};
use crate::indentor::Indentor;

/// The physical parameters of the grasp scene. Every field has a default (serde `default`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PhysicsConfig {
    /// Largest time step (s) (default: 1/600). The step used is the largest that fits a whole
    /// number of times into one frame period.
    pub dt: f64,
    /// Solver substeps per step: rapier's `num_solver_iterations` (default: 4).
    pub substeps: usize,
    /// Gravity along world -z (m/s^2) (default: 9.81).
    pub gravity: f64,
    /// Coulomb friction coefficient between pad skin and indentor (default:
    /// `sensor_models::DEFAULT_FRICTION`, 0.8, silicone or polyurethane skin on a printed PLA
    /// part). Every `Contact` carries it, so the sensor models' sliding traction uses it too.
    pub friction: f64,
    /// Stiffness of each of the fixture's two springs in the pad plane, vertical and
    /// horizontal (N/m) (default: 1000). With the default pull range (0-1.5 mm) this puts up
    /// to 1.5 N of shear on the two pads together: below the friction limit at most forces,
    /// sliding at the lightest grasps.
    pub fixture_stiffness: f64,
    /// Damping ratio of the fixture's springs (default: 1, critical).
    pub fixture_damping_ratio: f64,
    /// Finger servo stiffness (N/m) (default: 20000). High enough that the force limit, not
    /// the position error, sets the grasp force once the fingers close on the object.
    pub finger_stiffness: f64,
    /// Finger servo damping (N s/m) (default: 50).
    pub finger_damping: f64,
    /// Arm (lift) servo stiffness (N/m) (default: 200000): the lift is followed to ~10 um
    /// under the pads' shear.
    pub arm_stiffness: f64,
    /// Arm servo damping (N s/m) (default: 800).
    pub arm_damping: f64,
    /// Natural frequency of rapier's contact constraint (Hz) (default: 300). Rigid contacts are
    /// springs in rapier; this keeps their interpenetration to a fraction of a millimetre
    /// (it is not the gel's indentation, which the sensor models compute).
    pub contact_frequency: f64,
    /// Damping ratio of rapier's contact constraint (default: 5).
    pub contact_damping_ratio: f64,
    /// rapier's length unit (m) (default: 0.01): scales its tolerances (allowed penetration
    /// 0.05 mm, contact prediction 0.2 mm) to gripper size.
    pub length_unit: f64,
    /// In-plane shear stiffness of each pad's skin under the contact (N/m), where the scene is
    /// not told each pad's own (the paired dataset gives each pad its sensor's,
    /// `sensor_models::skin_shear_stiffness`) (default: 5000: a soft elastomer skin whose surface moves ~0.15 mm under the largest default shear,
    /// 0.75 N). It makes the split of a tangential load between the two pads determinate
    /// (equal for equal pads; rapier's friction leaves a few micrometres of unequal micro-slip,
    /// which a stiffer skin turns into a larger force imbalance: ~4 % here, 13 % at 20000).
    pub skin_stiffness: f64,
    /// Torsional stiffness of each pad's skin about the pad normal under the contact
    /// (N m/rad), where the scene is not told each pad's own (the paired dataset gives each
    /// pad its sensor's, `sensor_models::shear::skin`) (default: 0.0465: a half-space's
    /// `16 G a^3 / 3` at a 3 mm contact, with the shear modulus that gives the default
    /// `skin_stiffness` by Mindlin's `8 G a / (2 - nu)`, nu = 0.45: G = 0.32 MPa).
    pub skin_torsional_stiffness: f64,
    /// Damping ratio of the skin's shear (default: 1).
    pub skin_damping_ratio: f64,
    /// Largest velocity (m/s) at which rapier pushes penetrating bodies apart (default: 1).
    /// Soft contacts hold a load through this correction: capped too low (rapier's default is
    /// 3 length units per second, 0.03 m/s here) a squeeze of more than a few newtons creeps
    /// into the pad instead of resting on it.
    pub max_corrective_velocity: f64,
}

impl Default for PhysicsConfig {
    fn default() -> Self {
        Self {
            dt: 1.0 / 600.0,
            substeps: 4,
            gravity: 9.81,
            friction: sensor_models::DEFAULT_FRICTION,
            fixture_stiffness: 1000.0,
            fixture_damping_ratio: 1.0,
            finger_stiffness: 2.0e4,
            finger_damping: 50.0,
            arm_stiffness: 2.0e5,
            arm_damping: 800.0,
            contact_frequency: 300.0,
            contact_damping_ratio: 5.0,
            length_unit: 0.01,
            skin_stiffness: 5.0e3,
            skin_torsional_stiffness: 0.0465,
            skin_damping_ratio: 1.0,
            max_corrective_velocity: 1.0,
        }
    }
}

impl PhysicsConfig {
    /// An empty rapier world with these physics (z up, gravity along -z) stepping by `dt`
    /// (s): the one place integration parameters are set, for the grasp scene and the arm.
    pub(crate) fn world(&self, dt: f64) -> PhysicsWorld {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -self.gravity as f32);
        let p = &mut world.integration_parameters;
        p.dt = dt as f32;
        p.num_solver_iterations = self.substeps;
        p.length_unit = self.length_unit as f32;
        p.normalized_max_corrective_velocity =
            (self.max_corrective_velocity / self.length_unit) as f32;
        // Stale recycled contacts misreport geometry (docs/crate-notes.md, rapier): always
        // recompute.
        p.contact_recycling = false;
        p.contact_softness = SpringCoefficients::new(
            self.contact_frequency as f32,
            self.contact_damping_ratio as f32,
        );
        p.static_contact_softness = p.contact_softness;
        world
    }

    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), SimError> {
        let positive = |name: &str, v: f64, unit: &str| {
            if v > 0.0 && v.is_finite() {
                Ok(())
            } else {
                Err(SimError::config(
                    format!("physics.{name}"),
                    format!("a positive value in {unit}, got {v}"),
                ))
            }
        };
        positive("dt", self.dt, "s")?;
        if self.dt > 0.01 {
            return Err(SimError::config(
                "physics.dt",
                format!("at most 0.01 s for a stable grasp, got {}", self.dt),
            ));
        }
        if !(1..=64).contains(&self.substeps) {
            return Err(SimError::config(
                "physics.substeps",
                format!("1 to 64, got {}", self.substeps),
            ));
        }
        if !(self.gravity >= 0.0 && self.gravity.is_finite()) {
            return Err(SimError::config(
                "physics.gravity",
                format!("a value >= 0 in m/s^2, got {}", self.gravity),
            ));
        }
        positive("friction", self.friction, "(dimensionless)")?;
        positive("fixture_stiffness", self.fixture_stiffness, "N/m")?;
        positive(
            "fixture_damping_ratio",
            self.fixture_damping_ratio,
            "(dimensionless)",
        )?;
        positive("finger_stiffness", self.finger_stiffness, "N/m")?;
        positive("finger_damping", self.finger_damping, "N s/m")?;
        positive("arm_stiffness", self.arm_stiffness, "N/m")?;
        positive("arm_damping", self.arm_damping, "N s/m")?;
        positive("contact_frequency", self.contact_frequency, "Hz")?;
        positive(
            "contact_damping_ratio",
            self.contact_damping_ratio,
            "(dimensionless)",
        )?;
        positive("length_unit", self.length_unit, "m")?;
        positive("skin_stiffness", self.skin_stiffness, "N/m")?;
        positive(
            "skin_torsional_stiffness",
            self.skin_torsional_stiffness,
            "N m/rad",
        )?;
        positive(
            "skin_damping_ratio",
            self.skin_damping_ratio,
            "(dimensionless)",
        )?;
        positive(
            "max_corrective_velocity",
            self.max_corrective_velocity,
            "m/s",
        )?;

        Ok(())
    }

    pub(crate) fn servo(&self) -> GripperParams {
        GripperParams {
            skin_stiffness: [self.skin_stiffness; 2],
            skin_damping_ratio: self.skin_damping_ratio,
            finger_stiffness: self.finger_stiffness,
            finger_damping: self.finger_damping,
            arm_stiffness: self.arm_stiffness,
            arm_damping: self.arm_damping,
        }
    }
}

/// The world pose of the start grasp frame: world x = pad x, world y = the grasp axis
/// (pad z), world z = up = -pad y.
pub fn world_from_grasp() -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), -std::f64::consts::FRAC_PI_2),
    )
}

/// One grasp world: the gripper, one indentor on its fixture.
pub(crate) struct Scene {
    pub world: PhysicsWorld,
    pub gripper: GripperInWorld,
    pub indentor: RigidBodyHandle,
    pub indentor_collider: ColliderHandle,
    pub servo: GripperParams,
}

impl Scene {
    /// Builds the scene with the grip at `q_start` and the indentor's body frame at `placement`
    /// in the grasp frame; steps of `dt` (s); the left and right pad skins of shear stiffness
    /// `skins` (N/m); the arm pulling the hand along `pull_axis` (grasp frame, unit, in the
    /// pad plane).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        gripper: &Gripper,
        indentor: &Indentor,
        placement: &Isometry3<f64>,
        q_start: f64,
        cfg: &PhysicsConfig,
        dt: f64,
        skins: [f64; 2],
        pull_axis: &Vector3<f64>,
    ) -> Result<Self, SimError> {
        let mut world = cfg.world(dt);

        let servo = GripperParams {
            skin_stiffness: skins,
            ..cfg.servo()
        };
        let world_grasp = world_from_grasp();
        let base = world_grasp * gripper.grasp_frame(q_start).inverse();
        let gripper_in_world = gripper.insert(
            &mut world,
            &base,
            &(world_grasp.rotation * pull_axis),
            q_start,
            &servo,
            cfg.friction,
        )?;

        // The indentor, its rotations locked on the body. (Its world-x translation is locked by
        // the fixture joint below: locking it on the body too made rapier's multibody contact
        // solve push the right pad's skin sideways in proportion to the squeeze, 0.096 N per N
        // at 4 substeps, a solver artifact a joint lock does not have.)
        let pose = world_grasp * placement;
        let m = indentor.mass;
        let r = indentor.shape.bounding_radius();
        let inertia = (0.4 * m * r * r) as f32;
        let body = RigidBodyBuilder::dynamic()
            .pose(pose_to_rapier(&pose))
            .additional_mass_properties(MassProperties::new(
                Vector::ZERO,
                m as f32,
                Vector::splat(inertia),
            ))
            .locked_axes(LockedAxes::ROTATION_LOCKED)
            .can_sleep(false);
        let body = world.insert_body(body);
        let collider = world.insert_collider(
            indentor.collider()?.friction(cfg.friction as f32),
            Some(body),
        );

        // Its fixture: free along the grasp axis (y), a spring along each direction of the pad
        // plane (x and z, the vertical one preloaded so that it carries the weight at `pose`),
        // so a pull of the hand in any direction of the pad plane loads the pads tangentially.
        let anchor = world.insert_body(RigidBodyBuilder::fixed().pose(pose_to_rapier(
            &Isometry3::from_parts(pose.translation, UnitQuaternion::identity()),
        )));
        let k = cfg.fixture_stiffness;
        let damping = 2.0 * cfg.fixture_damping_ratio * (k * m).sqrt();
        let mut spring: GenericJoint = GenericJointBuilder::new(JointAxesMask::empty())
            .motor_model(JointAxis::LinX, MotorModel::ForceBased)
            .motor_position(JointAxis::LinX, 0.0, k as f32, damping as f32)
            .motor_model(JointAxis::LinZ, MotorModel::ForceBased)
            .motor_position(
                JointAxis::LinZ,
                (m * cfg.gravity / k) as f32,
                k as f32,
                damping as f32,
            )
            .contacts_enabled(false)
            .build();
        spring.local_frame2 = pose_to_rapier(&Isometry3::from_parts(
            Translation3::identity(),
            pose.rotation.inverse(),
        ));
        world.insert_impulse_joint(anchor, body, spring);

        Ok(Self {
            world,
            gripper: gripper_in_world,
            indentor: body,
            indentor_collider: collider,
            servo,
        })
    }

    /// Advances one step.
    pub fn step(&mut self) {
        self.world.step();
    }

    /// The indentor's world pose.
    pub fn indentor_pose(&self) -> Isometry3<f64> {
        pose_from_rapier(self.world.bodies[self.indentor].position())
    }

    /// The step length (s).
    pub fn dt(&self) -> f64 {
        self.world.integration_parameters.dt as f64
    }
}
