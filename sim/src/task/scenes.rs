//! Each task's seeded scene ([`Setup`]), and one running episode of it ([`Episode`]): the
//! world, the bookkeeping a success predicate needs, the time limit.

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::world::TaskWorld;
use super::{TaskKind, TasksConfig};
use crate::arm::{ArmAction, ArmState, CONTROL_HZ, PandaArm, READY};
use crate::error::SimError;
use crate::protocol::episode_seed;

/// Albedo of the training objects (black PLA) and of the OOD setting's (white PLA).
pub const BLACK: [f32; 3] = [0.06, 0.06, 0.07];
/// Albedo of the OOD setting's objects.
pub const WHITE: [f32; 3] = [0.9, 0.9, 0.88];
const ZONE: [f32; 3] = [0.2, 0.65, 0.25];
const FIXTURE: [f32; 3] = [0.35, 0.38, 0.6];
const MARK: [f32; 3] = [0.8, 0.25, 0.2];

/// The socket: outer half-width (m) and height (m); its rim at z = `SOCKET_HEIGHT`.
pub const SOCKET_HALF: f64 = 0.025;
/// Height of the socket's walls (m).
pub const SOCKET_HEIGHT: f64 = 0.02;
/// The wiping board's nominal top (m above the table), the expert's belief.
pub const BOARD_NOMINAL_TOP: f64 = 0.03;
/// Half-extents of the marked region on the board (m).
pub const MARK_HALF: [f64; 2] = [0.045, 0.03];
/// The reoriented bar counts as held firmly once both pads press it with this much (N):
/// easing the grip goes below 2.5 N, the grip closes to 20 N.
pub const FIRM_GRIP: f64 = 5.0;
/// Side of the coverage cells of the marked region (m).
pub const CELL: f64 = 0.005;

/// One episode's seeded scene: what is where, and what the expert is told.
#[derive(Debug, Clone, PartialEq)]
pub struct Setup {
    /// The task.
    pub task: TaskKind,
    /// The object's half-extents (m).
    pub object_half: [f64; 3],
    /// The object's mass (kg).
    pub object_mass: f64,
    /// Its albedo.
    pub object_colour: [f32; 3],
    /// Its true pose, resting on the table.
    pub object_pose: Isometry3<f64>,
    /// The pose the expert is told (the true one with the estimate's error).
    pub estimate: Isometry3<f64>,
    /// Centre of the target: the zone, the socket's hole or the marked region (m, world xy).
    pub target: [f64; 2],
    /// The wiping board's true top (m); 0 for other tasks.
    pub board_top: f64,
}

impl Setup {
    /// The scene of episode `episode` of `task` under `seed`: every draw from
    /// `ChaCha8Rng::seed_from_u64(episode_seed(seed, episode))`.
    pub fn draw(cfg: &TasksConfig, task: TaskKind, seed: u64, episode: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(episode_seed(seed, episode));
        let mut u = |lo: f64, hi: f64| rng.random_range(lo..hi);
        let (half, mass) = match task {
            TaskKind::PickAndPlace | TaskKind::PickAndPlaceOod => (
                [u(0.008, 0.011), u(0.014, 0.02), u(0.02, 0.03)],
                u(0.05, 0.15),
            ),
            TaskKind::Insertion => ([0.008, 0.008, 0.03], u(0.04, 0.08)),
            TaskKind::Wiping => ([0.011, 0.016, 0.02], u(0.04, 0.08)),
            TaskKind::Reorientation => ([u(0.045, 0.055), 0.007, 0.01], u(0.04, 0.08)),
        };
        let (x, y, yaw) = (u(0.45, 0.58), u(-0.16, -0.04), u(-0.5, 0.5));
        let target = match task {
            TaskKind::PickAndPlace | TaskKind::PickAndPlaceOod => [u(0.45, 0.58), u(0.06, 0.16)],
            TaskKind::Insertion => [u(0.47, 0.56), u(0.08, 0.14)],
            TaskKind::Wiping => [u(0.48, 0.54), u(0.1, 0.13)],
            TaskKind::Reorientation => [0.0, 0.0],
        };
        let board_top = match task {
            TaskKind::Wiping => {
                let h = cfg.wiping.height_uncertainty;
                BOARD_NOMINAL_TOP + u(-h, h)
            }
            _ => 0.0,
        };
        let noise = match task {
            TaskKind::PickAndPlace | TaskKind::PickAndPlaceOod => cfg.pick_and_place.estimate_noise,
            TaskKind::Insertion => cfg.insertion.estimate_noise,
            TaskKind::Wiping => 0.003,
            TaskKind::Reorientation => cfg.reorientation.estimate_noise,
        };
        let n = Normal::new(0.0, noise.max(1e-12)).expect("finite");
        let (ex, ey) = (n.sample(&mut rng), n.sample(&mut rng));
        let pose = |x: f64, y: f64, yaw: f64| {
            Isometry3::from_parts(
                Vector3::new(x, y, half[2]).into(),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
            )
        };
        let colour = if task == TaskKind::PickAndPlaceOod {
            WHITE
        } else {
            BLACK
        };
        Self {
            task,
            object_half: half,
            object_mass: mass,
            object_colour: colour,
            object_pose: pose(x, y, yaw),
            estimate: pose(x + ex, y + ey, yaw),
            target,
            board_top,
        }
    }
}

