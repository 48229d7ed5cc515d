//! RGB cameras for the policy stage (cam0 on the wrist, cam1 third-person): a pinhole camera
//! rendered on the CPU by casting one ray per pixel through rapier's query pipeline, with
//! Lambert shading plus ambient, a colour per collider, optional hard shadows, and sRGB
//! output. No GPU and no display are needed, and the same world state renders byte-identical
//! images at any thread count.
//!
//! Read [`render`] first, then [`CameraSpec`] (the image and the lens), [`look_at`] (the pose)
//! and [`Appearance`] (colours and light).
//!
//! **Conventions.** The camera pose is the camera frame in the world (it maps camera-frame
//! points to world points), in the OpenCV convention: camera x to the right of the image, y
//! down, z forward along the optical axis. Pixel `(u, v)` is column `u` (from the left) and
//! row `v` (from the top); image coordinates are continuous, with `(0, 0)` the top-left
//! corner of the image, so pixel `(u, v)` covers `[u, u + 1) x [v, v + 1)` and its ray goes
//! through its centre `(u + 1/2, v + 1/2)`. Pixels are square and the principal point is the
//! image centre. Colours ([`Appearance`]) are linear RGB in `[0, 1]`; the image is sRGB.
//!
//! **Unlike the rest of the crate, this module takes rapier types** ([`PhysicsWorld`],
//! [`ColliderHandle`]): it renders whatever world it is given, the task scenes included,
//! and colours colliders by handle.
//!
//! [`PhysicsWorld`]: rapier3d::prelude::PhysicsWorld

mod render;

use std::collections::{HashMap, HashSet};

use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use rapier3d::prelude::{Collider, ColliderHandle};
use serde::{Deserialize, Serialize};

use crate::SimError;

pub use render::render;

/// The largest image side [`CameraSpec::validate`] accepts (pixels).
pub const MAX_SIDE: u32 = 8192;

/// A pinhole camera's image and lens: square pixels, the principal point at the image centre,
/// no distortion. The pose is given per [`render`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraSpec {
    /// Image width, pixels (columns).
    pub width: u32,
    /// Image height, pixels (rows).
    pub height: u32,
    /// Full vertical field of view, degrees, in (0, 180). The horizontal one follows from
    /// the aspect ratio (square pixels).
    pub vertical_fov_deg: f64,
}

impl CameraSpec {
    /// The paper's image size, 224 rows by 308 columns, with a 60° vertical field of view
    /// (the field of view is this preset's choice, not the paper's).
    pub const PAPER: CameraSpec = CameraSpec {
        width: 308,
        height: 224,
        vertical_fov_deg: 60.0,
    };

    /// A quarter of the paper's size on each side (56 x 77), same field of view: small
    /// enough for minutes-scale CI runs.
    pub const CI: CameraSpec = CameraSpec {
        width: 77,
        height: 56,
        vertical_fov_deg: 60.0,
    };

    /// Checks that the image has at least one pixel per side (at most [`MAX_SIDE`]) and that
    /// the field of view lies strictly between 0° and 180°. The error names the field
    /// (`camera.width`, `camera.height`, `camera.vertical_fov_deg`).
    pub fn validate(&self) -> Result<(), SimError> {
        for (field, n) in [("camera.width", self.width), ("camera.height", self.height)] {
            if !(1..=MAX_SIDE).contains(&n) {
                return Err(SimError::config(
                    field,
                    format!("between 1 and {MAX_SIDE} pixels, found {n}"),
                ));
            }
        }
        let fov = self.vertical_fov_deg;
        if !(fov > 0.0 && fov < 180.0) {
            return Err(SimError::config(
                "camera.vertical_fov_deg",
                format!("a vertical field of view strictly between 0 and 180 degrees, found {fov}"),
            ));
        }
        Ok(())
    }

    /// The pinhole intrinsics in pixels (the spec must be valid).
    pub fn intrinsics(&self) -> Intrinsics {
        let f = 0.5 * self.height as f64 / (0.5 * self.vertical_fov_deg.to_radians()).tan();
        Intrinsics {
            fx: f,
            fy: f,
            cx: 0.5 * self.width as f64,
            cy: 0.5 * self.height as f64,
        }
    }

