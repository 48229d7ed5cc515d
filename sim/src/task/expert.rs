//! [`Expert`]: the scripted expert of every task, with or without tactile feedback.
//!
//! Both variants run the same phases from the same (noisy) pose estimate; the tactile one
//! also reads the pads' imprints ([`Imprint`]) at the points where touch tells what the
//! estimate cannot:
//! - after the lift, the object's offset along the pads (from the imprint's visible edge and
//!   the object's known width, or its centroid), which every later placement corrects;
//! - during an insertion, a jam (the pads' shear along the peg rises), answered by backing off
//!   and trying the next point of a spiral;
//! - during wiping, the normal force on the board (the pads' shear along the eraser, less its
//!   weight measured in the air), held at the band's middle by moving the hand up or down.
//!
//! Without touch the expert assumes the object sits where the estimate put it, inserts
//! straight, and wipes at the board's nominal height.

use nalgebra::{Isometry3, Point3, Translation3, Vector3};

use super::TaskKind;
use super::motion::{Mover, top_down};
use super::scenes::{BOARD_NOMINAL_TOP, Episode, MARK_HALF, SOCKET_HEIGHT};
use super::touch::{Imprint, PAD_HALF, STEP};
use crate::arm::{ArmAction, EndEffector};
use crate::gripper::Side;

/// Linear speed of free moves (m/s).
const FAST: f64 = 0.25;
/// Linear speed near contact (m/s).
const SLOW: f64 = 0.06;
/// Insertion and contact-search speed (m/s).
const CREEP: f64 = 0.01;
/// Angular speed (rad/s).
const TURN: f64 = 1.5;
/// Height of the pre-grasp and carry poses above the grasp (m).
const CLEARANCE: f64 = 0.08;
/// Control steps the gripper is given to close or open.
const GRIP_STEPS: u32 = 12;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    Approach,
    Descend,
    Close,
    Lift,
    Transport,
    Settle,
    Lower,
    Open,
    Retreat,
    Insert,
    Backoff,
    Touchdown,
    Wipe,
    Ease,
    Regrip,
    Done,
}

/// The scripted expert of one episode.
#[derive(Debug, Clone)]
pub struct Expert {
    tactile: bool,
    mover: Mover,
    phase: Phase,
    /// Steps spent in the current phase.
    count: u32,
    /// The hand's yaw for the grasp (rad).
    grasp_yaw: f64,
    /// The TCP height of the grasp (m): the object's bottom is this far below the TCP.
    grasp_z: f64,
    /// The object's believed offset from the TCP along hand x (m).
    offset: f64,
    /// The object's weight on the pads along world z, measured in the air (N).
    baseline: f64,
    /// Insertion: spiral points tried; wiping: the raster waypoint reached.
    index: usize,
    /// Where the current insertion attempt is aimed (TCP, world).
    aim: Isometry3<f64>,
    /// The height an insertion backs off to (m).
    retreat: f64,
    /// The gripper width last step (m), and for how many steps it has not changed.
    width: f64,
    still: u32,
    /// Reorientation: how far below the held width the grip is commanded (m), and the bar
    /// edge's angle when easing began (rad).
    ease: f64,
    start_angle: f64,
    /// The tracked edge angle (rad, pad frame).
    edge: f64,
    last_turn: f64,
    /// Reorientation: the squeeze and the steps easing took when the grip closed again.
    eased: (f64, u32),
}

impl Expert {
    /// The expert of `ep`, reading touch if `tactile`.
    pub fn new(ep: &Episode, tactile: bool) -> Self {
        let kin = ep.world().arm().arm().kinematics();
        let state = ep.world().state();
        let mover = Mover::new(kin, state.q, state.opening);
        let s = ep.setup();
        let est_yaw = yaw_of(&s.estimate);
        let ready = mover.pose().rotation * Vector3::x();
        let ready_yaw = ready.y.atan2(ready.x);
        let period = match s.task {
            TaskKind::Insertion => std::f64::consts::FRAC_PI_2,
            _ => std::f64::consts::PI,
        };
        let h = s.object_half;
        let grasp_z = match s.task {
            TaskKind::PickAndPlace | TaskKind::PickAndPlaceOod => h[2].max(0.02),
            TaskKind::Insertion => 2.0 * h[2] - 0.015,
            TaskKind::Wiping => 2.0 * h[2] - 0.012,
            TaskKind::Reorientation => 0.019,
        };
        Self {
            tactile,
            phase: Phase::Approach,
            count: 0,
            grasp_yaw: nearest(est_yaw, period, ready_yaw),
            grasp_z,
            offset: 0.0,
            baseline: 0.0,
            index: 0,
            aim: mover.pose(),
            retreat: 0.0,
            width: state.opening,
            still: 0,
            ease: 0.0,
            start_angle: 0.0,
            edge: 0.0,
            last_turn: 0.0,
            eased: (0.0, 0),
            mover,
        }
    }

