//! One task episode in rerun, on the `step` and `sim_time` timelines: the arm, the hand and
//! the objects as their collision primitives, both camera images, each pad's contact with a
//! force arrow, every tactile signal observed, the action and the policy's phase.

use anyhow::Result;
use rerun::RecordingStream;

use sensor_models::DaimonParams;
use sim::task::{Episode, Visual, VisualShape};

use super::rollout::StepView;

/// Arrows: 5 mm per newton of normal force.
const FORCE_M_PER_N: f32 = 0.005;

fn transform(p: &nalgebra::Isometry3<f64>) -> rerun::Transform3D {
    let (t, q) = (p.translation.vector, p.rotation.coords);
    rerun::Transform3D::from_translation_rotation(
        [t.x as f32, t.y as f32, t.z as f32],
        rerun::Quaternion::from_xyzw([q.x as f32, q.y as f32, q.z as f32, q.w as f32]),
    )
}

fn rgb(c: [f32; 3]) -> rerun::Color {
    let b = |v: f32| sim::camera::srgb_encode(v);
    rerun::Color::from_rgb(b(c[0]), b(c[1]), b(c[2]))
}

/// Logs each collider's primitive once (static), under `PREFIX/world/scene/NNN`.
fn log_scene(rec: &RecordingStream, prefix: &str, visuals: &[Visual]) -> Result<()> {
    rec.log_static(
        format!("{prefix}/world"),
        &rerun::ViewCoordinates::RIGHT_HAND_Z_UP(),
    )?;
    for (i, v) in visuals.iter().enumerate() {
        let path = format!("{prefix}/world/scene/{i:03}");
        let c = rgb(v.colour);
        let f = |x: f64| x as f32;
        match v.shape {
            VisualShape::Box(h) => rec.log_static(
                path,
                &rerun::Boxes3D::from_half_sizes([[f(h[0]), f(h[1]), f(h[2])]]).with_colors([c]),
            )?,
            VisualShape::Sphere(r) => rec.log_static(
                path,
                &rerun::Ellipsoids3D::from_half_sizes([[f(r); 3]]).with_colors([c]),
            )?,
            VisualShape::Cylinder(r, h) => rec.log_static(
                path,
                &rerun::Cylinders3D::from_lengths_and_radii([f(2.0 * h)], [f(r)]).with_colors([c]),
            )?,
            VisualShape::Capsule(r, h) => rec.log_static(
                path,
                // rerun's capsule runs from the origin along +z.
                &rerun::Capsules3D::from_lengths_and_radii([f(2.0 * h)], [f(r)])
                    .with_translations([[0.0, 0.0, -f(h)]])
                    .with_colors([c]),
            )?,
        }
    }
    Ok(())
}

/// Logs one control step of `ep`.
pub fn log_step(
    rec: &RecordingStream,
    prefix: &str,
    ep: &Episode,
    s: &StepView,
    daimon: &DaimonParams,
) -> Result<()> {
    rec.set_time_sequence("step", s.step as i64);
    rec.set_duration_secs("sim_time", ep.world().time());
    let visuals = ep.world().visuals(s.appearance);
    if s.step == 0 {
        log_scene(rec, prefix, &visuals)?;
    }
    for (i, v) in visuals.iter().enumerate() {
        rec.log(format!("{prefix}/world/scene/{i:03}"), &transform(&v.pose))?;
    }
    for (side, name) in ["left", "right"].iter().enumerate() {
        let base = format!("{prefix}/world/pads/{name}");
        let pad = ep.world().arm().pad_pose(sim::Side::BOTH[side]);
        rec.log(base.as_str(), &transform(&pad))?;
        let n = s.touches[side].contact.normal_force;
        let len = n as f32 * FORCE_M_PER_N;
        rec.log(
            format!("{base}/force"),
            &rerun::Arrows3D::from_vectors([[0.0, 0.0, -len]]).with_origins([[0.0, 0.0, len]]),
        )?;
        for (kind, obs) in s.tactile {
            crate::recording::log_observation(
                rec,
                &format!("{prefix}/tactile/{name}/{}", kind.name()),
                Some(n),
                &obs[side],
                daimon,
            )?;
        }
    }
    if let Some(images) = s.images {
        for (name, img) in ["cam0", "cam1"].iter().zip(images) {
            rec.log(
                format!("{prefix}/cameras/{name}"),
                &rerun::Image::from_rgb24(img.data.clone(), [img.width, img.height]),
            )?;
        }
    }
    for (i, q) in s.action.q_target.iter().enumerate() {
        rec.log(
            format!("{prefix}/action/joint{}", i + 1),
            &rerun::Scalars::single(*q),
        )?;
    }
    rec.log(
        format!("{prefix}/action/gripper"),
        &rerun::Scalars::single(s.action.gripper),
    )?;
    rec.log(
        format!("{prefix}/policy/phase"),
        &rerun::TextLog::new(s.phase),
    )?;
    rec.log(
        format!("{prefix}/task/success"),
        &rerun::Scalars::single(f64::from(u8::from(ep.success()))),
    )?;
    Ok(())
}
