//! Scaling curves: the study's metrics against the amount of training data at fixed compute,
//! and against compute at fixed data. How much data and compute a question needs is what
//! they tell a researcher.

use std::path::{Path, PathBuf};

use anyhow::Result;
use serde::{Deserialize, Serialize};

use super::stats::{Headline, headline};
use super::{Stage, Stages};
use crate::config::reproduce::ScalingConfig;
use crate::config::train::Objective;
use crate::dataset::PairDataset;
use crate::eval::plots::{self, Bars};
use crate::train::TrainConfig;
use crate::train::data::TrainData;

/// One point of a curve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScalingPoint {
    /// Training trajectories per pair dataset (None: all of them).
    pub trajectories: Option<usize>,
    /// Total training steps.
    pub steps: usize,
    /// The run folder.
    pub run: PathBuf,
    /// Its numbers (`transitive` is this model's own D-F cosine through the eFlesh bridge).
    pub numbers: Headline,
}

/// Both curves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scaling {
    /// The seed every point trained at.
    pub seed: u64,
    /// The objective.
    pub variant: Objective,
    /// Training trajectories per pair dataset available in the dataset (the largest pair).
    pub available_trajectories: usize,
    /// Against data, at fixed steps.
    pub data: Vec<ScalingPoint>,
    /// Against steps, with all the training data.
    pub compute: Vec<ScalingPoint>,
}

/// Trains and evaluates every point of `sc` at `seed` (each resumable like the study's runs).
pub(super) fn run(
    ctx: &Stage,
    stages: &Stages,
    sc: &ScalingConfig,
    base: TrainConfig,
    seed: u64,
) -> Result<Scaling> {
    let mut cfg = base;
    cfg.loss.objective = sc.variant;
    cfg.pairs = PairDataset::ALL.to_vec();
    let data = TrainData::open(ctx.data_dir, &cfg.pairs, cfg.model.daimon_resolution)?;
    let full_steps = data.step_plan(cfg.batch_size).1;
    let available = data
        .pairs
        .iter()
        .map(|p| p.train_trajectories().len())
        .max()
        .unwrap_or(0);
    drop(data);
    let epochs = cfg.epochs;
    let per_epoch = |total: usize| total.div_ceil(epochs).max(1);
    let fixed = sc.fixed_steps.unwrap_or(full_steps * epochs);
    let dir = ctx
        .out
        .join("runs")
        .join(format!("seed-{seed}"))
        .join("scaling");
    let point = |trajectories: Option<usize>, steps: usize, name: String| -> Result<_> {
        let mut c = cfg.clone();
        c.train_trajectories = trajectories;
        c.steps_per_epoch = Some(per_epoch(steps));
        let run = dir.join(name);
        ctx.train(stages, &run, &c, seed)?;
        let e = ctx.evaluate(stages, &run)?;
        Ok(ScalingPoint {
            trajectories,
            steps: per_epoch(steps) * epochs,
            run,
            numbers: headline(seed, &e.trained, Some(&e.trained)),
        })
    };
    let data_curve = sc
        .trajectories
        .iter()
        .map(|&n| point(Some(n), fixed, format!("trajectories-{n}")))
        .collect::<Result<Vec<_>>>()?;
    let compute = sc
        .steps
        .iter()
        .map(|&s| point(None, s, format!("steps-{s}")))
        .collect::<Result<Vec<_>>>()?;
    Ok(Scaling {
        seed,
        variant: sc.variant,
        available_trajectories: available,
        data: data_curve,
        compute,
    })
}

fn label(p: &ScalingPoint, data: bool) -> String {
    if data {
        p.trajectories
            .map_or("all".to_string(), |n| format!("{n} traj."))
    } else {
        format!("{} steps", p.steps)
    }
}

/// `figures/scaling-data.png` and `figures/scaling-compute.png`: object classification
/// (self, cross) and the sensor probe at each point.
pub(super) fn figures(s: &Scaling, fig: &Path) -> Result<()> {
    let variants: Vec<String> = ["objects, self", "objects, cross", "sensor probe"]
        .map(String::from)
        .to_vec();
    for (points, data, name, what) in [
        (
            &s.data,
            true,
            "scaling-data.png",
            "training trajectories per pair dataset",
        ),
        (&s.compute, false, "scaling-compute.png", "training steps"),
    ] {
        if points.is_empty() {
            continue;
        }
        let groups: Vec<String> = points.iter().map(|p| label(p, data)).collect();
        let values: Vec<Vec<(f64, Option<f64>)>> = points
            .iter()
            .map(|p| {
                [
                    p.numbers.object_self,
                    p.numbers.object_cross,
                    p.numbers.sensor_probe,
                ]
                .map(|v| (v.unwrap_or(f64::NAN), None))
                .to_vec()
            })
            .collect();
        let title = format!("{} against {what} (seed {})", s.variant.name(), s.seed);
        plots::grouped_bars(
            &fig.join(name),
            &Bars {
                title: &title,
                y_label: "accuracy",
                groups: &groups,
                variants: &variants,
                values: &values,
                y_range: (0.0, 1.05),
                percent: true,
                reference: None,
            },
        )?;
    }
    Ok(())
}

/// The report's section.
pub(super) fn markdown(s: &Scaling, out: &mut String) {
    use std::fmt::Write as _;
    let pct = super::stats::pct;
    let num = super::stats::fmt;
    let _ = writeln!(
        out,
        "\n## Scaling ({}, seed {}; {} training trajectories per pair dataset available)\n",
        s.variant.name(),
        s.seed,
        s.available_trajectories
    );
    for (points, data, head) in [
        (&s.data, true, "Against data, at fixed steps"),
        (&s.compute, false, "Against steps, with all the data"),
    ] {
        if points.is_empty() {
            continue;
        }
        let _ = writeln!(
            out,
            "{head}:\n\n| point | steps | objects self | objects cross | sensor probe | D-F \
             cosine via E | self-recon of g(mu) D / E / F | training-median predictor D / E \
             / F | KL D / E / F (nats) | active units D / E / F |\n|---|---|---|---|---|---|---|\
             ---|---|---|"
        );
        for p in points {
            let h = &p.numbers;
            let three = |v: &[Option<f64>; 3], f: &dyn Fn(f64) -> String| {
                v.iter()
                    .map(|x| x.map_or("—".to_string(), f))
                    .collect::<Vec<_>>()
                    .join(" / ")
            };
            let _ = writeln!(
                out,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                label(p, data),
                p.steps,
                pct(h.object_self),
                pct(h.object_cross),
                pct(h.sensor_probe),
                num(h.transitive),
                three(&h.latent_recon_self, &|x| format!("{x:.3}")),
                three(&h.latent_recon_median, &|x| format!("{x:.3}")),
                three(&h.latent_kl, &|x| format!("{x:.2}")),
                three(&h.active_units, &|x| format!("{x:.0}")),
            );
        }
        let fig = if data {
            "scaling-data"
        } else {
            "scaling-compute"
        };
        let _ = writeln!(out, "\n![{fig}](figures/{fig}.png)\n");
    }
}