    /// The current phase's name (for logs and the viewer).
    pub fn phase(&self) -> &'static str {
        match self.phase {
            Phase::Approach => "approach",
            Phase::Descend => "descend",
            Phase::Close => "close",
            Phase::Lift => "lift",
            Phase::Transport => "transport",
            Phase::Settle => "settle",
            Phase::Lower => "lower",
            Phase::Open => "open",
            Phase::Retreat => "retreat",
            Phase::Insert => "insert",
            Phase::Backoff => "back off",
            Phase::Touchdown => "touchdown",
            Phase::Wipe => "wipe",
            Phase::Ease => "ease",
            Phase::Regrip => "regrip",
            Phase::Done => "done",
        }
    }

    /// Reorientation: how far below the held width the grip is commanded (m).
    pub fn ease(&self) -> f64 {
        self.ease
    }

    /// Reorientation: the tracked edge angle (rad, pad frame).
    pub fn edge(&self) -> f64 {
        self.edge
    }

    /// Reorientation: the squeeze below the held width (m) and the control steps easing
    /// took, when the grip closed again.
    pub fn eased(&self) -> (f64, u32) {
        self.eased
    }

    /// The believed in-hand offset along hand x (m).
    pub fn offset(&self) -> f64 {
        self.offset
    }

    /// The press (tactile lift force less the baseline) the expert reads now (N).
    pub fn press(&self, ep: &mut Episode) -> f64 {
        lift_force(ep) - self.baseline
    }

    /// Whether this expert reads touch.
    pub fn tactile(&self) -> bool {
        self.tactile
    }

    /// The next action for `ep`'s current state.
    pub fn act(&mut self, ep: &mut Episode) -> ArmAction {
        self.count += 1;
        let s = ep.setup().clone();
        let [ex, ey] = self.grasp_point(&s);
        let open = ep.world().arm().arm().opening_range().1;
        let at = |x: f64, y: f64, z: f64, yaw: f64| {
            Isometry3::from_parts(Translation3::new(x, y, z), top_down(yaw))
        };
        let g = self.grasp_z;
        match self.phase {
            Phase::Approach => {
                self.mover.gripper = open;
                if self
                    .mover
                    .toward(&at(ex, ey, g + CLEARANCE, self.grasp_yaw), FAST, TURN)
                {
                    self.next(Phase::Descend);
                }
            }
            Phase::Descend => {
                if self
                    .mover
                    .toward(&at(ex, ey, g, self.grasp_yaw), SLOW, TURN)
                {
                    self.next(Phase::Close);
                }
            }
            Phase::Close => {
                // Until the gripper's width (proprioception) has stopped changing.
                self.mover.gripper = 0.0;
                let w = ep.world().state().opening;
                if (w - self.width).abs() > 5e-5 {
                    self.still = 0;
                } else {
                    self.still += 1;
                }
                self.width = w;
                if (self.still >= 5 && self.count >= GRIP_STEPS) || self.count >= 90 {
                    self.next(Phase::Lift);
                }
            }
            Phase::Lift => {
                if self
                    .mover
                    .toward(&at(ex, ey, g + CLEARANCE, self.grasp_yaw), SLOW, TURN)
                    && self.count > 10
                {
                    self.baseline = lift_force(ep);
                    if self.tactile {
                        self.offset = in_hand_offset(ep).unwrap_or(0.0);
                    }
                    self.next(Phase::Transport);
                }
            }
            Phase::Transport => {
                let goal = self.carry_goal(ep);
                if self.mover.toward(&goal, FAST, TURN) {
                    self.aim = goal;
                    self.next(Phase::Settle);
                }
            }
            Phase::Settle => {
                // Until the hand has caught up with the command (the servos lag a fast move
                // by millimetres), at most a second.
                let tcp = ep.world().arm().pose(EndEffector::Tcp);
                let lag = (tcp.translation.vector - self.aim.translation.vector).norm();
                if lag < 2e-4 || self.count >= 30 {
                    self.next(match s.task {
                        TaskKind::PickAndPlace | TaskKind::PickAndPlaceOod => Phase::Lower,
                        TaskKind::Insertion => Phase::Insert,
                        TaskKind::Wiping => Phase::Touchdown,
                        TaskKind::Reorientation => Phase::Ease,
                    });
                }
            }
            Phase::Lower => {
                let mut goal = self.aim;
                goal.translation.z = g + 0.002;
                if self.mover.toward(&goal, SLOW, TURN) {
                    self.next(Phase::Open);
                }
            }
            Phase::Open => {
                self.mover.gripper = open;
                if self.count >= GRIP_STEPS {
                    self.next(Phase::Retreat);
                }
            }
            Phase::Retreat => {
                let mut goal = self.mover.pose();
                goal.translation.z = g + CLEARANCE;
                if self.mover.toward(&goal, SLOW, TURN) {
                    self.next(Phase::Done);
                }
            }
            Phase::Insert => {
                let mut goal = self.aim;
                goal.translation.z = SOCKET_HEIGHT - ep.config().insertion.depth - 0.004 + g;
                self.mover.toward(&goal, CREEP, TURN);
                let jammed = lift_force(ep) - self.baseline > 3.0;
                if self.tactile && jammed && self.index < 40 {
                    // Back off 3 mm, then try the next point of a spiral (golden-angle steps,
                    // radius growing 0.3 mm per sqrt(point)) around the first aim.
                    self.index += 1;
                    let k = self.index as f64;
                    let (r, a) = (0.0003 * k.sqrt(), k * 2.39996);
                    let first = self.carry_goal(ep);
                    self.aim.translation.x = first.translation.x + r * a.cos();
                    self.aim.translation.y = first.translation.y + r * a.sin();
                    self.retreat = self.mover.pose().translation.z + 0.003;
                    self.next(Phase::Backoff);
                }
            }
            Phase::Backoff => {
                let mut goal = self.mover.pose();
                goal.translation.z = self.retreat;
                if self.count > 9 {
                    goal.translation.x = self.aim.translation.x;
                    goal.translation.y = self.aim.translation.y;
                }
                if self.mover.toward(&goal, CREEP, TURN) && self.count > 3 {
                    let p = self.mover.pose().translation;
                    if (p.x - self.aim.translation.x).hypot(p.y - self.aim.translation.y) < 1e-6 {
                        self.next(Phase::Insert);
                    }
                }
            }
            Phase::Touchdown => {
                let press = lift_force(ep) - self.baseline;
                if self.tactile {
                    let mut goal = self.mover.pose();
                    goal.translation.z -= CREEP / crate::arm::CONTROL_HZ;
                    self.mover.set(goal);
                    if press > 1.0 {
                        self.next(Phase::Wipe);
                    }
                } else {
                    let mut goal = self.aim;
                    goal.translation.z = BOARD_NOMINAL_TOP + g - 0.001;
                    if self.mover.toward(&goal, SLOW, TURN) {
                        self.next(Phase::Wipe);
                    }
                }
            }
            Phase::Wipe => {
                let points = raster(s.target);
                let [x, y] = points[self.index.min(points.len() - 1)];
                let mut goal = self.mover.pose();
                goal.translation.x = x;
                goal.translation.y = y;
                if self.tactile {
                    // Integral force control toward the band's middle.
                    let [lo, hi] = ep.config().wiping.force_band;
                    let press = lift_force(ep) - self.baseline;
                    let dz = (2.0e-5 * (press - 0.5 * (lo + hi))).clamp(-3e-4, 3e-4);
                    goal.translation.z += dz;
                }
                if self.mover.toward(&goal, 0.03, TURN) {
                    self.index += 1;
                    if self.index >= points.len() {
                        self.next(Phase::Retreat);
                    }
                }
            }
            Phase::Ease => {
                let r = ep.config().reorientation.clone();
                if self.count == 1 {
                    self.width = ep.world().state().opening;
                    self.ease = 0.001;
                    // The grasp has aligned the bar's long edges with pad x.
                    self.start_angle = pad_edge_angle(ep, 0.0).unwrap_or(0.0);
                    self.edge = self.start_angle;
                    self.last_turn = 0.0;
                }
                let edge = pad_edge_angle(ep, self.edge);
                if let Some(a) = edge {
                    self.edge = a;
                }
                let turned = edge.map(|a| (a - self.start_angle).abs());
                let target = r.target_deg.to_radians();
                if self.tactile {
                    // A rate servo on the edge's angle: ease the squeeze fast while the pads
                    // feel it firm, then in small steps until the bar turns at about
                    // PIVOT_RATE, tighten when it turns faster (the static-to-kinetic
                    // friction drop makes a slipping bar speed up); never below 0.6 N on
                    // the pads, where it would slide out. Grip again 2 degrees short of the
                    // target (the bar still turns while the fingers close).
                    let f = pad_normal_force(ep);
                    let t = turned.unwrap_or(self.last_turn);
                    let rate = t - self.last_turn;
                    self.last_turn = t;
                    if f > 2.5 {
                        self.ease *= 0.8;
                    } else if rate > 2.0 * PIVOT_RATE {
                        self.ease += 3e-5;
                    } else if rate < PIVOT_RATE && f > 0.6 {
                        let step = if rate < 0.5 * PIVOT_RATE { 8e-6 } else { 2e-6 };
                        self.ease = (self.ease - step).max(-1e-3);
                    }
                    if t >= target - 2f64.to_radians() || self.count > 300 {
                        self.eased = (self.ease, self.count);
                        self.next(Phase::Regrip);
                    }
                } else {
                    // Down to the calibrated squeeze over 40 steps, held to the calibrated
                    // step count.
                    let k = (self.count as f64 / 40.0).min(1.0);
                    self.ease = 0.001 + k * (r.open_loop_ease - 0.001);
                    if self.count >= r.open_loop_steps {
                        self.eased = (self.ease, self.count);
                        self.next(Phase::Regrip);
                    }
                }
                self.mover.gripper = (self.width - self.ease).max(0.0);
            }
            Phase::Regrip => {
                self.mover.gripper = 0.0;
                if self.count >= GRIP_STEPS {
                    self.next(Phase::Done);
                }
            }
            Phase::Done => {}
        }
        self.mover.action()
    }

    fn next(&mut self, phase: Phase) {
        self.phase = phase;
        self.count = 0;
    }

    /// Where the TCP goes to carry the object over its target: the object's believed centre
    /// (the TCP plus [`Self::offset`] along hand x) over the target, at the carry height.
    fn carry_goal(&self, ep: &Episode) -> Isometry3<f64> {
        let s = ep.setup();
        let g = self.grasp_z;
        let (yaw, z) = match s.task {
            TaskKind::PickAndPlace | TaskKind::PickAndPlaceOod => (self.grasp_yaw, g + CLEARANCE),
            TaskKind::Insertion => (
                nearest(0.0, std::f64::consts::FRAC_PI_2, self.grasp_yaw),
                SOCKET_HEIGHT + g + 0.01,
            ),
            TaskKind::Wiping => (
                nearest(0.0, std::f64::consts::PI, self.grasp_yaw),
                BOARD_NOMINAL_TOP + g + 0.02,
            ),
            TaskKind::Reorientation => (self.grasp_yaw, g + 0.12),
        };
        let rot = top_down(yaw);
        let hand_x = rot * Vector3::x();
        let [tx, ty] = match s.task {
            TaskKind::Wiping => raster(s.target)[0],
            TaskKind::Reorientation => return self.above_grasp(ep, z, rot),
            _ => s.target,
        };
        let p = Vector3::new(tx, ty, z) - hand_x * self.offset;
        Isometry3::from_parts(Translation3::from(p), rot)
    }
}

