//! The paper's scripted grasp: [`ProtocolConfig`], the per-episode [`Randomization`], and
//! [`simulate_trajectory`], which runs one grasp and samples both fingers' contacts.
//!
//! Timeline (frames at `frame_rate`, the phases back to back, quasi-static throughout):
//! - approach: position control closes the fingers from `approach_gap` outside the object to
//!   just touching it (a cosine ramp, at rest at both ends);
//! - contact: the fingers are commanded fully closed with a force limit that ramps from 0 to
//!   the target grasp force, so the squeeze follows the commanded force;
//! - stable: the force is held, and the arm pulls the hand by the drawn distance along the
//!   drawn direction in the pad plane over the first 60 % of the phase (the fixture springs
//!   resist: shear on both pads, shared in proportion to their skins' shear stiffness); in a
//!   drawn `slip_fraction` of the trajectories the pull goes past what friction can hold, so
//!   the pads slide (gross slip) during the stable phase; over the same stretch the hand
//!   twists by the drawn angle about the line through the two contacts (torsion; see
//!   [`ProtocolConfig::twist_range`]), held to the end;
//! - release: the force limit ramps back to 0 (the held shear makes the object slide back);
//! - withdraw: position control opens the fingers back to the start in the first half.
//!
//! The indentor is placed rotated about the grasp axis and tilted by a small angle about an
//! axis in the pad plane, so flat faces meet the pads at a slight angle, as on a real rig.
//!
//! Seeds: episode `e` of config seed `s` draws from `ChaCha8Rng::seed_from_u64(splitmix64(s ^
//! splitmix64(e)))`, in the order offset x, offset y, rotation, grasp force, lift, pull
//! angle, tilt angle, tilt axis, slip (one uniform against `slip_fraction`), slip excess,
//! twist: every draw is made in every trajectory, so the same `(s, e)` always gives the same
//! trajectory, on any thread.

use std::f64::consts::PI;
use std::path::Path;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::error::{Kind, SimError};
use crate::gripper::{Gripper, Side};
use crate::indentor::{Indentor, IndentorCatalogue};
use crate::pad_contact::{ContactTracker, pad_force};
use crate::scene::{PhysicsConfig, Scene};
use crate::trajectory::{Frame, Phase, Randomization, Trajectory};
pub use sensor_models::shear::Skin;

/// How many frames each phase lasts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PhaseFrames {
    /// Approach (default: 10).
    pub approach: usize,
    /// Contact: the squeeze builds (default: 10).
    pub contact: usize,
    /// Stable grasp, with the lift (default: 20).
    pub stable: usize,
    /// Release (default: 8).
    pub release: usize,
    /// Withdraw (default: 6).
    pub withdraw: usize,
}

impl Default for PhaseFrames {
    fn default() -> Self {
        Self {
            approach: 10,
            contact: 10,
            stable: 20,
            release: 8,
            withdraw: 6,
        }
    }
}

impl PhaseFrames {
    /// Frames per trajectory (default: 54).
    pub fn total(&self) -> usize {
        self.approach + self.contact + self.stable + self.release + self.withdraw
    }

    /// The phase of frame `k`.
    pub fn phase_of(&self, k: usize) -> Phase {
        let b = self.bounds();
        match k {
            k if k < b[0] => Phase::Approach,
            k if k < b[1] => Phase::Contact,
            k if k < b[2] => Phase::Stable,
            k if k < b[3] => Phase::Release,
            _ => Phase::Withdraw,
        }
    }

    /// First frame of contact, stable, release and withdraw.
    fn bounds(&self) -> [usize; 4] {
        let c = self.approach;
        let s = c + self.contact;
        let r = s + self.stable;
        [c, s, r, r + self.release]
    }
}

