//! The policy stage's manipulation tasks (the paper's Section 4.4 and Appendix D) in
//! simulation: the Panda on a table ([`TaskWorld`]), each task's seeded scene, success
//! predicate and time limit ([`Episode`]), and its scripted expert ([`Expert`]).
//!
//! Every task starts the same way: the hand at the ready pose, open, and the task's object
//! on the table at a seeded pose. The expert knows the scene (privileged state) only as well
//! as a camera-based pose estimate would: object positions carry a seeded estimation error
//! ([`Setup::estimate`]), fixture heights are known only nominally. Touch is what corrects
//! that: the expert with tactile feedback reads the pads' imprints ([`touch::Imprint`]); the
//! same expert without it trusts the estimate. What each task asks of touch:
//!
//! - `pick_and_place` (`pick_and_place_ood`: the same with a white object where training used
//!   black ones): place the object in a target zone to within [`PickPlaceConfig::zone_radius`];
//!   the estimate's error along the pads becomes the object's offset in the grasp, which the
//!   imprint's centroid measures and the placement corrects.
//! - `insertion`: a square peg into a socket with [`InsertionConfig::clearance`] per side; the
//!   imprint's centroid gives the peg's offset in the grasp, a jam shows as the pads' shear
//!   along the peg, and the expert backs off and spirals.
//! - `wiping`: wipe a marked region of a board whose height is known only nominally, keeping
//!   the normal force in a band; the pads' shear along the eraser is that force.
//! - `reorientation`: turn a bar in the grasp by a target angle: held near one end, it pivots
//!   under its own weight once the grip is eased (gravity-assisted pivoting); the imprint's
//!   edge gives its angle in the pad plane, and the expert grips again when it is reached.
//!   Without touch the grip is eased on a schedule calibrated for the mean bar.

mod expert;
pub mod motion;
mod scenes;
pub mod touch;
mod world;

use serde::{Deserialize, Serialize};

use crate::error::SimError;

pub use expert::Expert;
pub use scenes::{Episode, Setup};
pub use world::{Cameras, PadTouch, TABLE_COLOUR, TaskObject, TaskWorld, Visual, VisualShape};

/// Episode ids of demonstrations are below this; closed-loop rollouts number theirs from it,
/// so a rollout never replays a demonstration's scene (episode seeds are
/// `episode_seed(seed, id)`).
pub const ROLLOUT_EPISODE_BASE: u64 = 1 << 32;

/// The tasks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TaskKind {
    /// Grasp a black object and place it in a target zone.
    PickAndPlace,
    /// The same with a white object (colour is all that changes).
    PickAndPlaceOod,
    /// A square peg into a socket with sub-millimetre clearance.
    Insertion,
    /// Wipe a marked region of a board within a normal-force band.
    Wiping,
    /// Turn a bar in the grasp by a target angle (gravity-assisted pivoting).
    Reorientation,
}

impl TaskKind {
    /// Every task built.
    pub const ALL: [TaskKind; 5] = [
        TaskKind::PickAndPlace,
        TaskKind::PickAndPlaceOod,
        TaskKind::Insertion,
        TaskKind::Wiping,
        TaskKind::Reorientation,
    ];

    /// Its name in presets and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            TaskKind::PickAndPlace => "pick_and_place",
            TaskKind::PickAndPlaceOod => "pick_and_place_ood",
            TaskKind::Insertion => "insertion",
            TaskKind::Wiping => "wiping",
            TaskKind::Reorientation => "reorientation",
        }
    }

    /// The task named `name`; the error lists the known ones.
    pub fn parse(name: &str) -> Result<Self, SimError> {
        Self::ALL
            .into_iter()
            .find(|t| t.name() == name)
            .ok_or_else(|| {
                let known: Vec<&str> = Self::ALL.iter().map(|t| t.name()).collect();
                SimError::config(
                    "task",
                    format!("one of {}, got \"{name}\"", known.join(", ")),
                )
            })
    }
}

impl std::fmt::Display for TaskKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// `[tasks.pick_and_place]` (also the OOD setting's).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PickPlaceConfig {
    /// Episode time limit (s) (default: 12).
    pub time_limit_s: f64,
    /// Standard deviation of the object position estimate's error, per horizontal axis (m)
    /// (default: 0.008).
    pub estimate_noise: f64,
    /// Radius of the target zone the object's centre must end in (m) (default: 0.006).
    pub zone_radius: f64,
}

impl Default for PickPlaceConfig {
    fn default() -> Self {
        Self {
            time_limit_s: 12.0,
            estimate_noise: 0.008,
            zone_radius: 0.006,
        }
    }
}

/// `[tasks.insertion]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InsertionConfig {
    /// Episode time limit (s) (default: 16).
    pub time_limit_s: f64,
    /// Standard deviation of the peg position estimate's error, per horizontal axis (m)
    /// (default: 0.003).
    pub estimate_noise: f64,
    /// Gap between peg and socket wall on each side (m) (default: 0.0003).
    pub clearance: f64,
    /// Depth the peg's bottom must reach below the socket's rim (m) (default: 0.012).
    pub depth: f64,
}

impl Default for InsertionConfig {
    fn default() -> Self {
        Self {
            time_limit_s: 16.0,
            estimate_noise: 0.003,
            clearance: 0.0003,
            depth: 0.012,
        }
    }
}

/// `[tasks.wiping]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WipingConfig {
    /// Episode time limit (s) (default: 20).
    pub time_limit_s: f64,
    /// The board's top is at its nominal height plus a uniform draw within +- this (m)
    /// (default: 0.01); the expert knows only the nominal height.
    pub height_uncertainty: f64,
    /// The normal-force band a wiped cell counts in (N) (default: 2 to 8).
    pub force_band: [f64; 2],
    /// Covered fraction of the marked region for success (default: 0.8).
    pub coverage: f64,
}

