//! The study's figures (`figures/*.png`): alignment bars, cosine distributions, transitive
//! alignment, sensor probe, objects, t-SNE and reconstructions.

use std::path::Path;

use anyhow::Result;

use crate::dataset::pairing::PairDataset;
use crate::eval::ModelMetrics;

use super::Evals;
use super::report::*;
use super::stats::*;
use crate::config::reproduce::ReproduceConfig;
use crate::eval::draw::{self, PAIR_LABELS};
use crate::eval::plots;
use anyhow::Context;

pub(super) fn mean_spread(s: &Stat) -> (f64, Option<f64>) {
    (s.mean.unwrap_or(f64::NAN), s.std.filter(|_| s.n > 1))
}

pub(super) fn write_figures(
    report: &Report,
    rcfg: &ReproduceConfig,
    seeds: &[u64],
    evals: &Evals,
    out: &Path,
) -> Result<()> {
    let fig = out.join("figures");
    std::fs::create_dir_all(&fig).with_context(|| format!("{}: cannot create", fig.display()))?;
    let names: Vec<String> = report
        .variants
        .iter()
        .map(|v| v.objective.name().to_string())
        .collect();
    let groups: Vec<String> = PAIR_LABELS.map(String::from).to_vec();
    let bars: Vec<Vec<(f64, Option<f64>)>> = PairDataset::ALL
        .iter()
        .map(|p| {
            report
                .variants
                .iter()
                .map(|v| mean_spread(&v.summary.pair_cosine[*p]))
                .collect()
        })
        .collect();
    plots::grouped_bars(
        &fig.join("alignment.png"),
        &plots::Bars {
            title: "Positive-pair cosine (validation)",
            y_label: "cosine similarity",
            groups: &groups,
            variants: &names,
            values: &bars,
            y_range: (-0.2, 1.05),
            percent: false,
            reference: None,
        },
    )?;
    let s0 = seeds[0];
    let with_untrained: Vec<String> = std::iter::once("untrained".to_string())
        .chain(names.iter().cloned())
        .collect();
    let first = &evals[&(s0, rcfg.variants[0], false)];
    let samples: Vec<Vec<Vec<f32>>> = PairDataset::ALL
        .iter()
        .map(|p| {
            std::iter::once(first.untrained.pair_cosine[*p].values.clone())
                .chain(rcfg.variants.iter().map(|o| {
                    evals[&(s0, *o, false)].trained.pair_cosine[*p]
                        .values
                        .clone()
                }))
                .collect()
        })
        .collect();
    plots::distributions(
        &fig.join("cosine-distributions.png"),
        &plots::Distributions {
            title: &format!("Positive-pair cosine distributions (validation, seed {s0})"),
            x_label: "cosine similarity",
            groups: &groups,
            variants: &with_untrained,
            samples: &samples,
            x_range: (-1.0, 1.0),
            bins: 40,
        },
    )?;
    if !rcfg.transitive_variants.is_empty() {
        let tnames: Vec<String> = rcfg
            .transitive_variants
            .iter()
            .map(|o| o.name().to_string())
            .collect();
        let tsamples = vec![
            rcfg.transitive_variants
                .iter()
                .map(|o| evals[&(s0, *o, true)].trained.transitive.values.clone())
                .collect(),
        ];
        plots::distributions(
            &fig.join("transitive.png"),
            &plots::Distributions {
                title: &format!(
                    "Transitive D-F cosine through eFlesh (trained on D-E + E-F, seed {s0})"
                ),
                x_label: "cosine similarity",
                groups: &["D-F via E".to_string()],
                variants: &tnames,
                samples: &tsamples,
                x_range: (-1.0, 1.0),
                bins: 40,
            },
        )?;
    }
    let probe: Vec<(f64, Option<f64>)> =
        std::iter::once(mean_spread(&report.untrained.sensor_probe))
            .chain(
                report
                    .variants
                    .iter()
                    .map(|v| mean_spread(&v.summary.sensor_probe)),
            )
            .collect();
    plots::grouped_bars(
        &fig.join("sensor-probe.png"),
        &plots::Bars {
            title: "Linear sensor-identity probe on frozen latents (lower is more invariant)",
            y_label: "accuracy",
            groups: &["sensor probe".to_string()],
            variants: &with_untrained,
            values: &[probe],
            y_range: (0.0, 1.05),
            percent: true,
            reference: Some((1.0 / 3.0, "chance")),
        },
    )?;
    let chance = report
        .variants
        .iter()
        .flat_map(|v| v.seeds.iter().filter_map(|h| h.object_chance))
        .next();
    let objects: Vec<Vec<(f64, Option<f64>)>> = [
        (&|s: &Summary| s.object_self) as &dyn Fn(&Summary) -> Stat,
        &|s: &Summary| s.object_cross,
    ]
    .iter()
    .map(|f| {
        report
            .variants
            .iter()
            .map(|v| mean_spread(&f(&v.summary)))
            .collect()
    })
    .collect();
    plots::grouped_bars(
        &fig.join("objects.png"),
        &plots::Bars {
            title: "Object classification on frozen latents (unseen trajectories)",
            y_label: "accuracy",
            groups: &["self".to_string(), "cross".to_string()],
            variants: &names,
            values: &objects,
            y_range: (0.0, 1.05),
            percent: true,
            reference: chance.map(|c| (c, "chance")),
        },
    )?;
    let models: Vec<(String, &ModelMetrics)> =
        std::iter::once(("untrained".to_string(), &first.untrained))
            .chain(
                rcfg.variants
                    .iter()
                    .map(|o| (o.name().to_string(), &evals[&(s0, *o, false)].trained)),
            )
            .collect();
    let refs: Vec<(&str, &ModelMetrics)> = models.iter().map(|(n, m)| (n.as_str(), *m)).collect();
    draw::tsne_figure(
        &fig.join("tsne.png"),
        &format!("t-SNE of validation latents by sensor, before and after training (seed {s0})"),
        &refs,
    )?;
    for o in &rcfg.variants {
        if let Some(r) = &evals[&(s0, *o, false)].trained.reconstruction {
            draw::recon_grid(
                &fig.join(format!("reconstruction-{}.png", o.name())),
                &format!("Self- and cross-reconstruction, {} (seed {s0})", o.name()),
                r,
            )?;
        }
    }
    #[cfg(feature = "rerun")]
    draw::recording(&models, &out.join("report.rrd"))?;
    Ok(())
}