/// The grasp protocol and its randomization. Every field has a default (serde `default`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ProtocolConfig {
    /// Frame rate at which both fingers' contacts are sampled (Hz) (default: 30).
    pub frame_rate: f64,
    /// Frames per phase (default: 10 + 10 + 20 + 8 + 6 = 54).
    pub phases: PhaseFrames,
    /// Gap between each pad and the object at the start (m) (default: 0.003).
    pub approach_gap: f64,
    /// Half-range of the contact point's offset from the pad centre along pad x and y (m)
    /// (default: [0.006, 0.006], uniform).
    pub offset_range: [f64; 2],
    /// Half-range of the rotation about the grasp axis (rad) (default: 20 degrees, uniform).
    pub rotation_range: f64,
    /// Range of the target grasp force per finger (N) (default: [1, 8], uniform).
    pub force_range: [f64; 2],
    /// Range of the hand's pull during the stable grasp (m) (default: [0, 0.0015], uniform):
    /// below the friction limit at most forces, sliding at the lightest grasps.
    pub lift_range: [f64; 2],
    /// Range of the pull's direction in the pad plane (rad) (default: [-pi, pi], uniform):
    /// 0 lifts the hand straight up (the object drags the pads toward the fingertips, pad +y),
    /// pi/2 pulls it along pad +x.
    pub pull_angle_range: [f64; 2],
    /// Range of the indentor's tilt about an axis in the pad plane (rad) (default: 1 to 2
    /// degrees, uniform; the axis's direction uniform): a rig never presses a flat face
    /// exactly parallel to the pad. [0, 0] places every indentor square to the pads.
    pub tilt_range: [f64; 2],
    /// Fraction of trajectories whose pull exceeds what friction holds, so that the pads
    /// slide during the stable phase (default: 0.25, an assumption: the paper does not say
    /// how often its grasps slipped).
    pub slip_fraction: f64,
    /// In a slipping trajectory, how far past the friction limit the pull goes, as a
    /// fraction of the pull at the limit (default: [0.05, 0.3], uniform): the object slides
    /// about this fraction of `2 mu F / k_fixture` on the pads.
    pub slip_excess: [f64; 2],
    /// Half-range of the hand's twist about the grasp axis in the stable phase (rad)
    /// (default: 4 degrees, uniform; 0: no torsion). An assumption, as the paper does not
    /// say how much its grasps twisted: at 4 degrees the stiffer skins' moments (Daimon's
    /// and FlexiTac's, about 4 mN m) reach the torsional friction limit of light grasps
    /// (5.7 mN m at 4 N), so sticking, partial and gross torsional slip all occur. The
    /// fixture holds the object's rotation, so the indentor turns by the twist in each pad's
    /// frame and each pad carries its skin's torsional moment (`sensor_models::shear::skin`),
    /// spread over the contact up to what friction holds
    /// (`sensor_models::traction::traction_of`). About the line through the two contacts,
    /// it adds no shear. rapier's contacts have no spin friction, so the moment is the
    /// skins', computed outside the solver (docs/grasp.md).
    pub twist_range: f64,
    /// The physics of the scene.
    pub physics: PhysicsConfig,
}

impl Default for ProtocolConfig {
    fn default() -> Self {
        Self {
            frame_rate: 30.0,
            phases: PhaseFrames::default(),
            approach_gap: 0.003,
            offset_range: [0.006, 0.006],
            rotation_range: 20f64.to_radians(),
            force_range: [1.0, 8.0],
            lift_range: [0.0, 0.0015],
            pull_angle_range: [-PI, PI],
            tilt_range: [1f64.to_radians(), 2f64.to_radians()],
            slip_fraction: 0.25,
            slip_excess: [0.05, 0.3],
            twist_range: 4f64.to_radians(),
            physics: PhysicsConfig::default(),
        }
    }
}

