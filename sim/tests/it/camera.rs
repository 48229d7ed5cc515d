//! The RGB cameras (`sim::camera`): pinhole geometry, Lambert shading against a hand
//! computation, background, shadows, determinism across thread counts, bad specs, and what
//! the broad phase's BVH holds before and after a step (why `render` builds its own).
//!
//! Scenes are in the project's world frame (z up, metres), built from rapier colliders
//! directly, with gravity off so that a step moves nothing unless a test says so.

use nalgebra::{Isometry3, Point3, Vector3};
use rapier3d::parry::bounding_volume::BoundingVolume;
use rapier3d::prelude::*;
use sim::camera::{
    Appearance, CameraSpec, DirectionalLight, RgbImage, look_at, render, srgb_encode,
};

/// A world without gravity.
fn world() -> PhysicsWorld {
    let mut w = PhysicsWorld::new();
    w.gravity = Vector::ZERO;
    w
}

/// A fixed collider at `pos` (world frame).
fn fixed(w: &mut PhysicsWorld, pos: [f32; 3], collider: ColliderBuilder) -> ColliderHandle {
    let body = RigidBodyBuilder::fixed().translation(Vector::new(pos[0], pos[1], pos[2]));
    w.insert(body, collider).1
}

/// A camera 1 m above the origin looking straight down, image up = world +y: camera x =
/// world x, camera y = world -y, depth = 1 - z.
fn overhead() -> Isometry3<f64> {
    look_at(
        &Point3::new(0.0, 0.0, 1.0),
        &Point3::origin(),
        &Vector3::new(0.0, 1.0, 0.0),
    )
    .unwrap()
}

/// An independent sRGB encoder (f64), to check the renderer's.
fn srgb(c: f64) -> u8 {
    let c = c.clamp(0.0, 1.0);
    let s = if c <= 0.0031308 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0).round() as u8
}

/// The centroid (continuous image coordinates, pixel centres at +1/2) and count of the
/// pixels that differ from `bg`.
fn centroid(img: &RgbImage, bg: [u8; 3]) -> ([f64; 2], usize) {
    let (mut su, mut sv, mut n) = (0.0, 0.0, 0usize);
    for v in 0..img.height {
        for u in 0..img.width {
            if img.pixel(u, v) != bg {
                su += u as f64 + 0.5;
                sv += v as f64 + 0.5;
                n += 1;
            }
        }
    }
    ([su / n as f64, sv / n as f64], n)
}

fn assert_near_px(got: [f64; 2], want: [f64; 2], tol: f64, what: &str) {
    let d = ((got[0] - want[0]).powi(2) + (got[1] - want[1]).powi(2)).sqrt();
    assert!(
        d <= tol,
        "{what}: centroid {got:?}, expected {want:?} ({d:.2} px off)"
    );
}

