//! The ray caster behind [`render`]: one primary ray per pixel through rapier's
//! [`QueryPipeline`], then Lambert plus ambient and an optional shadow ray.
//!
//! **Which BVH.** A [`QueryPipeline`] is a view over a BVH whose leaves are collider indices,
//! plus the collider and body sets; `PhysicsWorld::query_pipeline()` views the broad phase's
//! tree. That tree is not always current (rapier 0.36.1, read in `broad_phase_bvh/update.rs`
//! and `physics_pipeline/substep.rs`, and pinned by `sim/tests/it/camera.rs`):
//!
//! - **a world just built and never stepped: the tree is empty.** Colliders enter it in the
//!   first broad-phase update (`PhysicsWorld::step` or `detect_collisions`), so
//!   `world.query_pipeline()` misses everything, although each collider's pose is already
//!   set from its parent body at insertion;
//! - **after `world.step()` it covers the colliders' current poses**: the step ends by
//!   writing each moved collider's AABB into the tree (`update_moved_collider_aabbs`), fattened
//!   by the prediction distance and a change-detection skin (looser than needed, never
//!   missing a hit);
//! - **after a body is moved by hand** (`set_position`, then
//!   `RigidBodySet::propagate_modified_body_positions_to_colliders`, no step) the colliders
//!   have their new poses but the tree still has the old AABBs: a ray toward the new pose
//!   can miss.
//!
//! So [`render`] does not use the broad phase's tree: it builds its own BVH, each frame, from
//! the current AABBs of the colliders it draws, and casts through a [`QueryPipeline`] over
//! that BVH and the world's collider and body sets. That is right in all three cases,
//! tighter than the broad phase's fattened leaves, leaves hidden colliders out of the tree
//! instead of filtering them per ray, and costs microseconds for a task scene's few dozen
//! colliders. What is drawn is each collider's own pose (`Collider::position`), as for every
//! rapier scene query: after moving a body by hand, propagate its pose to its colliders (or
//! step) before rendering.

use nalgebra::{Isometry3, Vector3};
use rapier3d::parry::partitioning::{Bvh, BvhBuildStrategy};
use rapier3d::prelude::{
    ColliderHandle, PhysicsWorld, QueryFilter, QueryPipeline, Ray, RayIntersection,
};
use rayon::prelude::*;

use super::{Appearance, CameraSpec, RgbImage, srgb_encode};

/// How far a shadow ray starts off the surface, along its normal (m), so that it does not
/// hit the surface it leaves: far above f32 rounding of a hit point at table-top distances
/// (~1e-7 m at 1 m), far below any visible detail.
const SHADOW_BIAS: f32 = 1e-4;

/// Renders the world seen by a camera at `pose` (the camera frame in the world, x right, y
/// down, z forward; see the module docs) with image and lens `spec`, coloured and lit as
/// `scene` says.
///
/// Each pixel casts one ray through its centre (no antialiasing), solid: a camera inside a
/// drawn collider sees that collider's albedo times the ambient (hide it instead, e.g. the
/// hand's own links for the wrist camera). Surfaces are shaded with their normal turned
/// toward the camera, so thin shapes and triangle meshes look the same from both sides.
///
/// Deterministic: the image depends only on the world's collider set (shapes, poses, flags),
/// the arguments and this binary, not on the thread count (rows are independent and each is
/// written by exactly one task), nor on the broad phase's state. `spec` must be valid
/// ([`CameraSpec::validate`]); an empty image is returned if a side is zero.
pub fn render(
    world: &PhysicsWorld,
    pose: &Isometry3<f64>,
    spec: &CameraSpec,
    scene: &Appearance,
) -> RgbImage {
    debug_assert!(spec.validate().is_ok(), "invalid camera spec {spec:?}");
    let (width, height) = (spec.width as usize, spec.height as usize);
    let mut data = vec![0u8; 3 * width * height];
    if width == 0 || height == 0 {
        return RgbImage {
            width: spec.width,
            height: spec.height,
            data,
        };
    }

    let drawn = DrawnScene::new(world, scene);
    let k = spec.intrinsics();
    let rot = pose.rotation.to_rotation_matrix();
    let origin = to_f32(&pose.translation.vector);
    let light = Light::new(scene);
    let background = scene.background.map(srgb_encode);

    data.par_chunks_mut(3 * width)
        .enumerate()
        .for_each(|(v, row)| {
            // Made per row: a query filter holds an optional `dyn Fn` predicate, which is not
            // `Sync`, so one pipeline cannot be shared between threads.
            let qp = drawn.pipeline(world);
            let y = (v as f64 + 0.5 - k.cy) / k.fy;
            for (u, px) in row.chunks_exact_mut(3).enumerate() {
                let x = (u as f64 + 0.5 - k.cx) / k.fx;
                let dir = to_f32(&(rot * Vector3::new(x, y, 1.0)).normalize());
                let ray = Ray::new(origin, dir);
                let rgb = match qp.cast_ray_and_get_normal(&ray, f32::MAX, true) {
                    Some((handle, hit)) => shade(&qp, &drawn, &ray, handle, &hit, &light),
                    None => background,
                };
                px.copy_from_slice(&rgb);
            }
        });

    RgbImage {
        width: spec.width,
        height: spec.height,
        data,
    }
}

