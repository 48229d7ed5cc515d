//! The grasp simulation: a rapier world with a URDF parallel-jaw gripper (the Franka Hand with
//! a sensor pad on each fingertip) and one of the paper's ten indentors, driven through the
//! paper's scripted grasp (approach, contact, stable grasp with a small lift, release,
//! withdraw), sampled as one [`sensor_models::Contact`] per finger per frame.
//!
//! This crate owns the rigid-body physics: loading the gripper (urdf-rs) and the indentor
//! catalogue (TOML), building the world (rapier multibody fingers with force-limited servos and
//! a mimic coupling, a compliant fixture for the object), the grasp protocol and its seeded
//! randomization, and reading the pad contacts (normal force, shear, slip) out of the solver.
//! It must not know how a sensor turns a contact into a signal (that is `sensor_models`, fed
//! only through `Contact`), nor about datasets or learning. Its public API speaks f64
//! nalgebra; rapier types appear only where a caller names what rapier holds (the cameras
//! render a world and colour its colliders by handle).
//!
//! The policy stage's world lives here too: the Franka Panda ([`arm`]), the manipulation tasks
//! with their scripted experts ([`task`]) and the RGB cameras ([`camera`]).
//!
//! Read [`Simulator`] and [`simulate_trajectory`] first, then [`Trajectory`] and
//! [`ProtocolConfig`]; for the policy stage, [`task::Episode`] and [`task::Expert`].

#![warn(missing_docs)]

pub mod arm;
pub mod camera;
mod convert;
pub mod error;
pub mod gripper;
pub mod indentor;
pub mod pad_contact;
pub mod protocol;
pub mod scene;
pub mod task;
pub mod trajectory;
pub mod urdf;

pub use error::SimError;
pub use gripper::{Gripper, Side};
pub use indentor::{ContactClass, Indentor, IndentorCatalogue};
pub use pad_contact::{CONTACT_FORCE_EPS, SLIDING_RATIO};
pub use protocol::{
    PhaseFrames, ProtocolConfig, Simulator, episode_seed, finger_noise_seed, simulate_trajectory,
    splitmix64,
};
pub use scene::{PhysicsConfig, world_from_grasp};
pub use trajectory::{Frame, Phase, Randomization, Trajectory};
pub use urdf::{GripperModel, PadNames};