#[test]
fn look_at_follows_the_opencv_convention() {
    // Looking along world +x with z up: image right is world -y, image down is world -z.
    let p = look_at(
        &Point3::new(-1.0, 0.0, 0.0),
        &Point3::origin(),
        &Vector3::new(0.0, 0.0, 2.0),
    )
    .unwrap();
    let r = p.rotation;
    assert!((r * Vector3::x() - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-12);
    assert!((r * Vector3::y() - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-12);
    assert!((r * Vector3::z() - Vector3::new(1.0, 0.0, 0.0)).norm() < 1e-12);
    assert!((p.translation.vector - Vector3::new(-1.0, 0.0, 0.0)).norm() < 1e-12);
    // The target projects to the principal point.
    let uv = CameraSpec::PAPER.project(&p, &Point3::origin()).unwrap();
    assert!(
        (uv[0] - 154.0).abs() < 1e-9 && (uv[1] - 112.0).abs() < 1e-9,
        "{uv:?}"
    );
    // Degenerate inputs fail, naming the helper.
    for (eye, up) in [
        (Point3::origin(), Vector3::z()),
        (Point3::new(0.0, 0.0, 1.0), Vector3::z()),
        (Point3::new(1.0, 0.0, 0.0), Vector3::zeros()),
    ] {
        let e = look_at(&eye, &Point3::origin(), &up)
            .unwrap_err()
            .to_string();
        assert!(e.contains("camera.look_at"), "{e}");
    }
}

#[test]
fn a_sphere_and_a_box_appear_where_the_pinhole_projection_says() {
    let spec = CameraSpec::PAPER;
    let pose = overhead();
    // By hand: f = (224 / 2) / tan(30°); a point (x, y, z) lands at
    // (154 + f x / (1 - z), 112 - f y / (1 - z)).
    let f = 112.0 / 30f64.to_radians().tan();
    let by_hand = |p: [f64; 3]| {
        [
            154.0 + f * p[0] / (1.0 - p[2]),
            112.0 - f * p[1] / (1.0 - p[2]),
        ]
    };
    let scene = Appearance {
        shadows: false,
        ..Appearance::default()
    };
    let bg = scene.background.map(srgb_encode);

    // A small sphere off-axis (its image is nearly a circle around the projected centre).
    let mut w = world();
    let c = [0.12, 0.07, 0.1];
    fixed(&mut w, [0.12, 0.07, 0.1], ColliderBuilder::ball(0.02));
    let img = render(&w, &pose, &spec, &scene);
    let (got, n) = centroid(&img, bg);
    let want = by_hand(c);
    let projected = spec.project(&pose, &Point3::new(c[0], c[1], c[2])).unwrap();
    assert!((projected[0] - want[0]).abs() < 1e-9 && (projected[1] - want[1]).abs() < 1e-9);
    // Its disc: radius ≈ f r / depth = 194.0 * 0.02 / 0.9 ≈ 4.3 px, about 58 pixels.
    assert!((45..75).contains(&n), "{n} sphere pixels");
    assert_near_px(got, want, 1.0, "sphere");

    // A box seen from above, on the other side: its top face (at z = 0.06) dominates.
    let mut w = world();
    fixed(
        &mut w,
        [-0.15, -0.1, 0.03],
        ColliderBuilder::cuboid(0.04, 0.03, 0.03),
    );
    let img = render(&w, &pose, &spec, &scene);
    let (got, n) = centroid(&img, bg);
    let want = by_hand([-0.15, -0.1, 0.06]);
    // The top face: 0.08 x 0.06 m at depth 0.94 (206 px/m) ≈ 16.5 x 12.4 px ≈ 205 pixels,
    // plus slivers of the two sides facing the optical axis (≈ 1.4 and 0.9 px wide, ≈ 32
    // pixels), which pull the centroid about a pixel toward the image centre.
    assert!((200..270).contains(&n), "{n} box pixels");
    assert_near_px(got, want, 2.0, "box");
}

#[test]
fn a_lit_surface_is_albedo_times_lambert_plus_ambient_and_a_miss_is_background() {
    let mut w = world();
    // A floor whose top face is the plane z = 0, under the whole view's centre.
    let floor = fixed(
        &mut w,
        [0.0, 0.0, -0.05],
        ColliderBuilder::cuboid(0.3, 0.3, 0.05),
    );
    let albedo = [0.8f32, 0.5, 0.2];
    let scene = Appearance {
        // Light from +y and above: n · l = 0.8 on the floor.
        light: DirectionalLight {
            direction: Vector3::new(0.0, -0.6, -0.8),
            intensity: 0.9,
        },
        ambient: 0.2,
        background: [0.1, 0.3, 0.6],
        ..Appearance::default()
    }
    .with_albedo(floor, albedo);
    let spec = CameraSpec::PAPER;
    let img = render(&w, &overhead(), &spec, &scene);
    // 0.2 + 0.9 * 0.8 = 0.92.
    let want = albedo.map(|a| srgb(a as f64 * 0.92));
    assert_eq!(want, [223, 181, 119]);
    assert_eq!(img.pixel(154, 112), want);
    // The floor (0.6 m wide at 1 m) spans 2 * 0.3 * 194 px = 116 px... of the 308 columns:
    // the corner pixel's ray misses it.
    let bg = [0.1, 0.3, 0.6].map(srgb);
    assert_eq!(bg, [89, 149, 203]);
    assert_eq!(img.pixel(0, 0), bg);
    assert_eq!(img.pixel(307, 223), bg);

    // Facing away from the light: ambient only.
    let dark = Appearance {
        light: DirectionalLight {
            direction: Vector3::new(0.0, 0.0, 1.0),
            intensity: 0.9,
        },
        ..scene.clone()
    };
    let img = render(&w, &overhead(), &spec, &dark);
    assert_eq!(img.pixel(154, 112), albedo.map(|a| srgb(a as f64 * 0.2)));

    // A default-coloured collider gets the default albedo.
    let plain = Appearance {
        albedo: Default::default(),
        ..scene.clone()
    };
    let img = render(&w, &overhead(), &spec, &plain);
    assert_eq!(img.pixel(154, 112), [srgb(0.6 * 0.92); 3]);
}

#[test]
fn hidden_colliders_and_sensors_are_not_drawn() {
    let mut w = world();
    let bg_lin = [0.2f32, 0.2, 0.2];
    let sensor = fixed(
        &mut w,
        [0.0, 0.0, 0.0],
        ColliderBuilder::ball(0.1).sensor(true),
    );
    let ball = fixed(&mut w, [0.0, 0.0, 0.0], ColliderBuilder::ball(0.05));
    let spec = CameraSpec::CI;
    let scene = Appearance {
        background: bg_lin,
        ..Appearance::default()
    };
    let bg = bg_lin.map(srgb_encode);
    let centre = |img: &RgbImage| img.pixel(38, 28);

    // The sensor is hidden by default: the centre shows the (grey) ball.
    let img = render(&w, &overhead(), &spec, &scene);
    assert_ne!(centre(&img), bg);
    let grey = centre(&img);
    // Drawn if asked for: the bigger sensor ball covers more pixels.
    let with_sensor = Appearance {
        hide_sensors: false,
        ..scene.clone()
    };
    let n_ball = centroid(&img, bg).1;
    let n_sensor = centroid(&render(&w, &overhead(), &spec, &with_sensor), bg).1;
    assert!(n_sensor > 3 * n_ball, "{n_sensor} vs {n_ball}");
    // Hiding the ball leaves the background; hiding nothing but the sensor changes nothing.
    let img = render(&w, &overhead(), &spec, &scene.clone().with_hidden(ball));
    assert!(img.data.chunks(3).all(|p| p == bg));
    let img = render(&w, &overhead(), &spec, &scene.clone().with_hidden(sensor));
    assert_eq!(centre(&img), grey);
    // An empty world is all background.
    let img = render(&world(), &overhead(), &spec, &scene);
    assert!(img.data.chunks(3).all(|p| p == bg));
    assert_eq!(img.data.len(), 3 * 77 * 56);
}

/// A floor (top face z = 0) and a box floating above it (z from 0.05 to 0.15), lit along
/// (0.5, 0, -1): the box's shadow on the floor spans x from -0.025 to 0.125.
fn shadow_scene() -> (PhysicsWorld, Appearance) {
    let mut w = world();
    fixed(
        &mut w,
        [0.0, 0.0, -0.05],
        ColliderBuilder::cuboid(0.4, 0.4, 0.05),
    );
    fixed(
        &mut w,
        [0.0, 0.0, 0.1],
        ColliderBuilder::cuboid(0.05, 0.05, 0.05),
    );
    let scene = Appearance {
        light: DirectionalLight {
            direction: Vector3::new(0.5, 0.0, -1.0),
            intensity: 0.8,
        },
        ambient: 0.2,
        ..Appearance::default()
    };
    (w, scene)
}

#[test]
fn shadows_darken_the_floor_under_a_box_when_on() {
    let (w, scene) = shadow_scene();
    let spec = CameraSpec::PAPER;
    let pose = overhead();
    let on = render(&w, &pose, &spec, &scene);
    let off = render(
        &w,
        &pose,
        &spec,
        &Appearance {
            shadows: false,
            ..scene.clone()
        },
    );
    // Lit floor: n · l = 1 / sqrt(1.25).
    let lit = [srgb(0.6 * (0.2 + 0.8 / 1.25f64.sqrt())); 3];
    let shadowed = [srgb(0.6 * 0.2); 3];
    let px = |p: [f64; 3]| {
        let uv = spec.project(&pose, &Point3::new(p[0], p[1], p[2])).unwrap();
        (uv[0] as u32, uv[1] as u32)
    };
    // (0.09, 0, 0): beside the box's image (its top face reaches x = 0.059 at floor scale),
    // and its ray toward the light passes through the box at z = 0.1.
    let (u, v) = px([0.09, 0.0, 0.0]);
    assert_eq!(off.pixel(u, v), lit);
    assert_eq!(on.pixel(u, v), shadowed);
    // (-0.15, 0, 0) and (0.2, 0.1, 0): lit either way.
    for p in [[-0.15, 0.0, 0.0], [0.2, 0.1, 0.0]] {
        let (u, v) = px(p);
        assert_eq!(on.pixel(u, v), lit, "at {p:?}");
        assert_eq!(off.pixel(u, v), lit, "at {p:?}");
    }
    // Overall: the shadow strip (x from 0.06 to 0.125, y within ±0.05) is about
    // 0.065 x 0.1 m ≈ 12.6 x 19.4 px ≈ 245 pixels darker, and nothing is brighter.
    let darker = on
        .data
        .chunks(3)
        .zip(off.data.chunks(3))
        .filter(|(a, b)| a != b)
        .inspect(|(a, b)| assert!(a[0] <= b[0], "shadows only darken"))
        .count();
    assert!((180..320).contains(&darker), "{darker} shadowed pixels");
}

/// A convex shape cannot shadow its own lit side. A cylinder and a convex hull go through
/// GJK-based ray casts, whose shadow rays re-hit the shape from just off its surface unless
/// it is left out of its own shadow test (seen as speckled rings on a cylinder's cap).
#[test]
fn convex_shapes_do_not_shadow_themselves() {
    let mut w = world();
    let wedge = [
        Vector::new(-0.03, -0.02, -0.02),
        Vector::new(0.03, -0.02, -0.02),
        Vector::new(-0.03, 0.02, -0.02),
        Vector::new(0.03, 0.02, -0.02),
        Vector::new(0.0, -0.02, 0.03),
        Vector::new(0.0, 0.02, 0.03),
    ];
    fixed(
        &mut w,
        [-0.1, 0.12, 0.03],
        ColliderBuilder::cylinder(0.03, 0.025),
    );
    fixed(
        &mut w,
        [0.1, -0.05, 0.03],
        ColliderBuilder::convex_hull(&wedge).unwrap(),
    );
    fixed(
        &mut w,
        [0.05, 0.1, 0.03],
        ColliderBuilder::capsule_z(0.02, 0.01),
    );
    fixed(&mut w, [-0.08, -0.1, 0.03], ColliderBuilder::ball(0.03));
    let scene = Appearance {
        light: DirectionalLight {
            direction: Vector3::new(0.5, 0.0, -1.0),
            intensity: 0.8,
        },
        ..Appearance::default()
    };
    let pose = look_at(
        &Point3::new(-0.35, -0.45, 0.3),
        &Point3::new(0.0, 0.0, 0.03),
        &Vector3::z(),
    )
    .unwrap();
    let spec = CameraSpec::PAPER;
    let on = render(&w, &pose, &spec, &scene);
    let off = render(
        &w,
        &pose,
        &spec,
        &Appearance {
            shadows: false,
            ..scene.clone()
        },
    );
    let drawn = centroid(&on, scene.background.map(srgb_encode)).1;
    assert!(drawn > 1000, "{drawn} pixels drawn");
    let differ = on
        .data
        .chunks(3)
        .zip(off.data.chunks(3))
        .filter(|(a, b)| a != b)
        .count();
    assert_eq!(differ, 0, "{differ} self-shadowed pixels");
}

#[test]
fn renders_are_byte_identical_across_runs_and_thread_counts() {
    let (mut w, scene) = shadow_scene();
    let ball = w
        .insert(
            RigidBodyBuilder::dynamic().translation(Vector::new(0.12, -0.08, 0.3)),
            ColliderBuilder::ball(0.03),
        )
        .1;
    fixed(
        &mut w,
        [-0.12, 0.1, 0.04],
        ColliderBuilder::cylinder(0.04, 0.03),
    );
    w.gravity = Vector::new(0.0, 0.0, -9.81);
    for _ in 0..20 {
        w.step();
    }
    let scene = scene.with_albedo(ball, [0.9, 0.1, 0.1]);
    let pose = look_at(
        &Point3::new(0.5, -0.4, 0.45),
        &Point3::new(0.0, 0.0, 0.05),
        &Vector3::z(),
    )
    .unwrap();
    for spec in [CameraSpec::CI, CameraSpec::PAPER] {
        let a = render(&w, &pose, &spec, &scene);
        let b = render(&w, &pose, &spec, &scene);
        assert!(a == b, "two renders differ");
        let pool = |n| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .unwrap()
        };
        let one = pool(1).install(|| render(&w, &pose, &spec, &scene));
        let two = pool(2).install(|| render(&w, &pose, &spec, &scene));
        assert!(one == a && two == a, "renders differ across thread counts");
        // And the scene is really there: red ball, grey objects, background.
        let mut colours: Vec<[u8; 3]> = a.data.chunks(3).map(|p| [p[0], p[1], p[2]]).collect();
        colours.sort();
        colours.dedup();
        assert!(colours.len() > 10, "{} distinct colours", colours.len());
        assert!(colours.iter().any(|c| c[0] > 2 * c[1] + 20), "no red ball");
    }
}

#[test]
fn bad_specs_name_the_field() {
    let ok = CameraSpec::PAPER;
    ok.validate().unwrap();
    CameraSpec::CI.validate().unwrap();
    for (spec, field) in [
        (CameraSpec { width: 0, ..ok }, "camera.width"),
        (CameraSpec { height: 0, ..ok }, "camera.height"),
        (
            CameraSpec {
                width: 100_000,
                ..ok
            },
            "camera.width",
        ),
        (
            CameraSpec {
                vertical_fov_deg: 0.0,
                ..ok
            },
            "camera.vertical_fov_deg",
        ),
        (
            CameraSpec {
                vertical_fov_deg: 180.0,
                ..ok
            },
            "camera.vertical_fov_deg",
        ),
        (
            CameraSpec {
                vertical_fov_deg: -30.0,
                ..ok
            },
            "camera.vertical_fov_deg",
        ),
        (
            CameraSpec {
                vertical_fov_deg: f64::NAN,
                ..ok
            },
            "camera.vertical_fov_deg",
        ),
    ] {
        let e = spec.validate().unwrap_err().to_string();
        assert!(e.contains(field), "{spec:?}: {e}");
        assert!(!e.contains('\n'), "{e}");
    }
    let e = CameraSpec {
        vertical_fov_deg: 200.0,
        ..ok
    }
    .validate()
    .unwrap_err()
    .to_string();
    assert!(e.contains("between 0 and 180") && e.contains("200"), "{e}");

    // Specs read from TOML: exact field names, unknown ones refused.
    let s: CameraSpec = toml::from_str("width = 77\nheight = 56\nvertical_fov_deg = 60.0").unwrap();
    assert_eq!(s, CameraSpec::CI);
    let e =
        toml::from_str::<CameraSpec>("width = 77\nheight = 56\nvertical_fov_deg = 60.0\nfov = 1")
            .unwrap_err()
            .to_string();
    assert!(e.contains("fov"), "{e}");
}

/// The finding behind `render`'s own BVH (see `sim/src/camera/render.rs`): the broad phase's
/// tree is empty before the first step, current after a step, and stale after a body is moved
/// by hand; the renders are right in all three cases.
#[test]
fn renders_do_not_depend_on_the_broad_phase_being_current() {
    let mut w = world();
    fixed(
        &mut w,
        [0.0, 0.0, -0.05],
        ColliderBuilder::cuboid(0.3, 0.3, 0.05),
    );
    let (body, ball) = w.insert(
        RigidBodyBuilder::kinematic_position_based().translation(Vector::new(0.1, 0.05, 0.1)),
        ColliderBuilder::ball(0.03),
    );
    let spec = CameraSpec::PAPER;
    let pose = overhead();
    let scene = Appearance::default().with_albedo(ball, [1.0, 0.0, 0.0]);
    let red = |img: &RgbImage| {
        let only_red: Vec<u8> = img
            .data
            .chunks(3)
            .flat_map(|p| {
                if p[1] == 0 && p[0] > 0 {
                    [1u8, 1, 1]
                } else {
                    [0, 0, 0]
                }
            })
            .collect();
        let mask = RgbImage {
            data: only_red,
            ..img.clone()
        };
        centroid(&mask, [0, 0, 0])
    };
    let down = Ray::new(Vector::new(0.1, 0.05, 1.0), Vector::new(0.0, 0.0, -1.0));

    // Never stepped: the broad phase's tree is empty and the world's own query pipeline misses
    // the ball, but the render shows it where it is.
    assert_eq!(w.query_pipeline().bvh.leaf_count(), 0);
    assert!(w.query_pipeline().cast_ray(&down, 10.0, true).is_none());
    let before = render(&w, &pose, &spec, &scene);
    let (c, n) = red(&before);
    assert!(n > 20, "{n} red pixels");
    let want = spec.project(&pose, &Point3::new(0.1, 0.05, 0.1)).unwrap();
    assert_near_px(c, want, 1.0, "ball before the first step");

    // After a step: the tree covers every collider's current AABB, and the image is the same.
    w.step();
    assert_eq!(w.query_pipeline().bvh.leaf_count(), 2);
    for (h, co) in w.colliders.iter() {
        let leaf = w
            .query_pipeline()
            .bvh
            .leaf_node(h.into_raw_parts().0)
            .unwrap();
        assert!(leaf.aabb().contains(&co.compute_aabb()), "{h:?}");
    }
    assert_eq!(
        w.query_pipeline().cast_ray(&down, 10.0, true).map(|h| h.0),
        Some(ball)
    );
    assert!(render(&w, &pose, &spec, &scene) == before);

    // Moved by hand and propagated to the collider, no step: the tree is stale (the world's
    // query pipeline misses the ball at its new place), the render follows the collider.
    let to = Vector::new(-0.12, -0.1, 0.1);
    w.bodies[body].set_position(Pose::from_translation(to), true);
    w.bodies
        .propagate_modified_body_positions_to_colliders(&mut w.colliders);
    let leaf = w
        .query_pipeline()
        .bvh
        .leaf_node(ball.into_raw_parts().0)
        .unwrap();
    assert!(!leaf.aabb().contains(&w.colliders[ball].compute_aabb()));
    let down_to = Ray::new(Vector::new(to.x, to.y, 1.0), Vector::new(0.0, 0.0, -1.0));
    assert_ne!(
        w.query_pipeline()
            .cast_ray(&down_to, 10.0, true)
            .map(|h| h.0),
        Some(ball)
    );
    let (c, _) = red(&render(&w, &pose, &spec, &scene));
    let want = spec.project(&pose, &Point3::new(-0.12, -0.1, 0.1)).unwrap();
    assert_near_px(c, want, 1.0, "ball moved by hand");
}

/// Release timings of one frame at each size, on a table-top scene with shadows:
/// `cargo test -p sim --release --test it camera -- --ignored --nocapture`.
#[test]
#[ignore = "timing: run with --release --ignored --nocapture"]
fn time_one_frame() {
    let (mut w, scene) = shadow_scene();
    // A ball, a cylinder, a capsule (as the arm's links) and a convex hull (as the wedge
    // indentors): primitives with closed-form ray casts and one through GJK.
    let wedge = [
        Vector::new(-0.03, -0.02, -0.02),
        Vector::new(0.03, -0.02, -0.02),
        Vector::new(-0.03, 0.02, -0.02),
        Vector::new(0.03, 0.02, -0.02),
        Vector::new(0.0, -0.02, 0.03),
        Vector::new(0.0, 0.02, 0.03),
    ];
    for (i, p) in [
        [0.12f32, -0.1, 0.03],
        [-0.1, 0.12, 0.03],
        [0.15, 0.15, 0.03],
        [-0.15, -0.12, 0.02],
    ]
    .iter()
    .enumerate()
    {
        let c = match i {
            0 => ColliderBuilder::ball(0.03),
            1 => ColliderBuilder::cylinder(0.03, 0.025),
            2 => ColliderBuilder::capsule_z(0.02, 0.01),
            _ => ColliderBuilder::convex_hull(&wedge).unwrap(),
        };
        fixed(&mut w, *p, c);
    }
    w.step();
    let pose = look_at(
        &Point3::new(0.6, -0.5, 0.5),
        &Point3::new(0.0, 0.0, 0.05),
        &Vector3::z(),
    )
    .unwrap();
    for threads in [1, rayon::current_num_threads()] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        for spec in [CameraSpec::CI, CameraSpec::PAPER] {
            for shadows in [true, false] {
                let scene = Appearance {
                    shadows,
                    ..scene.clone()
                };
                let n = 20;
                let _ = pool.install(|| render(&w, &pose, &spec, &scene));
                let t = std::time::Instant::now();
                for _ in 0..n {
                    std::hint::black_box(pool.install(|| render(&w, &pose, &spec, &scene)));
                }
                let ms = t.elapsed().as_secs_f64() * 1e3 / n as f64;
                println!(
                    "{} x {} (h x w), shadows {shadows}, {threads} thread(s): {ms:.2} ms/frame",
                    spec.height, spec.width
                );
            }
        }
    }
}