/// One running episode: the world, the task's bookkeeping and its clock.
pub struct Episode {
    setup: Setup,
    cfg: TasksConfig,
    world: TaskWorld,
    object: usize,
    board: Option<usize>,
    /// Wiping: which cells of the marked region were wiped within the force band.
    cells: Vec<bool>,
    /// The smaller of the two pads' normal forces after the last step (N).
    grip_force: f64,
    steps: u64,
    limit: u64,
}

impl Episode {
    /// Builds episode `episode` of `task` under `seed`: the arm at the ready pose, open.
    pub fn new(
        arm: &PandaArm,
        cfg: &TasksConfig,
        task: TaskKind,
        seed: u64,
        episode: u64,
    ) -> Result<Self, SimError> {
        cfg.validate()?;
        let setup = Setup::draw(cfg, task, seed, episode);
        let start = ArmState {
            q: READY,
            opening: arm.opening_range().1,
        };
        let mut world = TaskWorld::new(arm, &start, &cfg.arm)?;
        let flat = |x: f64, y: f64, z: f64| Isometry3::translation(x, y, z);
        let [tx, ty] = setup.target;
        let mut board = None;
        match task {
            TaskKind::PickAndPlace | TaskKind::PickAndPlaceOod => {
                let r = cfg.pick_and_place.zone_radius;
                world.add_fixed("zone", [r, r, 0.0005], &flat(tx, ty, 0.0005), ZONE);
            }
            TaskKind::Insertion => {
                let w = setup.object_half[0] + cfg.insertion.clearance;
                let t = (SOCKET_HALF - w) / 2.0;
                let hz = SOCKET_HEIGHT / 2.0;
                for (i, (dx, dy, h)) in [
                    (w + t, 0.0, [t, SOCKET_HALF, hz]),
                    (-(w + t), 0.0, [t, SOCKET_HALF, hz]),
                    (0.0, w + t, [w, t, hz]),
                    (0.0, -(w + t), [w, t, hz]),
                ]
                .into_iter()
                .enumerate()
                {
                    world.add_fixed(
                        &format!("socket_wall_{i}"),
                        h,
                        &flat(tx + dx, ty + dy, hz),
                        FIXTURE,
                    );
                }
            }
            TaskKind::Reorientation => {}
            TaskKind::Wiping => {
                // The board, and on it the marked region, 1 mm proud: its top is the surface
                // wiped, at `board_top`.
                let base = setup.board_top - 0.001;
                world.add_fixed(
                    "board",
                    [0.09, 0.065, base / 2.0],
                    &flat(tx, ty, base / 2.0),
                    FIXTURE,
                );
                board = Some(world.add_fixed(
                    "mark",
                    [MARK_HALF[0], MARK_HALF[1], 0.0005],
                    &flat(tx, ty, base + 0.0005),
                    MARK,
                ));
            }
        }
        let object = world.add_dynamic(
            "object",
            setup.object_half,
            &setup.object_pose,
            setup.object_mass,
            setup.object_colour,
        );
        world.set_main(object);
        let n =
            ((2.0 * MARK_HALF[0] / CELL).round() * (2.0 * MARK_HALF[1] / CELL).round()) as usize;
        Ok(Self {
            limit: (cfg.time_limit(task) * CONTROL_HZ).round() as u64,
            cells: vec![false; if task == TaskKind::Wiping { n } else { 0 }],
            setup,
            cfg: cfg.clone(),
            world,
            object,
            board,
            grip_force: 0.0,
            steps: 0,
        })
    }