impl ProtocolConfig {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), SimError> {
        let err = |f: &str, e: String| Err(SimError::config(f, e));
        if !(self.frame_rate > 0.0 && self.frame_rate <= 1000.0) {
            return err(
                "frame_rate",
                format!("0 < Hz <= 1000, got {}", self.frame_rate),
            );
        }
        let p = &self.phases;
        for (name, n) in [
            ("approach", p.approach),
            ("contact", p.contact),
            ("stable", p.stable),
            ("release", p.release),
            ("withdraw", p.withdraw),
        ] {
            if n < 2 {
                return err(
                    &format!("phases.{name}"),
                    format!("at least 2 frames, got {n}"),
                );
            }
        }
        if !(self.approach_gap > 0.0 && self.approach_gap <= 0.02) {
            return err(
                "approach_gap",
                format!("0 < m <= 0.02, got {}", self.approach_gap),
            );
        }
        if !self.offset_range.iter().all(|v| (0.0..=0.02).contains(v)) {
            return err(
                "offset_range",
                format!(
                    "two half-ranges 0 <= m <= 0.02, got {:?}",
                    self.offset_range
                ),
            );
        }
        if !(0.0..=PI).contains(&self.rotation_range) {
            return err(
                "rotation_range",
                format!("a half-range 0 <= rad <= pi, got {}", self.rotation_range),
            );
        }
        let [f0, f1] = self.force_range;
        if !(f0 > 0.0 && f0 <= f1 && f1.is_finite()) {
            return err(
                "force_range",
                format!("0 < min <= max (N), got {:?}", self.force_range),
            );
        }
        let [l0, l1] = self.lift_range;
        if !(l0 >= 0.0 && l0 <= l1 && l1 <= 0.01) {
            return err(
                "lift_range",
                format!("0 <= min <= max <= 0.01 m, got {:?}", self.lift_range),
            );
        }
        let [a0, a1] = self.pull_angle_range;
        if !(a0 <= a1 && a0 >= -2.0 * PI && a1 <= 2.0 * PI) {
            return err(
                "pull_angle_range",
                format!(
                    "-2 pi <= min <= max <= 2 pi (rad), got {:?}",
                    self.pull_angle_range
                ),
            );
        }
        let [t0, t1] = self.tilt_range;
        if !(t0 >= 0.0 && t0 <= t1 && t1 <= 10f64.to_radians()) {
            return err(
                "tilt_range",
                format!(
                    "0 <= min <= max <= 10 degrees (in rad), got {:?}",
                    self.tilt_range
                ),
            );
        }
        if !(0.0..=1.0).contains(&self.slip_fraction) {
            return err(
                "slip_fraction",
                format!("0 <= fraction <= 1, got {}", self.slip_fraction),
            );
        }
        let [e0, e1] = self.slip_excess;
        if !(e0 > 0.0 && e0 <= e1 && e1 <= 2.0) {
            return err(
                "slip_excess",
                format!("0 < min <= max <= 2, got {:?}", self.slip_excess),
            );
        }
        if !(0.0..=10f64.to_radians()).contains(&self.twist_range) {
            return err(
                "twist_range",
                format!(
                    "a half-range 0 <= rad <= 10 degrees, got {}",
                    self.twist_range
                ),
            );
        }
        self.physics.validate()
    }

    /// Steps per frame and the step length (s): the largest step no longer than `physics.dt`
    /// that divides the frame period.
    pub fn step_timing(&self) -> (usize, f64) {
        let period = 1.0 / self.frame_rate;
        let n = (period / self.physics.dt - 1e-9).ceil().max(1.0) as usize;
        (n, period / n as f64)
    }

    /// The randomization of episode `episode` under config seed `seed`.
    pub fn draw(&self, seed: u64, episode: u64) -> Randomization {
        let mut rng = ChaCha8Rng::seed_from_u64(episode_seed(seed, episode));
        let mut uniform = |lo: f64, hi: f64| lo + (hi - lo) * rng.random::<f64>();
        let [ox, oy] = self.offset_range;
        let offset = [uniform(-ox, ox), uniform(-oy, oy)];
        let rotation = uniform(-self.rotation_range, self.rotation_range);
        let grasp_force = uniform(self.force_range[0], self.force_range[1]);
        let lift = uniform(self.lift_range[0], self.lift_range[1]);
        let pull_angle = uniform(self.pull_angle_range[0], self.pull_angle_range[1]);
        let tilt_angle = uniform(self.tilt_range[0], self.tilt_range[1]);
        let tilt_axis = uniform(-PI, PI);
        let slips = uniform(0.0, 1.0) < self.slip_fraction;
        let excess = uniform(self.slip_excess[0], self.slip_excess[1]);
        let twist = uniform(-self.twist_range, self.twist_range);
        Randomization {
            offset,
            rotation,
            grasp_force,
            lift,
            pull_angle,
            tilt: [tilt_angle, tilt_axis],
            slip_excess: if slips { excess } else { 0.0 },
            twist,
        }
    }

    /// How far the hand must pull to bring the grasp of `rand` to the friction limit (m): the
    /// fixture spring and the two skins (in parallel, `skins` in N/m) in series carry the
    /// whole friction limit `2 mu F` (both pads squeezed with F).
    pub fn pull_at_friction_limit(&self, rand: &Randomization, skins: [f64; 2]) -> f64 {
        let limit = 2.0 * self.physics.friction * rand.grasp_force;
        limit * (1.0 / self.physics.fixture_stiffness + 1.0 / (skins[0] + skins[1]))
    }

    /// The hand's pull (m) in the stable phase of `rand`: the drawn lift, or for a slipping
    /// trajectory `1 + slip_excess` times the pull at the friction limit.
    pub fn pull(&self, rand: &Randomization, skins: [f64; 2]) -> f64 {
        if rand.slip_excess > 0.0 {
            (1.0 + rand.slip_excess) * self.pull_at_friction_limit(rand, skins)
        } else {
            rand.lift
        }
    }
}

