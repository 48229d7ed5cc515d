//! [`Mover`]: how the scripted experts move the hand: a commanded TCP pose moved toward a goal
//! at bounded linear and angular speed, one control step at a time, turned into joint targets
//! by damped-least-squares inverse kinematics seeded with the previous targets.
//!
//! The commanded pose, not the measured one, is what moves: a servo's lag never feeds back
//! into the plan, as with a teleoperator's leader arm.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use crate::arm::{ARM_DOF, ArmAction, ArmKinematics, CONTROL_HZ, EndEffector, IkParams};

/// The top-down grasp orientation with the hand's closing axis (hand y) at `yaw` (rad) from
/// world y, hand z (the approach) along world -z.
pub fn top_down(yaw: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw)
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
}

/// A commanded TCP pose and gripper opening, and the joint targets that realise them.
#[derive(Debug, Clone)]
pub struct Mover {
    kin: ArmKinematics,
    ik: IkParams,
    /// The commanded TCP pose (world = base frame).
    pose: Isometry3<f64>,
    /// The joint targets realising it.
    q: [f64; ARM_DOF],
    /// The commanded opening (m).
    pub gripper: f64,
}

impl Mover {
    /// Starts at joint configuration `q` and opening `gripper`.
    pub fn new(kin: &ArmKinematics, q: [f64; ARM_DOF], gripper: f64) -> Self {
        let ik = IkParams {
            max_iters: 50,
            ..IkParams::default()
        };
        Self {
            pose: kin.fk(&q, EndEffector::Tcp),
            kin: kin.clone(),
            ik,
            q,
            gripper,
        }
    }

    /// The commanded TCP pose.
    pub fn pose(&self) -> Isometry3<f64> {
        self.pose
    }

    /// The current joint targets.
    pub fn q(&self) -> [f64; ARM_DOF] {
        self.q
    }

    /// The action of the current command.
    pub fn action(&self) -> ArmAction {
        ArmAction {
            q_target: self.q,
            gripper: self.gripper,
        }
    }

    /// Moves the commanded pose one control step toward `goal`, at most `speed` m/s and
    /// `turn` rad/s; returns whether it has arrived (within 0.1 mm and 1 mrad).
    pub fn toward(&mut self, goal: &Isometry3<f64>, speed: f64, turn: f64) -> bool {
        let dt = 1.0 / CONTROL_HZ;
        let d = goal.translation.vector - self.pose.translation.vector;
        let dist = d.norm();
        let step = (speed * dt).min(dist);
        let pos = if dist > 0.0 {
            self.pose.translation.vector + d * (step / dist)
        } else {
            goal.translation.vector
        };
        let angle = self.pose.rotation.angle_to(&goal.rotation);
        let frac = if angle > 0.0 {
            ((turn * dt) / angle).min(1.0)
        } else {
            1.0
        };
        let rot = self
            .pose
            .rotation
            .try_slerp(&goal.rotation, frac, 1e-9)
            .unwrap_or(goal.rotation);
        self.set(Isometry3::from_parts(Translation3::from(pos), rot));
        dist - step < 1e-4 && angle * (1.0 - frac) < 1e-3
    }

    /// Moves the commanded pose by `delta` (m, world) at once (for small corrections).
    pub fn shift(&mut self, delta: &Vector3<f64>) {
        let mut p = self.pose;
        p.translation.vector += delta;
        self.set(p);
    }

    /// Commands `pose`: the joint targets become the inverse kinematics' best configuration
    /// from the previous targets (within the limits even where the pose is out of reach).
    pub fn set(&mut self, pose: Isometry3<f64>) {
        self.q = match self.kin.ik(&pose, EndEffector::Tcp, &self.q, &self.ik) {
            Ok(s) => s.q,
            Err(e) => e.best.q,
        };
        self.pose = pose;
    }
}