    /// One control step toward `action`, and the task's bookkeeping.
    pub fn step(&mut self, action: &ArmAction) {
        self.world.step(action);
        self.steps += 1;
        let [l, r] = self.world.touches();
        self.grip_force = l.contact.normal_force.min(r.contact.normal_force);
        if let Some(b) = self.board {
            let f = self.world.force_on(self.object, Some(b)).z;
            let [lo, hi] = self.cfg.wiping.force_band;
            if (lo..=hi).contains(&f) {
                self.mark_wiped();
            }
        }
    }

    /// Marks the cells under the eraser's bottom face.
    fn mark_wiped(&mut self) {
        let inv = self.world.object_pose(self.object).inverse();
        let h = self.setup.object_half;
        let [tx, ty] = self.setup.target;
        let nx = (2.0 * MARK_HALF[0] / CELL).round() as usize;
        let ny = self.cells.len() / nx;
        for i in 0..nx {
            for j in 0..ny {
                let x = tx - MARK_HALF[0] + (i as f64 + 0.5) * CELL;
                let y = ty - MARK_HALF[1] + (j as f64 + 0.5) * CELL;
                let p = inv * Point3::new(x, y, self.setup.board_top);
                if p.x.abs() <= h[0] && p.y.abs() <= h[1] && p.z.abs() <= h[2] + 0.002 {
                    self.cells[i * ny + j] = true;
                }
            }
        }
    }

    /// The fraction of the marked region wiped within the force band (wiping), else 0.
    pub fn coverage(&self) -> f64 {
        if self.cells.is_empty() {
            return 0.0;
        }
        self.cells.iter().filter(|&&c| c).count() as f64 / self.cells.len() as f64
    }

    /// Whether the task is accomplished in the current state.
    pub fn success(&self) -> bool {
        let pose = self.world.object_pose(self.object);
        let p = pose.translation.vector;
        let [tx, ty] = self.setup.target;
        let h = self.setup.object_half;
        let upright = (pose.rotation * Vector3::z()).z > 0.97;
        match self.setup.task {
            TaskKind::PickAndPlace | TaskKind::PickAndPlaceOod => {
                let resting = (p.z - h[2] - 0.001).abs() < 0.003;
                let released = self.world.state().opening > 2.0 * h[1].max(h[0]) + 0.004;
                (p.x - tx).hypot(p.y - ty) <= self.cfg.pick_and_place.zone_radius
                    && resting
                    && upright
                    && released
            }
            TaskKind::Insertion => {
                let bottom = p.z - h[2];
                (p.x - tx).hypot(p.y - ty) < 0.002
                    && bottom <= SOCKET_HEIGHT - self.cfg.insertion.depth
            }
            TaskKind::Wiping => self.coverage() >= self.cfg.wiping.coverage,
            TaskKind::Reorientation => {
                // Held up in the air in a firm grasp, turned by the target.
                let r = &self.cfg.reorientation;
                let turned = self.turn_in_hand().to_degrees();
                p.z > 0.06
                    && self.grip_force >= FIRM_GRIP
                    && (turned - r.target_deg).abs() <= r.tolerance_deg
            }
        }
    }

    /// How far the object has turned in the grasp (rad, >= 0): the angle between its x axis
    /// and the hand's x axis, in the plane of the pads (normal to the hand's closing axis).
    pub fn turn_in_hand(&self) -> f64 {
        let hand = self.world.arm().pose(crate::arm::EndEffector::Tcp);
        let v =
            hand.rotation.inverse() * (self.world.object_pose(self.object).rotation * Vector3::x());
        let a = v.z.atan2(v.x).abs();
        a.min(std::f64::consts::PI - a)
    }

    /// Whether the time limit is reached.
    pub fn timed_out(&self) -> bool {
        self.steps >= self.limit
    }

    /// Control steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The control steps the time limit allows.
    pub fn limit(&self) -> u64 {
        self.limit
    }

    /// The scene.
    pub fn setup(&self) -> &Setup {
        &self.setup
    }

    /// The configuration.
    pub fn config(&self) -> &TasksConfig {
        &self.cfg
    }

    /// The world.
    pub fn world(&self) -> &TaskWorld {
        &self.world
    }

    /// The world, for reading touches (they are read lazily).
    pub fn world_mut(&mut self) -> &mut TaskWorld {
        &mut self.world
    }

    /// The index of the task's object (the one the hand moves).
    pub fn object(&self) -> usize {
        self.object
    }
}
