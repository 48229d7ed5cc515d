//! [`Trajectory`]: one scripted grasp of one indentor, frame by frame, with both fingers'
//! contacts sampled at the same instants.

use nalgebra::Isometry3;
use sensor_models::Contact;
use serde::{Deserialize, Serialize};

/// The stages of the paper's grasp.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// The fingers close from a few millimetres outside the object to just touching it.
    Approach,
    /// The squeeze builds from zero to the target grasp force.
    Contact,
    /// The target force is held while the hand lifts slightly (shear).
    Stable,
    /// The squeeze ramps back to zero.
    Release,
    /// The fingers open back to their start.
    Withdraw,
}

/// What was drawn for one trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Randomization {
    /// Contact point: the indentor's offset from the pad centre along pad x and y (m).
    pub offset: [f64; 2],
    /// Rotation of the indentor about the grasp axis (rad).
    pub rotation: f64,
    /// Target grasp force per finger (N).
    pub grasp_force: f64,
    /// Pull of the hand during the stable grasp (m), as drawn from `lift_range`; a slipping
    /// trajectory pulls further (see `ProtocolConfig::pull`).
    pub lift: f64,
    /// Direction of the pull in the pad plane (rad): 0 lifts the hand (world up, the object
    /// dragging the pads toward their fingertips, pad +y), pi/2 pulls along pad +x.
    pub pull_angle: f64,
    /// The indentor's tilt: its angle (rad) and the direction (rad from pad x) of its axis in
    /// the pad plane.
    pub tilt: [f64; 2],
    /// How far past the friction limit the pull goes, as a fraction of the pull at the limit
    /// (0: the grasp holds in the stable phase).
    pub slip_excess: f64,
    /// The hand's twist about the grasp axis in the stable phase (rad; positive about world
    /// +y, from the left pad toward the right).
    #[serde(default)]
    pub twist: f64,
}

impl Randomization {
    /// Whether the stable phase's pull exceeds the friction limit (the pads slide).
    pub fn slips(&self) -> bool {
        self.slip_excess > 0.0
    }
}

/// One sampled instant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Frame {
    /// Frame index within the trajectory.
    pub index: usize,
    /// Time since the start (s).
    pub time: f64,
    /// Stage of the grasp.
    pub phase: Phase,
    /// Distance between the two pad surfaces along the grasp axis (m).
    pub opening: f64,
    /// Commanded squeezing force per finger (N): 0 while position-controlled.
    pub grasp_force: f64,
    /// Measured pull of the hand from its start along the drawn pull direction (m).
    pub lift: f64,
    /// The indentor's body frame in the world.
    pub indentor_pose: Isometry3<f64>,
    /// The left and right pad frames in the world.
    pub pad_poses: [Isometry3<f64>; 2],
    /// The left and right pads' contacts, each in its own pad frame.
    pub contacts: [Contact; 2],
}

/// One grasp of one indentor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// Episode index (with the config seed, it fixes every random draw).
    pub episode: u64,
    /// The config seed.
    pub seed: u64,
    /// The indentor's name.
    pub indentor: String,
    /// What was drawn for this episode.
    pub randomization: Randomization,
    /// The frames, in time order.
    pub frames: Vec<Frame>,
}

impl Trajectory {
    /// The frames of one phase.
    pub fn phase(&self, phase: Phase) -> impl Iterator<Item = &Frame> {
        self.frames.iter().filter(move |f| f.phase == phase)
    }
}