/// The colliders drawn this frame: a BVH over their current AABBs (leaf = collider index, as
/// rapier's query pipeline expects), and their albedos and whether their shape is convex,
/// indexed by collider index.
struct DrawnScene {
    bvh: Bvh,
    albedo: Vec<[f32; 3]>,
    convex: Vec<bool>,
}

impl DrawnScene {
    fn new(world: &PhysicsWorld, scene: &Appearance) -> Self {
        let mut leaves = Vec::new();
        let mut albedo = Vec::new();
        let mut convex = Vec::new();
        // The collider set iterates in index order: the same set gives the same tree.
        for (handle, co) in world.colliders.iter() {
            if !scene.draws(handle, co) {
                continue;
            }
            let aabb = co.compute_aabb();
            // A non-finite pose would break the tree; such a collider cannot be drawn anyway.
            if !(aabb.mins.is_finite() && aabb.maxs.is_finite()) {
                continue;
            }
            let index = handle.into_raw_parts().0 as usize;
            if albedo.len() <= index {
                albedo.resize(index + 1, [0.0; 3]);
                convex.resize(index + 1, false);
            }
            albedo[index] = scene.albedo_of(handle);
            convex[index] = co.shape().is_convex();
            leaves.push((index, aabb));
        }
        // parry 0.31.1's `Bvh::from_iter` indexes its leaf table by position instead of leaf
        // id when given one or two leaves; build those by insertion.
        let bvh = if leaves.len() >= 3 {
            Bvh::from_iter(BvhBuildStrategy::Binned, leaves)
        } else {
            let mut bvh = Bvh::new();
            for (index, aabb) in leaves {
                bvh.insert(aabb, index as u32);
            }
            bvh
        };
        Self {
            bvh,
            albedo,
            convex,
        }
    }

    /// rapier's query pipeline over this BVH and the world's sets. The BVH holds only drawn
    /// colliders, so no filter is needed.
    fn pipeline<'a>(&'a self, world: &'a PhysicsWorld) -> QueryPipeline<'a> {
        QueryPipeline {
            dispatcher: world.narrow_phase.query_dispatcher(),
            bvh: &self.bvh,
            bodies: &world.bodies,
            colliders: &world.colliders,
            filter: QueryFilter::default(),
        }
    }
}

/// The light, in rapier's f32 world.
struct Light {
    /// Unit vector toward the light.
    to_light: rapier3d::math::Vector,
    intensity: f32,
    ambient: f32,
    shadows: bool,
}

impl Light {
    fn new(scene: &Appearance) -> Self {
        let d = scene.light.direction;
        let n = d.norm();
        // A zero or non-finite direction lights nothing (ambient only).
        let (to_light, intensity) = if n > 0.0 && n.is_finite() {
            (to_f32(&(-d / n)), scene.light.intensity)
        } else {
            (rapier3d::math::Vector::ZERO, 0.0)
        };
        Self {
            to_light,
            intensity,
            ambient: scene.ambient,
            shadows: scene.shadows,
        }
    }
}

/// The sRGB colour of a hit on collider `handle`:
/// `albedo * (ambient + intensity * max(0, n · l) * visible)`.
fn shade(
    qp: &QueryPipeline<'_>,
    drawn: &DrawnScene,
    ray: &Ray,
    handle: ColliderHandle,
    hit: &RayIntersection,
    light: &Light,
) -> [u8; 3] {
    let index = handle.into_raw_parts().0 as usize;
    // Face the camera (a ray starting inside a solid reports a zero normal: ambient only).
    let n = if hit.normal.dot(ray.dir) > 0.0 {
        -hit.normal
    } else {
        hit.normal
    };
    let mut lambert = n.dot(light.to_light).max(0.0);
    if light.shadows && lambert > 0.0 && light.intensity > 0.0 {
        let p = ray.point_at(hit.time_of_impact) + n * SHADOW_BIAS;
        let shadow_ray = Ray::new(p, light.to_light);
        // A convex shape cannot shadow a point of its own surface that faces the light; left
        // in, GJK-based ray casts (cylinders, convex hulls) hit it again from just off its
        // surface ("shadow acne": speckled rings on a lit cylinder cap).
        let qp = if drawn.convex[index] {
            qp.with_filter(QueryFilter::default().exclude_collider(handle))
        } else {
            *qp
        };
        // Any drawn collider on the way blocks the light: the first one found will do.
        if qp
            .intersect_ray(shadow_ray, f32::MAX, true)
            .next()
            .is_some()
        {
            lambert = 0.0;
        }
    }
    let irradiance = light.ambient + light.intensity * lambert;
    drawn.albedo[index].map(|a| srgb_encode(a * irradiance))
}

fn to_f32(v: &Vector3<f64>) -> rapier3d::math::Vector {
    rapier3d::math::Vector::new(v.x as f32, v.y as f32, v.z as f32)
}