pub use sensor_models::seed::splitmix64;

/// The RNG seed of one episode: `splitmix64(seed ^ splitmix64(episode))`.
pub fn episode_seed(seed: u64, episode: u64) -> u64 {
    splitmix64(seed ^ splitmix64(episode))
}

/// The seed of the sensor noise of one finger (0 left, 1 right) in one episode:
/// `splitmix64(episode_seed(seed, episode) ^ (finger + 1))`. Every producer of observations
/// (the dataset generator, the grasp survey, the emulator, task demonstrations) draws a
/// finger's noise from `ChaCha8Rng::seed_from_u64` of this, and nothing else, so the same
/// (seed, episode, finger) gives the same noise everywhere.
pub fn finger_noise_seed(seed: u64, episode: u64, finger: usize) -> u64 {
    splitmix64(episode_seed(seed, episode) ^ (finger as u64 + 1))
}

/// The loaded assets: the gripper (its URDF parsed once) and the indentor catalogue. Plain
/// data, `Sync`: trajectories can be simulated from many threads, each in its own world.
#[derive(Debug, Clone)]
pub struct Simulator {
    gripper: Gripper,
    catalogue: IndentorCatalogue,
}

impl Simulator {
    /// Loads the gripper URDF and the indentor catalogue.
    pub fn load(gripper_urdf: &Path, indentors_toml: &Path) -> Result<Self, SimError> {
        Ok(Self::new(
            Gripper::load(gripper_urdf)?,
            IndentorCatalogue::load(indentors_toml)?,
        ))
    }

    /// From already loaded assets.
    pub fn new(gripper: Gripper, catalogue: IndentorCatalogue) -> Self {
        Self { gripper, catalogue }
    }

    /// The gripper.
    pub fn gripper(&self) -> &Gripper {
        &self.gripper
    }

    /// The indentor catalogue.
    pub fn catalogue(&self) -> &IndentorCatalogue {
        &self.catalogue
    }

    /// Simulates episode `episode` of the named indentor with both pad skins at
    /// `cfg.physics.skin_stiffness` and `skin_torsional_stiffness` (see
    /// [`simulate_trajectory`]).
    pub fn simulate(
        &self,
        indentor: &str,
        cfg: &ProtocolConfig,
        seed: u64,
        episode: u64,
    ) -> Result<Trajectory, SimError> {
        let s = Skin::new(
            cfg.physics.skin_stiffness,
            cfg.physics.skin_torsional_stiffness,
        );
        self.simulate_with_skins(indentor, cfg, seed, episode, [s, s])
    }

    /// Simulates episode `episode` of the named indentor with the left and right pad
    /// `skins` (their shear and torsional stiffness), each from the sensor mounted on that
    /// finger, so a stiffer skin carries the larger share of a tangential load, and its own
    /// moment under a twist.
    pub fn simulate_with_skins(
        &self,
        indentor: &str,
        cfg: &ProtocolConfig,
        seed: u64,
        episode: u64,
        skins: [Skin; 2],
    ) -> Result<Trajectory, SimError> {
        simulate_trajectory(
            &self.gripper,
            self.catalogue.get(indentor)?,
            cfg,
            seed,
            episode,
            skins,
        )
    }
}

/// The commanded state of the grasp at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Command {
    /// Finger position target (m).
    grip: f64,
    /// Finger force limit (N).
    force_limit: f64,
    /// The commanded squeezing force (N) reported in the frames: 0 under position control.
    grasp_force: f64,
    /// Arm lift target (m).
    lift: f64,
}

/// A cosine ramp from 0 (s <= 0) to 1 (s >= 1), with zero slope at both ends.
fn ramp(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    0.5 - 0.5 * (PI * s).cos()
}

/// The script: commands as functions of time.
struct Script {
    /// Start times (s) of contact, stable, release and withdraw.
    t: [f64; 4],
    /// End time (s): the last frame.
    end: f64,
    q_start: f64,
    q_touch: f64,
    q_closed: f64,
    force: f64,
    lift: f64,
    twist: f64,
    effort: f64,
}