impl Expert {
    /// Where the hand grasps (m, world xy): the estimated centre, but for the bar a lever
    /// of [`BAR_GRASP_OFFSET`] along its estimated axis from it.
    fn grasp_point(&self, s: &super::Setup) -> [f64; 2] {
        let c = s.estimate.translation.vector;
        if s.task == TaskKind::Reorientation {
            let axis = s.estimate.rotation * Vector3::x();
            let p = c + axis * BAR_GRASP_OFFSET;
            [p.x, p.y]
        } else {
            [c.x, c.y]
        }
    }

    /// Straight above the grasp point at height `z` (the bar pivots there).
    fn above_grasp(
        &self,
        ep: &Episode,
        z: f64,
        rot: nalgebra::UnitQuaternion<f64>,
    ) -> Isometry3<f64> {
        let [x, y] = self.grasp_point(ep.setup());
        Isometry3::from_parts(Translation3::new(x, y, z), rot)
    }
}

/// The pivoting rate the tactile expert holds (rad per control step): 10 degrees a second.
const PIVOT_RATE: f64 = 10.0 / 30.0 * std::f64::consts::PI / 180.0;

/// How far from the bar's centre the hand grasps it (m): the bar's weight pivots it about
/// the grasp at this lever.
pub const BAR_GRASP_OFFSET: f64 = 0.035;