impl Default for WipingConfig {
    fn default() -> Self {
        Self {
            time_limit_s: 20.0,
            height_uncertainty: 0.01,
            force_band: [2.0, 8.0],
            coverage: 0.8,
        }
    }
}

/// `[tasks.reorientation]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReorientationConfig {
    /// Episode time limit (s) (default: 16).
    pub time_limit_s: f64,
    /// Standard deviation of the bar position estimate's error, per horizontal axis (m)
    /// (default: 0.008): it moves the grasp along the bar, so the bar's weight acts at an
    /// unknown lever.
    pub estimate_noise: f64,
    /// The rotation in the grasp to reach (degrees) (default: 40).
    pub target_deg: f64,
    /// Success within this of the target (degrees) (default: 6).
    pub tolerance_deg: f64,
    /// The expert without touch eases the grip, over 40 control steps, to this much below the
    /// bar's held width (m; negative: a hair wider) (default: 0) ...
    pub open_loop_ease: f64,
    /// ... and grips again after this many control steps of easing (default: 200). Both are
    /// the best schedule of a grid (ease -150 to 60 um, 100 to 250 steps) over episodes 0-9
    /// of seed 99, apart from every seed a success rate is measured on
    /// (`search_the_best_open_loop_reorientation`): the strongest expert without touch of
    /// that family, 4/10 there.
    pub open_loop_steps: u32,
}

impl Default for ReorientationConfig {
    fn default() -> Self {
        Self {
            time_limit_s: 16.0,
            estimate_noise: 0.008,
            target_deg: 40.0,
            tolerance_deg: 6.0,
            open_loop_ease: 0.0,
            open_loop_steps: 200,
        }
    }
}

/// `[tasks]`: the arm and every task's section.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TasksConfig {
    /// The arm's controller and physics.
    pub arm: crate::arm::ArmConfig,
    /// Pick-and-place and its OOD colour setting.
    pub pick_and_place: PickPlaceConfig,
    /// Peg insertion.
    pub insertion: InsertionConfig,
    /// Wiping.
    pub wiping: WipingConfig,
    /// Reorientation.
    pub reorientation: ReorientationConfig,
}

impl TasksConfig {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), SimError> {
        self.arm.validate()?;
        let pos = |name: &str, v: f64| {
            if v > 0.0 && v.is_finite() {
                Ok(())
            } else {
                Err(SimError::config(
                    format!("tasks.{name}"),
                    format!("a positive finite value, got {v}"),
                ))
            }
        };
        let p = &self.pick_and_place;
        pos("pick_and_place.time_limit_s", p.time_limit_s)?;
        pos("pick_and_place.estimate_noise", p.estimate_noise + 1e-12)?;
        pos("pick_and_place.zone_radius", p.zone_radius)?;
        let i = &self.insertion;
        pos("insertion.time_limit_s", i.time_limit_s)?;
        pos("insertion.estimate_noise", i.estimate_noise + 1e-12)?;
        pos("insertion.clearance", i.clearance)?;
        pos("insertion.depth", i.depth)?;
        if i.depth > 0.02 {
            return Err(SimError::config(
                "tasks.insertion.depth",
                format!("at most the socket's 0.02 m, got {}", i.depth),
            ));
        }
        let w = &self.wiping;
        pos("wiping.time_limit_s", w.time_limit_s)?;
        pos("wiping.height_uncertainty", w.height_uncertainty + 1e-12)?;
        if !(w.force_band[0] >= 0.0 && w.force_band[1] > w.force_band[0]) {
            return Err(SimError::config(
                "tasks.wiping.force_band",
                format!(
                    "[low, high] with 0 <= low < high (N), got {:?}",
                    w.force_band
                ),
            ));
        }
        if !(w.coverage > 0.0 && w.coverage <= 1.0) {
            return Err(SimError::config(
                "tasks.wiping.coverage",
                format!("a fraction in (0, 1], got {}", w.coverage),
            ));
        }
        let r = &self.reorientation;
        pos("reorientation.time_limit_s", r.time_limit_s)?;
        pos("reorientation.estimate_noise", r.estimate_noise + 1e-12)?;
        pos("reorientation.tolerance_deg", r.tolerance_deg)?;
        if !r.open_loop_ease.is_finite() || r.open_loop_ease.abs() >= 1e-3 {
            return Err(SimError::config(
                "tasks.reorientation.open_loop_ease",
                format!("within +-0.001 m, got {}", r.open_loop_ease),
            ));
        }
        if r.open_loop_steps < 40 {
            return Err(SimError::config(
                "tasks.reorientation.open_loop_steps",
                format!(
                    "at least the 40 steps of the ramp, got {}",
                    r.open_loop_steps
                ),
            ));
        }
        if !(r.target_deg > 0.0 && r.target_deg < 80.0) {
            return Err(SimError::config(
                "tasks.reorientation.target_deg",
                format!("an angle in (0, 80) degrees, got {}", r.target_deg),
            ));
        }
        Ok(())
    }

    /// The time limit of `task` (s).
    pub fn time_limit(&self, task: TaskKind) -> f64 {
        match task {
            TaskKind::PickAndPlace | TaskKind::PickAndPlaceOod => self.pick_and_place.time_limit_s,
            TaskKind::Insertion => self.insertion.time_limit_s,
            TaskKind::Wiping => self.wiping.time_limit_s,
            TaskKind::Reorientation => self.reorientation.time_limit_s,
        }
    }
}
