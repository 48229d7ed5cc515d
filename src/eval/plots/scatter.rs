//! Scatter panels (2-D embeddings).

use std::path::Path;

use anyhow::{Context, Result};
use plotters::prelude::*;

use super::*;

/// One scatter panel: its title, 2-D points and each point's class index (into class_names).
#[derive(Clone, Debug, Default)]
pub struct ScatterPanel {
    /// Title drawn above the panel.
    pub title: String,
    /// The 2-D points (e.g. a t-SNE embedding); non-finite points are skipped.
    pub points: Vec<[f32; 2]>,
    /// Class index of each point; a point without one is drawn grey.
    pub class: Vec<u8>,
}

/// Scatter panels in a row (wrap to a second row beyond 4 panels), each with its own
/// auto-ranged axes (t-SNE axes carry no units: hide tick labels or keep them small), points
/// coloured by class (class k < 3 uses the sensor colours; more classes get further distinct
/// colours), small filled circles, a legend with the class names.
///
/// Tick labels are hidden; each panel is framed. Points are drawn in a fixed pseudo-random
/// order so that no class systematically covers another; the dot radius shrinks as the
/// number of points grows. Each panel is 350 x 350 px, up to 4 per row; the title and the
/// legend strip come on top.
pub fn scatter_panels(
    path: &Path,
    title: &str,
    panels: &[ScatterPanel],
    class_names: &[String],
) -> Result<()> {
    ensure_font().with_context(|| format!("{}: cannot draw", path.display()))?;
    const PANEL: u32 = 350;
    let n = panels.len().max(1);
    let cols = n.min(4);
    let rows = n.div_ceil(cols);
    let width = PANEL * cols as u32;
    let legend: Vec<LegendItem> = class_names
        .iter()
        .enumerate()
        .map(|(k, name)| LegendItem {
            label: name.clone(),
            color: class_color(k),
            marker: Marker::Dot,
        })
        .collect();
    let height = TITLE_H + legend_height(&legend, width) + PANEL * rows as u32;
    render(path, (width, height), |root| {
        let area = draw_title(root, title)?;
        let area = draw_legend(&area, &legend)?;
        let cells = area.split_evenly((rows, cols));
        if panels.is_empty() {
            return draw_scatter_panel(&cells[0], &ScatterPanel::default());
        }
        for (panel, cell) in panels.iter().zip(&cells) {
            draw_scatter_panel(cell, panel)?;
        }
        Ok(())
    })
}

fn draw_scatter_panel(area: &Root, panel: &ScatterPanel) -> Result<()> {
    let pts: Vec<(usize, f64, f64)> = panel
        .points
        .iter()
        .enumerate()
        .filter(|(_, p)| p[0].is_finite() && p[1].is_finite())
        .map(|(i, p)| (i, p[0] as f64, p[1] as f64))
        .collect();
    let bounds = |sel: fn(&(usize, f64, f64)) -> f64| {
        let (lo, hi) = pts
            .iter()
            .map(sel)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
        let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (0.0, 1.0) };
        let pad = ((hi - lo) * 0.05).max(1e-6);
        (lo - pad, hi + pad)
    };
    let (x0, x1) = bounds(|p| p.1);
    let (y0, y1) = bounds(|p| p.2);
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, font(LABEL_SIZE + 1))
        .margin(10)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(pe)?;
    chart
        .plotting_area()
        .draw(&Rectangle::new([(x0, y0), (x1, y1)], GREY.stroke_width(1)))
        .map_err(pe)?;
    if pts.is_empty() {
        return no_data(&chart.plotting_area().strip_coord_spec());
    }
    let radius = match pts.len() {
        0..=500 => 3,
        501..=4000 => 2,
        _ => 1,
    };
    let mut order: Vec<usize> = (0..pts.len()).collect();
    order.sort_by_key(|&j| (pts[j].0 as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
    chart
        .draw_series(order.iter().map(|&j| {
            let (i, x, y) = pts[j];
            let color = panel
                .class
                .get(i)
                .map_or(NAN_COLOR, |&k| class_color(k as usize));
            Circle::new((x, y), radius, color.mix(0.85).filled())
        }))
        .map_err(pe)?;
    Ok(())
}