/// The left pad's imprint edge angle (rad), tracked within 40 degrees of `near` (wide enough for the staircase of a 0.5 mm grid, narrow enough to leave out an end at right angles).
fn pad_edge_angle(ep: &mut Episode, near: f64) -> Option<f64> {
    let c = ep.world_mut().touch(Side::Left).contact;
    super::touch::edge_angle(&c, Some((near, 40f64.to_radians())))
}

/// The mean normal force on the pads (N).
fn pad_normal_force(ep: &mut Episode) -> f64 {
    Side::BOTH
        .map(|s| ep.world_mut().touch(s).contact.normal_force)
        .iter()
        .sum::<f64>()
        / 2.0
}

/// The raster of TCP positions that wipes the marked region centred at `c`: three lines
/// along x, 18 mm apart.
fn raster(c: [f64; 2]) -> Vec<[f64; 2]> {
    let x = MARK_HALF[0] - 0.011;
    let ys = [-0.018, 0.0, 0.018];
    let mut v = Vec::new();
    for (i, dy) in ys.iter().enumerate() {
        let (a, b) = if i % 2 == 0 { (-x, x) } else { (x, -x) };
        v.push([c[0] + a, c[1] + dy]);
        v.push([c[0] + b, c[1] + dy]);
    }
    v
}

