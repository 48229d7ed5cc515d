//! Reading one pad's touch out of rapier: the force the indentor exerts on the pad (from the
//! contact impulses of the last step) and the [`Contact`] a sensor model consumes.
//!
//! Normal and friction impulses are summed over the solver's contact points and divided by the
//! step: rapier's `ContactData::impulse` and `tangent_impulse` are totals over the step's
//! substeps, along the manifold's `-normal` and the tangent basis the solver built from it
//! (`OrthonormalBasis::orthonormal_vector`), applied to the pair's first collider.

use nalgebra::{Isometry3, Vector3};
use rapier3d::prelude::*;
use rapier3d::utils::OrthonormalBasis;
use sensor_models::{Contact, Shape};

use crate::convert::vec_from_rapier;

/// Below this normal force (N) a pad counts as not touching: rapier's speculative contacts can
/// leave impulses of this order on a pad that is about to touch.
pub const CONTACT_FORCE_EPS: f64 = 1e-3;

/// The pad is `sliding` once its tangential force reaches this fraction of the friction limit
/// (the Coulomb cone is only reached to solver tolerance).
pub const SLIDING_RATIO: f64 = 0.95;

/// What one step's contact impulses between a pad and the indentor add up to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PadForce {
    /// Force the indentor exerts on the pad, world frame (N).
    pub force: Vector3<f64>,
    /// The Coulomb limit of the tangential force: sum of friction x normal force (N).
    pub friction_limit: f64,
    /// The friction coefficient of those contact points, weighted by their normal force (the
    /// pair's combined coefficient; 0 without contact points).
    pub friction: f64,
}

/// The force between the pad's skin colliders and the indentor over the last step of `dt` (s).
pub(crate) fn pad_force(
    world: &PhysicsWorld,
    pad: &[ColliderHandle],
    indentor: ColliderHandle,
    dt: f64,
) -> PadForce {
    let mut impulse = Vector3::zeros();
    let mut limit = 0.0;
    let mut normal = 0.0;
    for &c in pad {
        let Some(pair) = world.contact_pair(c, indentor) else {
            continue;
        };
        // Impulses are those applied to the pair's first collider.
        let sign = if pair.collider1 == c { 1.0 } else { -1.0 };
        for m in pair.solver_manifolds() {
            let dir1 = -m.data.normal;
            let t1 = dir1.orthonormal_vector();
            let t2 = dir1.cross(t1);
            for p in &m.points {
                let n = p.data.impulse;
                let t = p.data.tangent_impulse;
                let j = dir1 * n + t1 * t.x + t2 * t.y;
                impulse += vec_from_rapier(j) * sign;
                limit += (m.data.friction * n) as f64;
                normal += n as f64;
            }
        }
    }
    PadForce {
        force: impulse / dt,
        friction_limit: limit / dt,
        friction: if normal > 0.0 { limit / normal } else { 0.0 },
    }
}

/// Builds one pad's [`Contact`] frame by frame, remembering where the touch began for the slip.
#[derive(Debug, Clone)]
pub(crate) struct ContactTracker {
    /// The indentor origin's pad-plane position when this touch began (m).
    first: Option<[f64; 2]>,
    /// The scene's friction coefficient, for frames without contact points.
    friction: f64,
}

impl ContactTracker {
    /// A tracker for a scene whose skins have friction coefficient `friction`.
    pub(crate) fn new(friction: f64) -> Self {
        Self {
            first: None,
            friction,
        }
    }

    /// The contact of `shape` at `indentor` (world pose) on the pad whose undeformed frame is at
    /// `pad` and whose skin surface frame is at `skin` (world poses), under `force`.
    ///
    /// The pose is taken in the undeformed pad frame (what the sensor models expect); the slip
    /// is the indentor's in-plane motion relative to the skin surface it touches, i.e. gross
    /// sliding, not the skin's elastic shear (which the sensor models compute from the
    /// tangential force). Without touch, the force, shear and slip are zero and the pose still
    /// says where the indentor hovers; the next touch starts a new slip origin.
    pub fn read(
        &mut self,
        shape: &Shape,
        pad: &Isometry3<f64>,
        skin: &Isometry3<f64>,
        indentor: &Isometry3<f64>,
        force: &PadForce,
    ) -> Contact {
        let pose = pad.inverse() * indentor;
        let f = pad.rotation.inverse() * force.force;
        let normal_force = -f.z;
        let on_skin = skin.inverse() * indentor;
        let xy = [on_skin.translation.x, on_skin.translation.y];
        if normal_force < CONTACT_FORCE_EPS {
            self.first = None;
            return Contact {
                shape: shape.clone(),
                pose,
                normal_force: 0.0,
                tangential_force: [0.0; 2],
                slip: [0.0; 2],
                sliding: false,
                torque: 0.0,
                friction: self.friction,
            };
        }
        let first = *self.first.get_or_insert(xy);
        let tangential_force = [f.x, f.y];
        let sliding =
            f.x.hypot(f.y) >= SLIDING_RATIO * force.friction_limit && force.friction_limit > 0.0;
        Contact {
            shape: shape.clone(),
            pose,
            normal_force,
            tangential_force,
            slip: [xy[0] - first[0], xy[1] - first[1]],
            sliding,
            torque: 0.0,
            friction: if force.friction > 0.0 {
                force.friction
            } else {
                self.friction
            },
        }
    }
}
