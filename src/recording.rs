//! Observations into a rerun recording (`--rrd FILE`), on entity paths that read like the
//! scene graph: `probe/<sensor>/...`. Behind the default-on `rerun` feature.

use std::path::Path;

use anyhow::{Context, Result};
use rerun::{ChannelDatatype, ColorModel, RecordingStream};

use sensor_models::daimon::COMPOSITE_SHAPE;
use sensor_models::observation::{DAIMON_SIZE, FLEXITAC_COLS, FLEXITAC_ROWS};
use sensor_models::{Contact, DaimonParams, Observation};

/// A recording written to `path` with no viewer running; finish it with [`finish`].
pub fn create(app: &'static str, path: &Path) -> Result<(RecordingStream, std::path::PathBuf)> {
    let tmp = path.with_extension("rrd.partial");
    let rec = rerun::RecordingStreamBuilder::new(app)
        .save(&tmp)
        .with_context(|| format!("{}: cannot create the recording", path.display()))?;
    Ok((rec, tmp))
}

/// Flushes the recording and moves it into place (atomic: no half-written `.rrd`).
pub fn finish(rec: RecordingStream, tmp: &Path, path: &Path) -> Result<()> {
    rec.flush_blocking()
        .with_context(|| format!("{}: cannot flush the recording", path.display()))?;
    drop(rec);
    std::fs::rename(tmp, path)
        .with_context(|| format!("{}: cannot move the recording into place", path.display()))?;
    Ok(())
}

fn f32_bytes(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// Logs `obs` (and the contact that made it) under `base`, at the stream's current time.
pub fn log_observation(
    rec: &RecordingStream,
    base: &str,
    contact: &Contact,
    obs: &Observation,
    daimon: &DaimonParams,
) -> Result<()> {
    rec.log(
        format!("{base}/normal_force_n"),
        &rerun::Scalars::single(contact.normal_force),
    )?;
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