/// The yaw of a pose's x axis (rad).
fn yaw_of(p: &Isometry3<f64>) -> f64 {
    let x = p.rotation * Vector3::x();
    x.y.atan2(x.x)
}

/// The angle `a + k period` nearest `reference`.
fn nearest(a: f64, period: f64, reference: f64) -> f64 {
    a + ((reference - a) / period).round() * period
}

/// The force the held object exerts on both pads along world +z (N): minus its weight in
/// the air, plus the push of the board or the socket on it when it touches them.
fn lift_force(ep: &mut Episode) -> f64 {
    let mut f = 0.0;
    for side in Side::BOTH {
        // The pad's tangential force as the imprint reports it (zero without touch), read
        // without mapping the imprint: this runs every control step of an insertion or a wipe.
        let [fx, fy] = ep.world_mut().touch(side).contact.tangential_force;
        let pad = ep.world().arm().pad_pose(side);
        f += (pad.rotation * Vector3::new(fx, fy, 0.0)).z;
    }
    f
}

/// The object's offset from the TCP along hand x (m), from the pads' imprints: where an
/// imprint shows one of the object's edges, the known half-width from that edge; where it
/// spans the pad, its centroid. `None` if neither pad is touched.
fn in_hand_offset(ep: &mut Episode) -> Option<f64> {
    let hx = ep.setup().object_half[0];
    let tcp = ep.world().arm().pose(EndEffector::Tcp);
    let hand_x = tcp.rotation * Vector3::x();
    let mut sum = 0.0;
    let mut n = 0.0;
    for side in Side::BOTH {
        let t = ep.world_mut().touch(side);
        let im = Imprint::of(&t.contact);
        let (Some([cx, cy]), Some([x0, x1, _, _])) = (im.centroid, im.bounds) else {
            continue;
        };
        let edge = PAD_HALF[0] - STEP;
        let x = if x0 > -edge && x1 < edge {
            0.5 * (x0 + x1)
        } else if x0 > -edge {
            x0 - 0.5 * STEP + hx
        } else if x1 < edge {
            x1 + 0.5 * STEP - hx
        } else {
            cx
        };
        let pad = ep.world().arm().pad_pose(side);
        let p = pad * Point3::new(x, cy, 0.0);
        sum += (p.coords - tcp.translation.vector).dot(&hand_x);
        n += 1.0;
    }
    (n > 0.0).then(|| sum / n)
}
