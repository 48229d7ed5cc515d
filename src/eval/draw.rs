//! Evaluation results as figures ([`super::plots`]) and as a rerun recording.

use std::path::Path;

use anyhow::Result;

use super::plots::{self, Cell, ScatterPanel};
use super::recon::{ReconExample, Reconstruction, SignalImage};
use super::{ModelMetrics, RunEvaluation};
use crate::dataset::pairing::PairDataset;

/// Pair dataset labels of the figures.
pub const PAIR_LABELS: [&str; 3] = ["D-E", "E-F", "F-D"];

/// Per-run figures: positive-pair cosine distributions (untrained vs trained), t-SNE before
/// and after, and the reconstruction grid.
pub fn run_figures(e: &RunEvaluation, out: &Path) -> Result<()> {
    let groups: Vec<String> = PAIR_LABELS.map(String::from).to_vec();
    let variants = vec!["untrained".to_string(), e.objective.name().to_string()];
    let samples: Vec<Vec<Vec<f32>>> = PairDataset::ALL
        .iter()
        .map(|p| {
            [&e.untrained, &e.trained]
                .iter()
                .map(|m| m.pair_cosine[*p].values.clone())
                .collect()
        })
        .collect();
    plots::distributions(
        &out.join("cosines.png"),
        &plots::Distributions {
            title: &format!("Positive-pair cosine, validation ({})", e.objective.name()),
            x_label: "cosine similarity",
            groups: &groups,
            variants: &variants,
            samples: &samples,
            x_range: (-1.0, 1.0),
            bins: 40,
        },
    )?;
    tsne_figure(
        &out.join("tsne.png"),
        &format!("t-SNE of validation latents, seed {}", e.seed),
        &[
            ("untrained", &e.untrained),
            (e.objective.name(), &e.trained),
        ],
    )?;
    if let Some(r) = &e.trained.reconstruction {
        recon_grid(
            &out.join("reconstruction.png"),
            &format!("Self- and cross-reconstruction ({})", e.objective.name()),
            r,
        )?;
    }
    Ok(())
}

/// t-SNE panels coloured by sensor, one per labelled model.
pub fn tsne_figure(path: &Path, title: &str, models: &[(&str, &ModelMetrics)]) -> Result<()> {
    let panels: Vec<ScatterPanel> = models
        .iter()
        .map(|(label, m)| ScatterPanel {
            title: label.to_string(),
            points: m.embedding.tsne.clone().unwrap_or_default(),
            class: if m.embedding.tsne.is_some() {
                m.embedding.sensor.clone()
            } else {
                Vec::new()
            },
        })
        .collect();
    let names: Vec<String> = plots::SENSOR_NAMES.map(String::from).to_vec();
    plots::scatter_panels(path, title, &panels, &names)
}

/// The image a grid cell shows: Daimon depth, the eFlesh field (x, y, z rows by
/// magnetometer), FlexiTac pressure.
fn cell(img: &SignalImage, range: (f32, f32), diverging: bool) -> Cell {
    let plane = img.width * img.height;
    Cell {
        width: img.width,
        height: img.height,
        values: img.values[..plane].to_vec(),
        range,
        diverging,
    }
}

/// Colour range of one example row: from its ground truth (and, for a signed signal, made
/// symmetric), so reconstructions are judged on the truth's scale.
fn range_of(ex: &ReconExample) -> ((f32, f32), bool) {
    let plane = ex.truth.width * ex.truth.height;
    let v = &ex.truth.values[..plane];
    let lo = v.iter().copied().fold(f32::INFINITY, f32::min);
    let hi = v.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    if ex.sensor == 1 {
        let m = lo.abs().max(hi.abs()).max(1e-6);
        ((-m, m), true)
    } else {
        let hi = if hi > lo { hi } else { lo + 1e-6 };
        ((lo.min(0.0), hi), false)
    }
}

/// The paper's reconstruction figure: for each example (object, target sensor) a row with
/// the ground truth, then the target decoded from each sensor's latent (diagonal: self).
pub fn recon_grid(path: &Path, title: &str, r: &Reconstruction) -> Result<()> {
    let names = plots::SENSOR_NAMES;
    let cols: Vec<String> = std::iter::once("ground truth".to_string())
        .chain(names.iter().map(|n| format!("from {n}")))
        .collect();
    let rows: Vec<String> = r
        .examples
        .iter()
        .map(|ex| format!("{} / {}", ex.object, names[ex.sensor as usize]))
        .collect();
    let cells: Vec<Vec<Option<Cell>>> = r
        .examples
        .iter()
        .map(|ex| {
            let (range, div) = range_of(ex);
            std::iter::once(Some(cell(&ex.truth, range, div)))
                .chain(
                    ex.from
                        .iter()
                        .map(|f| f.as_ref().map(|img| cell(img, range, div))),
                )
                .collect()
        })
        .collect();
    plots::image_grid(path, title, &rows, &cols, &cells)
}

/// A rerun recording of labelled models: the validation latents as 3-D points (first three
/// principal axes) coloured by sensor under `latents/<label>`, and the reconstruction
/// examples under `reconstruction/<label>/<object>/<sensor>/`.
#[cfg(feature = "rerun")]
pub fn recording(models: &[(String, &ModelMetrics)], path: &Path) -> Result<()> {
    use rerun::ColorModel;
    let (rec, tmp) = crate::recording::create("tactx_evaluate", path)?;
    for (label, m) in models {
        let colors: Vec<rerun::Color> = m
            .embedding
            .sensor
            .iter()
            .map(|s| {
                let c = plots::SENSOR_COLORS[*s as usize % 3];
                rerun::Color::from_rgb(c.0, c.1, c.2)
            })
            .collect();
        let labels: Vec<String> = m
            .embedding
            .sensor
            .iter()
            .map(|s| plots::SENSOR_NAMES[*s as usize % 3].to_string())
            .collect();
        rec.log_static(
            format!("latents/{label}"),
            &rerun::Points3D::new(m.embedding.pca.iter().copied())
                .with_colors(colors)
                .with_labels(labels)
                .with_radii([0.02f32]),
        )?;
        if let Some(r) = &m.reconstruction {
            for ex in &r.examples {
                let base = format!(
                    "reconstruction/{label}/{}/{}",
                    ex.object,
                    plots::SENSOR_NAMES[ex.sensor as usize]
                );
                let log = |name: String, img: &SignalImage| -> Result<()> {
                    let plane = img.width * img.height;
                    for c in 0..img.channels {
                        let suffix = match (img.channels, c) {
                            (1, _) => String::new(),
                            (_, 0) => "/depth".into(),
                            (_, 1) => "/shear_x".into(),
                            _ => "/shear_y".into(),
                        };
                        rec.log_static(
                            format!("{base}/{name}{suffix}"),
                            &rerun::Image::from_elements(
                                &img.values[c * plane..(c + 1) * plane],
                                [img.width as u32, img.height as u32],
                                ColorModel::L,
                            ),
                        )?;
                    }
                    Ok(())
                };
                log("truth".into(), &ex.truth)?;
                for (b, f) in ex.from.iter().enumerate() {
                    if let Some(img) = f {
                        log(format!("from_{}", plots::SENSOR_NAMES[b]), img)?;
                    }
                }
            }
        }
    }
    crate::recording::finish(rec, tmp, path)
}