impl Script {
    /// How far the stable phase's pull and twist have ramped in at time `t` (0 to 1): over
    /// the phase's first 60 %, then held.
    fn hold_ramp(&self, t: f64) -> f64 {
        let [_, ts, tr, _] = self.t;
        ramp((t - ts) / (0.6 * (tr - ts)))
    }

    /// The hand's twist (rad) at time `t`.
    fn twist_at(&self, t: f64) -> f64 {
        self.twist * self.hold_ramp(t)
    }

    /// The command at time `t`; `q_hold` is where the fingers stood when the withdraw began.
    fn at(&self, t: f64, q_hold: Option<f64>) -> Command {
        let [tc, ts, tr, tw] = self.t;
        let lift = self.lift * self.hold_ramp(t);
        if t < tc {
            let grip = self.q_start + (self.q_touch - self.q_start) * ramp(t / tc);
            Command {
                grip,
                force_limit: self.effort,
                grasp_force: 0.0,
                lift: 0.0,
            }
        } else if t < ts {
            let f = self.force * ramp((t - tc) / (ts - tc));
            Command {
                grip: self.q_closed,
                force_limit: f,
                grasp_force: f,
                lift: 0.0,
            }
        } else if t < tr {
            Command {
                grip: self.q_closed,
                force_limit: self.force,
                grasp_force: self.force,
                lift,
            }
        } else if t < tw {
            let f = self.force * (1.0 - ramp((t - tr) / (tw - tr)));
            Command {
                grip: self.q_closed,
                force_limit: f,
                grasp_force: f,
                lift,
            }
        } else {
            let from = q_hold.unwrap_or(self.q_touch);
            let grip = from + (self.q_start - from) * ramp((t - tw) / (0.5 * (self.end - tw)));
            Command {
                grip,
                force_limit: self.effort,
                grasp_force: 0.0,
                lift,
            }
        }
    }
}

/// Simulates one scripted grasp of `indentor` by `gripper`: episode `episode` of config seed
/// `seed`, the left and right pad `skins`.
/// Deterministic: the same arguments give the same trajectory.
pub fn simulate_trajectory(
    gripper: &Gripper,
    indentor: &Indentor,
    cfg: &ProtocolConfig,
    seed: u64,
    episode: u64,
    skins: [Skin; 2],
) -> Result<Trajectory, SimError> {
    cfg.validate()?;
    let ok = |k: f64| k > 0.0 && k.is_finite();
    if !skins.iter().all(|s| ok(s.shear) && ok(s.torsion)) {
        return Err(SimError::config(
            "skin stiffness",
            format!("two skins of positive shear (N/m) and torsion (N m/rad), got {skins:?}"),
        ));
    }
    let shear = skins.map(|s| s.shear);
    let rand = cfg.draw(seed, episode);
    if rand.grasp_force > gripper.max_grasp_force() {
        return Err(SimError::config(
            "force_range",
            format!(
                "forces within the gripper's effort limit of {} N (from its URDF), drew {:.2} N",
                gripper.max_grasp_force(),
                rand.grasp_force
            ),
        ));
    }

    // Place the indentor in the grasp frame: tilted about an axis in the pad plane, rotated
    // about the grasp axis, offset in the plane.
    let [tilt, tilt_axis] = rand.tilt;
    let tilt = UnitQuaternion::from_axis_angle(
        &nalgebra::Unit::new_normalize(Vector3::new(tilt_axis.cos(), tilt_axis.sin(), 0.0)),
        tilt,
    );
    let rotation = tilt
        * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), rand.rotation)
        * indentor.orientation();
    let placement = Isometry3::from_parts(
        Translation3::new(rand.offset[0], rand.offset[1], 0.0),
        rotation,
    );
    let half_width = indentor.reach(&rotation, &Vector3::z());
    let (lo, hi) = gripper.grip_range();
    let q_touch = gripper.grip_for_opening(2.0 * half_width).ok_or_else(|| {
        SimError::from(Kind::Scene(format!(
            "indentor \"{}\" is {:.1} mm across the grasp axis, outside the gripper's opening range {:.1}-{:.1} mm",
            indentor.name,
            2e3 * half_width,
            1e3 * gripper.opening(lo),
            1e3 * gripper.opening(hi)
        )))
    })?;
    let q_start = gripper
        .grip_for_opening(2.0 * (half_width + cfg.approach_gap))
        .unwrap_or(hi);

    let (steps_per_frame, dt) = cfg.step_timing();
    // The pull in the grasp frame (x = pad x, y = pad y, toward the fingertips): angle 0 is
    // up, against pad y.
    let pull_axis = Vector3::new(rand.pull_angle.sin(), -rand.pull_angle.cos(), 0.0);
    let mut scene = Scene::new(
        gripper,
        indentor,
        &placement,
        q_start,
        &cfg.physics,
        dt,
        shear,
        &pull_axis,
    )?;
    let phases = cfg.phases;
    let n_frames = phases.total();
    let period = 1.0 / cfg.frame_rate;
    let script = Script {
        t: phases.bounds().map(|b| b as f64 * period),
        end: (n_frames - 1) as f64 * period,
        q_start,
        q_touch,
        q_closed: lo,
        force: rand.grasp_force,
        lift: cfg.pull(&rand, shear),
        twist: rand.twist,
        effort: gripper.max_grasp_force(),
    };

    let friction = cfg.physics.friction;
    let mut trackers = [ContactTracker::new(friction), ContactTracker::new(friction)];
    let mut frames = Vec::with_capacity(n_frames);
    let mut q_hold = None;
    let withdraw_step = phases.bounds()[3] * steps_per_frame;
    let mut step = 0usize;
    for k in 0..n_frames {
        // Advance to frame k's instant (frame 0 is the start state). Each step is commanded
        // for the instant it ends at.
        let target_step = k * steps_per_frame;
        while step < target_step {
            let t_next = (step + 1) as f64 * dt;
            if step + 1 >= withdraw_step && q_hold.is_none() {
                // Withdraw opens from wherever the release left the fingers.
                q_hold = Some(scene.gripper.grip_position(&scene.world));
            }
            let c = script.at(t_next, q_hold);
            scene
                .gripper
                .command_grip(&mut scene.world, c.grip, c.force_limit, &scene.servo);
            scene
                .gripper
                .command_lift(&mut scene.world, c.lift, &scene.servo);
            scene.step();
            step += 1;
        }
        frames.push(sample(
            &scene,
            indentor,
            &mut trackers,
            &script,
            skins,
            k,
            period,
            phases.phase_of(k),
            q_hold,
        ));
    }
    Ok(Trajectory {
        episode,
        seed,
        indentor: indentor.name.clone(),
        randomization: rand,
        frames,
    })
}

