//! Observations into a rerun recording (`--rrd FILE`), on entity paths that read like the
//! scene graph: `probe/<sensor>/...`. Behind the default-on `rerun` feature.

use std::path::Path;

use anyhow::{Context, Result};
use rerun::{ChannelDatatype, ColorModel, RecordingStream};

use sensor_models::daimon::COMPOSITE_SHAPE;
use sensor_models::observation::{DAIMON_SIZE, FLEXITAC_COLS, FLEXITAC_ROWS};
use sensor_models::{DaimonParams, Observation};

/// A recording written to a temporary file beside `path` with no viewer running; finish it
/// with [`finish`] (dropped unfinished, the temporary file is removed).
pub fn create(
    app: &'static str,
    path: &Path,
) -> Result<(RecordingStream, crate::dataset::atomic::TempFile)> {
    let tmp = crate::dataset::atomic::temp_beside(path)
        .with_context(|| format!("{}: cannot create the recording", path.display()))?;
    let rec = rerun::RecordingStreamBuilder::new(app)
        .save(tmp.path())
        .with_context(|| format!("{}: cannot create the recording", path.display()))?;
    Ok((rec, tmp))
}

/// Flushes the recording and moves it into place (atomic: no half-written `.rrd`).
pub fn finish(
    rec: RecordingStream,
    tmp: crate::dataset::atomic::TempFile,
    path: &Path,
) -> Result<()> {
    rec.flush_blocking()
        .with_context(|| format!("{}: cannot flush the recording", path.display()))?;
    drop(rec);
    crate::dataset::atomic::persist(tmp, path)
        .with_context(|| format!("{}: cannot move the recording into place", path.display()))?;
    Ok(())
}

fn f32_bytes(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// Logs `obs` (and the normal force that made it, N, where it is known) under `base`, at the
/// stream's current time.
pub fn log_observation(
    rec: &RecordingStream,
    base: &str,
    normal_force: Option<f64>,
    obs: &Observation,
    daimon: &DaimonParams,
) -> Result<()> {
    if let Some(n) = normal_force {
        rec.log(format!("{base}/normal_force_n"), &rerun::Scalars::single(n))?;
    }
    match obs {
        Observation::Daimon(o) => {
            let n = DAIMON_SIZE as u32;
            // Depth in mm: 1000 image units per metre.
            let depth = rerun::DepthImage::from_data_type_and_bytes(
                f32_bytes(&o.channel(0)),
                [n, n],
                ChannelDatatype::F32,
            )
            .with_meter(1000.0);
            rec.log(format!("{base}/depth_mm"), &depth)?;
            for (c, name) in [(1, "shear_x_mm"), (2, "shear_y_mm")] {
                rec.log(
                    format!("{base}/{name}"),
                    &rerun::Image::from_elements(&o.channel(c), [n, n], ColorModel::L),
                )?;
            }
            let (h, w) = COMPOSITE_SHAPE;
            let comp = sensor_models::daimon::composite(o, daimon);
            rec.log(
                format!("{base}/composite"),
                &rerun::Image::from_rgb24(comp, [w as u32, h as u32]),
            )?;
        }
        Observation::EFlesh(o) => {
            rec.log(
                format!("{base}/field_change_ut"),
                &rerun::BarChart::new(o.field_ut.to_vec()),
            )?;
        }
        Observation::FlexiTac(o) => {
            let res = [FLEXITAC_COLS as u32, FLEXITAC_ROWS as u32];
            rec.log(
                format!("{base}/pressure"),
                &rerun::Image::from_elements(&o.pressure, res, ColorModel::L),
            )?;
            rec.log(
                format!("{base}/raw"),
                &rerun::Image::from_l8(o.raw.clone(), res),
            )?;
        }
    }
    Ok(())
}

fn iso(p: &[f64]) -> nalgebra::Isometry3<f64> {
    let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
        p[6], p[3], p[4], p[5],
    ));
    nalgebra::Isometry3::from_parts(nalgebra::Translation3::new(p[0], p[1], p[2]), q)
}

fn transform(p: &[f64]) -> rerun::Transform3D {
    rerun::Transform3D::from_translation_rotation(
        [p[0] as f32, p[1] as f32, p[2] as f32],
        rerun::Quaternion::from_xyzw([p[3] as f32, p[4] as f32, p[5] as f32, p[6] as f32]),
    )
}

/// The indentor's solid as rerun geometry, in its body frame.
fn log_shape(rec: &RecordingStream, path: &str, shape: &sensor_models::Shape) -> Result<()> {
    use sensor_models::Shape;
    let f = |v: f64| v as f32;
    match shape {
        Shape::Sphere { radius } => rec.log_static(
            path,
            &rerun::Ellipsoids3D::from_half_sizes([[f(*radius); 3]]),
        )?,
        Shape::Ellipsoid { semi_axes: a } => rec.log_static(
            path,
            &rerun::Ellipsoids3D::from_half_sizes([[f(a[0]), f(a[1]), f(a[2])]]),
        )?,
        Shape::Cylinder {
            radius,
            half_length,
        }
        | Shape::Ring {
            outer_radius: radius,
            half_length,
            ..
        } => rec.log_static(
            path,
            &rerun::Cylinders3D::from_lengths_and_radii([f(2.0 * half_length)], [f(*radius)]),
        )?,
        Shape::Cuboid { half_extents: h } => rec.log_static(
            path,
            &rerun::Boxes3D::from_half_sizes([[f(h[0]), f(h[1]), f(h[2])]]),
        )?,
        Shape::Prism {
            vertices,
            half_length,
        } => {
            let ring = |z: f64| -> Vec<[f32; 3]> {
                vertices
                    .iter()
                    .chain(vertices.first())
                    .map(|v| [f(v[0]), f(v[1]), f(z)])
                    .collect()
            };
            rec.log_static(
                path,
                &rerun::LineStrips3D::new([ring(-half_length), ring(*half_length)]),
            )?
        }
    }
    Ok(())
}

