//! Grouped bar charts.

use std::path::Path;

use anyhow::{Context, Result};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use super::*;

/// What a [`grouped_bars`] chart shows.
#[derive(Debug, Clone, Copy)]
pub struct Bars<'a> {
    /// Title above the chart.
    pub title: &'a str,
    /// Y axis label (` (%)` is appended when `percent` and the label has no `%`).
    pub y_label: &'a str,
    /// The groups along x.
    pub groups: &'a [String],
    /// The variants: one bar each per group, legend entries.
    pub variants: &'a [String],
    /// `values[g][v]`: mean and optional spread (drawn as mean ± spread).
    pub values: &'a [Vec<(f64, Option<f64>)>],
    /// The y range, in the data's units.
    pub y_range: (f64, f64),
    /// Values are fractions shown as percent.
    pub percent: bool,
    /// A dashed horizontal reference line and its label (e.g. chance).
    pub reference: Option<(f64, &'a str)>,
}

/// Grouped bar chart: x axis = groups (e.g. "D-E", "E-F", "F-D", or "Self", "Cross"), within
/// each group one bar per variant (variants get fixed distinct colours by index, legend shows
/// variant names). values[g][v] = (mean, optional spread); the spread is drawn as an error bar
/// (mean ± spread). NaN means missing: no bar, no error. Optional horizontal dashed reference
/// line with its label (e.g. chance level 0.333 "chance"). The numeric value printed above
/// each bar (2 decimals, or as given by `percent`: if true the y axis and labels are in
/// percent, multiply by 100 for display).
///
/// `y_range` and `reference` are in the data's units (fractions when `percent`). Missing
/// rows or entries of `values` count as NaN; bars and error bars are clipped to `y_range`.
/// Bars start at 0, or at the bottom of `y_range` when 0 is outside it. The figure is 900 x
/// 500 px, wider for many bars, taller for a legend of more than one row. Percent values are
/// printed with 1 decimal.
pub fn grouped_bars(path: &Path, b: &Bars) -> Result<()> {
    ensure_font().with_context(|| format!("{}: cannot draw", path.display()))?;
    let legend: Vec<LegendItem> = b
        .variants
        .iter()
        .enumerate()
        .map(|(v, name)| LegendItem {
            label: name.clone(),
            color: variant_color(v),
            marker: Marker::Square,
        })
        .collect();
    let bars = b.groups.len() * b.variants.len().max(1);
    let width = 900u32.max(120 + bars as u32 * 56 + b.groups.len() as u32 * 30);
    let height = 500 + legend_height(&legend, width).saturating_sub(LEGEND_ROW_H);
    render(path, (width, height), |root| {
        let area = draw_title(root, b.title)?;
        let area = draw_legend(&area, &legend)?;
        draw_bars(root, &area, b)
    })
}

fn draw_bars(root: &Root, area: &Root, b: &Bars) -> Result<()> {
    let Bars {
        y_label,
        groups,
        variants,
        values,
        y_range,
        percent,
        reference,
        ..
    } = *b;
    let scale = if percent { 100.0 } else { 1.0 };
    let (lo, hi) = sane_range((y_range.0 * scale, y_range.1 * scale));
    let ng = groups.len();
    let nv = variants.len();
    let y_desc = if percent && !y_label.contains('%') {
        format!("{y_label} (%)")
    } else {
        y_label.to_string()
    };
    let x_max = ng.max(1) as f64;
    let right = match reference {
        Some((_, label)) => 20.max(text_size(label, TICK_SIZE).0 + 14),
        None => 20,
    };
    let mut chart = ChartBuilder::on(area)
        .margin_left(10)
        .margin_right(right)
        .margin_top(16)
        .margin_bottom(10)
        .x_label_area_size(40)
        .y_label_area_size(72)
        .build_cartesian_2d(0.0..x_max, lo..hi)
        .map_err(pe)?;
    let y_fmt = |y: &f64| tick_label(*y);
    chart
        .configure_mesh()
        .disable_x_mesh()
        .light_line_style(TRANSPARENT)
        .bold_line_style(RGBColor(225, 225, 225))
        .x_labels(0)
        .y_labels(8)
        .y_label_formatter(&y_fmt)
        .y_label_style(font(TICK_SIZE))
        .y_desc(y_desc)
        .axis_desc_style(font(LABEL_SIZE))
        .draw()
        .map_err(pe)?;
    // Group names centred under their groups (the f64 axis has no categorical labels).
    let group_style = text_style(LABEL_SIZE, BLACK, HPos::Center, VPos::Top);
    for (g, name) in groups.iter().enumerate() {
        let (x, y) = chart.backend_coord(&(g as f64 + 0.5, lo));
        root.draw(&PathElement::new(
            vec![(x, y), (x, y + 5)],
            BLACK.stroke_width(1),
        ))
        .map_err(pe)?;
        root.draw_text(name, &group_style, (x, y + 10))
            .map_err(pe)?;
    }

    let base = 0.0f64.clamp(lo, hi);
    let clip = |y: f64| y.clamp(lo, hi);
    let bar_w = 0.8 / nv.max(1) as f64;
    let value_style = text_style(VALUE_SIZE, BLACK, HPos::Center, VPos::Bottom);
    let mut any = false;
    for g in 0..ng {
        for v in 0..nv {
            let (mean, spread) = values
                .get(g)
                .and_then(|row| row.get(v))
                .copied()
                .unwrap_or((f64::NAN, None));
            if !mean.is_finite() {
                continue;
            }
            any = true;
            let m = mean * scale;
            let x0 = g as f64 + 0.1 + v as f64 * bar_w;
            let (xa, xb) = (x0 + 0.06 * bar_w, x0 + 0.94 * bar_w);
            let xc = x0 + 0.5 * bar_w;
            let color = variant_color(v);
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(xa, base), (xb, clip(m))],
                    color.filled(),
                )))
                .map_err(pe)?;
            let mut top = m;
            if let Some(s) = spread.filter(|s| s.is_finite()) {
                let s = s.abs() * scale;
                let (e0, e1) = (clip(m - s), clip(m + s));
                let cap = 0.2 * bar_w;
                let stroke = BLACK.stroke_width(2);
                chart
                    .draw_series([
                        PathElement::new(vec![(xc, e0), (xc, e1)], stroke),
                        PathElement::new(vec![(xc - cap, e0), (xc + cap, e0)], stroke),
                        PathElement::new(vec![(xc - cap, e1), (xc + cap, e1)], stroke),
                    ])
                    .map_err(pe)?;
                top = top.max(m + s);
            }
            let label = if percent {
                format!("{m:.1}")
            } else {
                format!("{m:.2}")
            };
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at((xc, clip(top.max(base))))
                        + Text::new(label, (0, -3), value_style.clone()),
                ))
                .map_err(pe)?;
        }
    }

    if let Some((r, label)) = reference {
        let r = r * scale;
        if r.is_finite() && r >= lo && r <= hi {
            chart
                .draw_series(DashedLineSeries::new(
                    [(0.0, r), (x_max, r)],
                    8,
                    5,
                    GREY.stroke_width(2),
                ))
                .map_err(pe)?;
            // The label sits in the right margin, level with the line, clear of the bars.
            let (x, y) = chart.backend_coord(&(x_max, r));
            let style = text_style(TICK_SIZE, GREY, HPos::Left, VPos::Center);
            root.draw_text(label, &style, (x + 6, y)).map_err(pe)?;
        }
    }
    if !any {
        no_data(&chart.plotting_area().strip_coord_spec())?;
    }
    Ok(())
}