#[allow(clippy::too_many_arguments)]
fn sample(
    scene: &Scene,
    indentor: &Indentor,
    trackers: &mut [ContactTracker; 2],
    script: &Script,
    skins: [Skin; 2],
    k: usize,
    period: f64,
    phase: Phase,
    q_hold: Option<f64>,
) -> Frame {
    let time = k as f64 * period;
    let indentor_pose = scene.indentor_pose();
    let dt = scene.dt();
    let pad_poses = Side::BOTH.map(|s| scene.gripper.pad_pose(&scene.world, s));
    let contacts = Side::BOTH.map(|s| {
        let i = s.index();
        let f = pad_force(
            &scene.world,
            &scene.gripper.pad_colliders[i],
            scene.indentor_collider,
            dt,
        );
        let skin = scene.gripper.skin_pose(&scene.world, s);
        let c = trackers[i].read(&indentor.shape, &pad_poses[i], &skin, &indentor_pose, &f);
        // The twist about world y (the grasp axis) is this pad's turn about its normal.
        let turn = script.twist_at(time) * (pad_poses[i].rotation * Vector3::z()).y;
        twisted(c, turn, skins[i].torsion)
    });
    let zl = pad_poses[0].rotation * Vector3::z();
    let opening = (pad_poses[1].translation.vector - pad_poses[0].translation.vector).dot(&zl);
    Frame {
        index: k,
        time,
        phase,
        opening,
        grasp_force: script.at(time, q_hold).grasp_force,
        lift: scene.gripper.lift(&scene.world),
        indentor_pose,
        pad_poses,
        contacts,
    }
}

/// `c` seen from a pad turned by `turn` (rad) about its normal against the indentor: the
/// indentor turned by `-turn` about the pad normal through its own position, and, while it
/// touches, the moment `-torsion * turn` of the twisted skin on the pad (N m).
fn twisted(mut c: sensor_models::Contact, turn: f64, torsion: f64) -> sensor_models::Contact {
    if turn == 0.0 {
        return c;
    }
    let r = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -turn);
    c.pose.rotation = r * c.pose.rotation;
    if c.is_touching() {
        c.torque = -torsion * turn;
    }
    c
}

#[cfg(test)]
mod tests;