    /// Where a world point appears in the image, in continuous image coordinates `[u, v]`
    /// (pixel `(i, j)` covers `[i, i + 1) x [j, j + 1)`), or `None` if it lies on or behind
    /// the camera's image plane (z <= 0 in the camera frame). The point may fall outside the
    /// image.
    pub fn project(&self, pose: &Isometry3<f64>, point: &Point3<f64>) -> Option<[f64; 2]> {
        let p = pose.inverse_transform_point(point);
        if p.z <= 0.0 {
            return None;
        }
        let k = self.intrinsics();
        Some([k.fx * p.x / p.z + k.cx, k.fy * p.y / p.z + k.cy])
    }
}

/// Pinhole intrinsics, pixels: `u = fx x / z + cx`, `v = fy y / z + cy` for a camera-frame
/// point `(x, y, z)`, in the continuous image coordinates of [`CameraSpec::project`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Intrinsics {
    /// Focal length along u, pixels.
    pub fx: f64,
    /// Focal length along v, pixels.
    pub fy: f64,
    /// Principal point, u.
    pub cx: f64,
    /// Principal point, v.
    pub cy: f64,
}

/// The pose of a camera at `eye` looking at `target`, with `up` (world frame, any length)
/// appearing up in the image: camera z = the unit vector from `eye` to `target`, x =
/// z × up normalized (right in the image), y = z × x (down in the image). `up` need not be
/// perpendicular to the line of sight, only not along it.
///
/// Fails (`camera.look_at`) when `eye` and `target` coincide, when `up` is zero or along the
/// line of sight, or when an input is not finite.
pub fn look_at(
    eye: &Point3<f64>,
    target: &Point3<f64>,
    up: &Vector3<f64>,
) -> Result<Isometry3<f64>, SimError> {
    let forward = target - eye;
    let dist = forward.norm();
    let right = forward.cross(up);
    // sin of the angle between the line of sight and up, to reject near-parallel ups.
    let sin = right.norm() / (dist * up.norm());
    if !(dist > 0.0 && dist.is_finite() && sin > 1e-9 && eye.coords.iter().all(|c| c.is_finite())) {
        return Err(SimError::config(
            "camera.look_at",
            format!(
                "an eye distinct from the target and an up vector not along the line of \
                 sight, found eye {:?}, target {:?}, up {:?}",
                eye.coords.as_slice(),
                target.coords.as_slice(),
                up.as_slice()
            ),
        ));
    }
    let z = forward / dist;
    let x = right.normalize();
    let y = z.cross(&x);
    let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]));
    Ok(Isometry3::from_parts(
        Translation3::from(eye.coords),
        UnitQuaternion::from_rotation_matrix(&r),
    ))
}

/// An 8-bit sRGB image, row-major: the pixel in column `u` of row `v` is
/// `data[3 * (v * width + u)..][..3]`, as `[r, g, b]`.
#[derive(Clone, PartialEq, Eq)]
pub struct RgbImage {
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// `3 * width * height` bytes, row 0 (the top) first.
    pub data: Vec<u8>,
}

impl RgbImage {
    /// The `[r, g, b]` of the pixel in column `u` of row `v`. Panics outside the image.
    pub fn pixel(&self, u: u32, v: u32) -> [u8; 3] {
        assert!(
            u < self.width && v < self.height,
            "pixel ({u}, {v}) outside the image"
        );
        let i = 3 * (v as usize * self.width as usize + u as usize);
        [self.data[i], self.data[i + 1], self.data[i + 2]]
    }
}

impl std::fmt::Debug for RgbImage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "RgbImage({} x {})", self.width, self.height)
    }
}

/// One directional light (a distant sun).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DirectionalLight {
    /// The direction the light travels, world frame, any non-zero length (e.g. `(0, 0, -1)`:
    /// straight down in the z-up scene frame).
    pub direction: Vector3<f64>,
    /// Irradiance on a surface facing the light, relative to the ambient's unit scale (a
    /// white surface facing the light gets `ambient + intensity`, clamped to 1).
    pub intensity: f32,
}