/// Logs trajectory `k` of `ds` on the `frame` and `sim_time` timelines: the pads and the
/// indentor with their poses, each pad's normal force as an arrow, and both fingers' signals
/// (Daimon depth and shear images, eFlesh field per magnetometer as arrows and values,
/// FlexiTac grid), each under its own pad.
pub fn log_trajectory(
    rec: &RecordingStream,
    ds: &crate::dataset::manifest::Dataset,
    k: usize,
    catalogue: &sim::IndentorCatalogue,
    daimon: &DaimonParams,
    eflesh: &sensor_models::EFleshParams,
) -> Result<()> {
    let t = &ds.manifest.trajectories[k];
    let shard = ds.shard(k)?;
    let indentor = catalogue.get(&t.object)?;
    rec.log_static("world", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;
    log_shape(rec, "world/indentor/solid", &indentor.shape)?;
    let sides = [("left", t.left), ("right", t.right)];
    for (side, kind) in sides {
        rec.log_static(
            format!("world/gripper/{side}_pad/skin"),
            &rerun::Boxes3D::from_centers_and_half_sizes(
                [[0.0, 0.0, -0.001]],
                [[0.013, 0.016, 0.001]],
            ),
        )?;
        rec.log_static(
            format!("world/gripper/{side}_pad"),
            &rerun::TextDocument::new(format!("{side} finger: {kind}")),
        )?;
    }
    let (time, pose, pads, force) = (
        shard.time(),
        shard.f64s("indentor_pose"),
        shard.f64s("pad_poses"),
        shard.f64s("normal_force"),
    );
    let contact = shard.contact();
    // Arrows: 5 mm per newton of normal force; 5 mm per 1000 uT of field change.
    const FORCE_M_PER_N: f32 = 0.005;
    const FIELD_M_PER_UT: f32 = 5e-6;
    for f in 0..shard.frames() {
        rec.set_time_sequence("frame", f as i64);
        rec.set_duration_secs("sim_time", time[f]);
        // A recorded trajectory has no poses or forces (NaN): only the signals are logged.
        let measured = pose[7 * f..7 * f + 7].iter().all(|v| v.is_finite())
            && pads[14 * f..14 * f + 14].iter().all(|v| v.is_finite());
        if measured {
            rec.log("world/indentor", &transform(&pose[7 * f..7 * f + 7]))?;
        }
        rec.log("contact", &rerun::Scalars::single(contact[f] as u8 as f64))?;
        for (s, (side, _)) in sides.iter().enumerate() {
            let base = format!("world/gripper/{side}_pad");
            let obs = shard.observation(s, f);
            if !measured {
                log_observation(rec, &format!("{base}/{}", obs.kind()), None, &obs, daimon)?;
                continue;
            }
            rec.log(
                base.as_str(),
                &transform(&pads[14 * f + 7 * s..14 * f + 7 * s + 7]),
            )?;
            let n = force[2 * f + s];
            // The contact point: where the indentor's centre projects onto the pad (its
            // lowest point for the symmetric indentors), in the pad frame.
            let pad = iso(&pads[14 * f + 7 * s..14 * f + 7 * s + 7]);
            let rel = pad.inverse_transform_point(&nalgebra::Point3::from(
                iso(&pose[7 * f..7 * f + 7]).translation.vector,
            ));
            let (cx, cy) = (rel.x as f32, rel.y as f32);
            if n > 0.0 {
                rec.log(
                    format!("{base}/contact_point"),
                    &rerun::Points3D::new([[cx, cy, 0.0]]).with_radii([0.0008]),
                )?;
            } else {
                rec.log(format!("{base}/contact_point"), &rerun::Clear::flat())?;
            }
            let len = n as f32 * FORCE_M_PER_N;
            rec.log(
                format!("{base}/force"),
                &rerun::Arrows3D::from_vectors([[0.0, 0.0, -len]]).with_origins([[cx, cy, len]]),
            )?;
            if let Observation::EFlesh(e) = &obs {
                let origins: Vec<[f32; 3]> = eflesh
                    .magnetometers
                    .iter()
                    .map(|[x, y]| [*x as f32, *y as f32, -eflesh.flesh_thickness as f32])
                    .collect();
                let vectors: Vec<[f32; 3]> = (0..5)
                    .map(|i| {
                        [
                            e.field_ut[3 * i] * FIELD_M_PER_UT,
                            e.field_ut[3 * i + 1] * FIELD_M_PER_UT,
                            e.field_ut[3 * i + 2] * FIELD_M_PER_UT,
                        ]
                    })
                    .collect();
                rec.log(
                    format!("{base}/eflesh/field_arrows"),
                    &rerun::Arrows3D::from_vectors(vectors).with_origins(origins),
                )?;
            }
            log_observation(
                rec,
                &format!("{base}/{}", obs.kind()),
                Some(n),
                &obs,
                daimon,
            )?;
        }
    }
    Ok(())
}
