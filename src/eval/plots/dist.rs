//! Distributions: histograms per variant, one panel per group.

use std::path::Path;

use anyhow::{Context, Result};
use plotters::prelude::*;

use super::*;

/// Histogram of one variant in one group.
struct Hist {
    /// Fraction of the finite samples in each bin (values outside the range in the edge bins).
    fractions: Vec<f64>,
    /// Mean of the finite samples.
    mean: f64,
}

fn histogram(samples: &[f32], (lo, hi): (f64, f64), bins: usize) -> Option<Hist> {
    let finite: Vec<f64> = samples
        .iter()
        .filter(|s| s.is_finite())
        .map(|&s| s as f64)
        .collect();
    if finite.is_empty() {
        return None;
    }
    let mut counts = vec![0usize; bins];
    let w = (hi - lo) / bins as f64;
    for &s in &finite {
        let b = ((s - lo) / w).floor().clamp(0.0, (bins - 1) as f64) as usize;
        counts[b] += 1;
    }
    let n = finite.len() as f64;
    Some(Hist {
        fractions: counts.iter().map(|&c| c as f64 / n).collect(),
        mean: finite.iter().sum::<f64>() / n,
    })
}

/// What a [`distributions`] figure shows.
#[derive(Debug, Clone, Copy)]
pub struct Distributions<'a> {
    /// Title above the panels.
    pub title: &'a str,
    /// X axis label.
    pub x_label: &'a str,
    /// One panel per group.
    pub groups: &'a [String],
    /// One histogram per variant in each panel, legend entries.
    pub variants: &'a [String],
    /// `samples[g][v]`: that group's samples of that variant (may be empty).
    pub samples: &'a [Vec<Vec<f32>>],
    /// The x range of the histograms.
    pub x_range: (f64, f64),
    /// Bins per histogram (0 counts as 1).
    pub bins: usize,
}

/// Distributions: one panel per group side by side (e.g. per pair dataset); in each panel a
/// histogram per variant over x_range with `bins` bins, drawn as step outlines (or
/// semi-transparent filled), normalized to density or fraction (state which on the y axis),
/// with each variant's mean as a dashed vertical line in the same colour. samples[g][v] is
/// that group's samples for that variant (may be empty: skip it). Legend of variants.
///
/// Histograms are step outlines over a light fill, normalised to the fraction of the
/// variant's finite samples per bin (the y axis says so); samples outside `x_range` count in
/// the edge bins, NaNs are ignored, and the mean is of all finite samples (its line is drawn
/// only if it lies inside `x_range`). All panels share one y scale. Each panel is 350 px wide,
/// the figure 420 px tall (more for a legend of several rows); `bins` 0 counts as 1.
pub fn distributions(path: &Path, d: &Distributions) -> Result<()> {
    let Distributions {
        title,
        x_label,
        groups,
        variants,
        samples,
        x_range,
        bins,
    } = *d;
    ensure_font().with_context(|| format!("{}: cannot draw", path.display()))?;
    let (lo, hi) = sane_range(x_range);
    let bins = bins.max(1);
    let hists: Vec<Vec<Option<Hist>>> = (0..groups.len())
        .map(|g| {
            (0..variants.len())
                .map(|v| {
                    samples
                        .get(g)
                        .and_then(|row| row.get(v))
                        .and_then(|s| histogram(s, (lo, hi), bins))
                })
                .collect()
        })
        .collect();
    let peak = hists
        .iter()
        .flatten()
        .flatten()
        .flat_map(|h| h.fractions.iter().copied())
        .fold(0.0f64, f64::max);
    let y_max = if peak > 0.0 { peak * 1.12 } else { 1.0 };

    let mut legend: Vec<LegendItem> = variants
        .iter()
        .enumerate()
        .map(|(v, name)| LegendItem {
            label: name.clone(),
            color: variant_color(v),
            marker: Marker::Square,
        })
        .collect();
    if !legend.is_empty() {
        legend.push(LegendItem {
            label: "mean".into(),
            color: GREY,
            marker: Marker::Dash,
        });
    }
    let panels = groups.len().max(1);
    let width = 350 * panels as u32;
    let height = 420 + legend_height(&legend, width).saturating_sub(LEGEND_ROW_H);
    render(path, (width, height), |root| {
        let area = draw_title(root, title)?;
        let area = draw_legend(&area, &legend)?;
        let cells = area.split_evenly((1, panels));
        if groups.is_empty() {
            let spec = DistPanel {
                title: "",
                x_label,
                hists: &[],
                x: (lo, hi),
                y_max,
                bins,
            };
            return draw_dist_panel(&cells[0], &spec);
        }
        for (g, cell) in cells.iter().enumerate() {
            let spec = DistPanel {
                title: &groups[g],
                x_label,
                hists: &hists[g],
                x: (lo, hi),
                y_max,
                bins,
            };
            draw_dist_panel(cell, &spec)?;
        }
        Ok(())
    })
}

/// What one panel of [`distributions`] shows.
struct DistPanel<'a> {
    title: &'a str,
    x_label: &'a str,
    hists: &'a [Option<Hist>],
    x: (f64, f64),
    y_max: f64,
    bins: usize,
}

fn draw_dist_panel(area: &Root, p: &DistPanel) -> Result<()> {
    let (lo, hi) = p.x;
    let mut chart = ChartBuilder::on(area)
        .caption(p.title, font(LABEL_SIZE + 2))
        .margin(10)
        .x_label_area_size(44)
        .y_label_area_size(64)
        .build_cartesian_2d(lo..hi, 0.0..p.y_max)
        .map_err(pe)?;
    let fmt = |v: &f64| tick_label(*v);
    chart
        .configure_mesh()
        .light_line_style(TRANSPARENT)
        .bold_line_style(RGBColor(230, 230, 230))
        .x_labels(6)
        .y_labels(6)
        .x_label_formatter(&fmt)
        .y_label_formatter(&fmt)
        .label_style(font(TICK_SIZE))
        .x_desc(p.x_label)
        .y_desc("fraction per bin")
        .axis_desc_style(font(LABEL_SIZE))
        .draw()
        .map_err(pe)?;
    let bw = (hi - lo) / p.bins as f64;
    let edge = |b: usize| lo + b as f64 * bw;
    let mut any = false;
    for (v, h) in p.hists.iter().enumerate() {
        let Some(h) = h else { continue };
        any = true;
        let color = variant_color(v);
        chart
            .draw_series(
                h.fractions
                    .iter()
                    .enumerate()
                    .filter(|(_, f)| **f > 0.0)
                    .map(|(b, &f)| {
                        Rectangle::new([(edge(b), 0.0), (edge(b + 1), f)], color.mix(0.15).filled())
                    }),
            )
            .map_err(pe)?;
        let mut steps = vec![(lo, 0.0)];
        for (b, &f) in h.fractions.iter().enumerate() {
            steps.push((edge(b), f));
            steps.push((edge(b + 1), f));
        }
        steps.push((hi, 0.0));
        chart
            .draw_series(LineSeries::new(steps, color.stroke_width(2)))
            .map_err(pe)?;
        if h.mean >= lo && h.mean <= hi {
            chart
                .draw_series(DashedLineSeries::new(
                    [(h.mean, 0.0), (h.mean, p.y_max)],
                    7,
                    4,
                    color.stroke_width(2),
                ))
                .map_err(pe)?;
        }
    }
    if !any {
        no_data(&chart.plotting_area().strip_coord_spec())?;
    }
    Ok(())
}