/// How the scene looks: each collider's colour, what is not drawn, the background and the
/// light. A surface point of albedo `a` with unit normal `n` gets the linear colour
/// `a * (ambient + intensity * max(0, n · l) * visible)` per channel, `l` the unit vector
/// toward the light and `visible` 0 where a shadow ray toward the light hits a drawn
/// collider (with `shadows` on), else 1; it is clamped to `[0, 1]` and sRGB-encoded.
#[derive(Clone, Debug)]
pub struct Appearance {
    /// Linear RGB albedo in `[0, 1]` per collider.
    pub albedo: HashMap<ColliderHandle, [f32; 3]>,
    /// The albedo of drawn colliders not in [`Self::albedo`].
    pub default_albedo: [f32; 3],
    /// Colliders not drawn: rays pass through them and they cast no shadow.
    pub hidden: HashSet<ColliderHandle>,
    /// Whether sensor colliders are hidden too (default: yes).
    pub hide_sensors: bool,
    /// Whether half-spaces are hidden (default: yes). The gripper's pad skins are parry
    /// half-spaces (see `gripper.rs`, `skin_plane`), which would draw as infinite planes
    /// through the scene; a floor that should be seen is better a cuboid.
    pub hide_half_spaces: bool,
    /// Linear RGB of pixels whose ray hits nothing.
    pub background: [f32; 3],
    /// The one directional light.
    pub light: DirectionalLight,
    /// Ambient term, the irradiance every drawn surface gets (shadowed or not).
    pub ambient: f32,
    /// Whether a shadow ray is cast from each lit point toward the light (hard shadows;
    /// default on, it costs at most one more ray per pixel).
    pub shadows: bool,
}

impl Default for Appearance {
    /// Grey colliders (albedo 0.6) on a dark blue-grey background, lit from above and a
    /// little from the side (`(0.3, 0.2, -1)`, intensity 0.8, ambient 0.25), with shadows;
    /// sensors and half-spaces hidden.
    fn default() -> Self {
        Self {
            albedo: HashMap::new(),
            default_albedo: [0.6; 3],
            hidden: HashSet::new(),
            hide_sensors: true,
            hide_half_spaces: true,
            background: [0.05, 0.06, 0.08],
            light: DirectionalLight {
                direction: Vector3::new(0.3, 0.2, -1.0),
                intensity: 0.8,
            },
            ambient: 0.25,
            shadows: true,
        }
    }
}

impl Appearance {
    /// Sets a collider's linear RGB albedo.
    pub fn with_albedo(mut self, collider: ColliderHandle, rgb: [f32; 3]) -> Self {
        self.albedo.insert(collider, rgb);
        self
    }

    /// Hides a collider.
    pub fn with_hidden(mut self, collider: ColliderHandle) -> Self {
        self.hidden.insert(collider);
        self
    }

    /// Whether a collider is drawn (enabled, and not hidden by any rule above).
    pub fn draws(&self, handle: ColliderHandle, collider: &Collider) -> bool {
        let hidden = self.hidden.contains(&handle)
            || (self.hide_sensors && collider.is_sensor())
            || (self.hide_half_spaces && collider.shape().as_halfspace().is_some());
        collider.is_enabled() && !hidden
    }

    /// A drawn collider's albedo.
    pub fn albedo_of(&self, handle: ColliderHandle) -> [f32; 3] {
        *self.albedo.get(&handle).unwrap_or(&self.default_albedo)
    }
}

/// The sRGB encoding of a linear value (clamped to `[0, 1]`), rounded to 8 bits: IEC
/// 61966-2-1's `12.92 c` below 0.0031308, `1.055 c^(1/2.4) - 0.055` above.
pub fn srgb_encode(linear: f32) -> u8 {
    let c = if linear.is_nan() {
        0.0
    } else {
        linear.clamp(0.0, 1.0)
    };
    let s = if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0).round().clamp(0.0, 255.0) as u8
}
