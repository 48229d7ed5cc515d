//! Figures for the evaluation report, written as PNG files with plotters' bitmap backend.
//!
//! Four kinds of figure cover what the report shows:
//!
//! - [`grouped_bars`]: a metric per group (pair dataset, or self / cross sensor) and per
//!   variant (model or ablation), with error bars, the value printed above each bar and an
//!   optional dashed reference line (chance level).
//! - [`distributions`]: one panel per group with a histogram per variant (step outline over a
//!   light fill, as the fraction of that variant's samples per bin) and each variant's mean as
//!   a dashed vertical line, e.g. positive-pair cosine similarities.
//! - [`scatter_panels`]: 2-D embeddings (t-SNE) side by side, points coloured by class; the
//!   three sensors always get the colours of [`SENSOR_NAMES`] order.
//! - [`image_grid`]: a grid of small images (observations, reconstructions, differences) on a
//!   sequential or a diverging colour map, with row and column labels.
//!
//! Text uses DejaVu Sans, compiled into the binary and registered with plotters on first use,
//! so no system font is needed. Every function writes one file, creates its parent folder if
//! needed, and draws a labelled "no data" figure rather than failing on empty input.

use std::path::Path;
use std::sync::OnceLock;

use anyhow::{Context, Result, anyhow, bail};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Names of the three sensors in class order, and their fixed colours (use the same colour
/// for a sensor in every figure).
///
/// Class `k < 3` in [`scatter_panels`] is sensor `SENSOR_NAMES[k]` and is drawn in that
/// sensor's colour: Daimon blue, eFlesh orange, FlexiTac green.
pub const SENSOR_NAMES: [&str; 3] = ["Daimon", "eFlesh", "FlexiTac"];

/// Colours of the sensors, in [`SENSOR_NAMES`] order (Okabe-Ito blue, orange, green).
pub const SENSOR_COLORS: [RGBColor; 3] = [
    RGBColor(0, 114, 178),
    RGBColor(230, 159, 0),
    RGBColor(0, 158, 115),
];

/// Colours of classes beyond the three sensors (then generated hues).
const EXTRA_CLASS_COLORS: [RGBColor; 5] = [
    RGBColor(204, 121, 167),
    RGBColor(86, 180, 233),
    RGBColor(213, 94, 0),
    RGBColor(60, 60, 60),
    RGBColor(170, 170, 0),
];

/// Colours of variants (models, ablations) by index; deliberately not the sensor colours.
const VARIANT_COLORS: [RGBColor; 8] = [
    RGBColor(68, 68, 170),
    RGBColor(204, 85, 102),
    RGBColor(68, 170, 153),
    RGBColor(204, 170, 51),
    RGBColor(136, 34, 85),
    RGBColor(102, 170, 221),
    RGBColor(119, 119, 51),
    RGBColor(150, 150, 150),
];

/// Font family name under which the embedded font is registered; all text uses it.
const FONT: &str = "sans-serif";
static FONT_BYTES: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

const TITLE_SIZE: u32 = 24;
const LABEL_SIZE: u32 = 16;
const TICK_SIZE: u32 = 14;
const VALUE_SIZE: u32 = 14;
const LEGEND_SIZE: u32 = 15;
/// Height of the title strip at the top of every figure.
const TITLE_H: u32 = 40;
/// Height of one row of the legend strip.
const LEGEND_ROW_H: u32 = 26;
const GREY: RGBColor = RGBColor(110, 110, 110);
const LIGHT_GREY: RGBColor = RGBColor(200, 200, 200);
const NAN_COLOR: RGBColor = RGBColor(128, 128, 128);

/// Registers the embedded font once per process.
fn ensure_font() -> Result<()> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES)
                .map_err(|_| "cannot register the embedded DejaVu Sans font".to_string())
        })
        .clone()
        .map_err(anyhow::Error::msg)
}

/// Maps a plotters drawing error to anyhow.
fn pe<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> anyhow::Error {
    match e {
        DrawingAreaErrorKind::BackendError(b) => anyhow!("backend error: {b}"),
        DrawingAreaErrorKind::SharingError => anyhow!("drawing backend is busy"),
        DrawingAreaErrorKind::LayoutError => anyhow!("bad layout"),
    }
}

type Root<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// Common frame of every public function: font, parent folder, backend of `size`, `draw`,
/// present, and a check that the file exists; errors name the file.
fn render(path: &Path, size: (u32, u32), draw: impl FnOnce(&Root) -> Result<()>) -> Result<()> {
    ensure_font().with_context(|| format!("{}: cannot draw", path.display()))?;
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)
            .with_context(|| format!("{}: cannot create the folder", path.display()))?;
    }
    let (w, h) = (size.0.max(1), size.1.max(1));
    let result = {
        let root = BitMapBackend::new(path, (w, h)).into_drawing_area();
        root.fill(&WHITE)
            .map_err(pe)
            .and_then(|_| draw(&root))
            .and_then(|_| root.present().map_err(pe))
    };
    result.map_err(|e| anyhow!("{}: cannot draw: {e:#}", path.display()))?;
    if !path.is_file() {
        bail!("{}: cannot draw: the file was not written", path.display());
    }
    Ok(())
}

fn font(size: u32) -> FontDesc<'static> {
    (FONT, size).into_font()
}

fn text_style(size: u32, color: RGBColor, h: HPos, v: VPos) -> TextStyle<'static> {
    font(size).color(&color).pos(Pos::new(h, v))
}

/// Width and height of `text` in pixels (a rough estimate if the font cannot lay it out).
fn text_size(text: &str, size: u32) -> (u32, u32) {
    font(size)
        .box_size(text)
        .unwrap_or((text.chars().count() as u32 * size * 3 / 5, size))
}

/// Colour of class `k`: the sensor colours, then fixed extras, then generated hues.
fn class_color(k: usize) -> RGBColor {
    if k < SENSOR_COLORS.len() {
        return SENSOR_COLORS[k];
    }
    let j = k - SENSOR_COLORS.len();
    if j < EXTRA_CLASS_COLORS.len() {
        return EXTRA_CLASS_COLORS[j];
    }
    let hue = ((j as f64) * 0.618_034).fract();
    let (r, g, b) = HSLColor(hue, 0.65, 0.45).to_backend_color().rgb;
    RGBColor(r, g, b)
}

/// Colour of variant `v`.
fn variant_color(v: usize) -> RGBColor {
    VARIANT_COLORS[v % VARIANT_COLORS.len()]
}

/// A usable axis range: `r` if finite and increasing, otherwise something around it.
fn sane_range(r: (f64, f64)) -> (f64, f64) {
    let (lo, hi) = r;
    match (lo.is_finite(), hi.is_finite()) {
        (true, true) if hi > lo => (lo, hi),
        (true, true) => (lo.min(hi) - 0.5, lo.min(hi) + 0.5),
        (true, false) => (lo, lo + 1.0),
        (false, true) => (hi - 1.0, hi),
        (false, false) => (0.0, 1.0),
    }
}

/// Tick label with as few decimals as the value needs (at most 3).
fn tick_label(v: f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

/// Draws "no data" in the middle of `area`.
fn no_data(area: &Root) -> Result<()> {
    let (w, h) = area.dim_in_pixel();
    area.draw_text(
        "no data",
        &text_style(LABEL_SIZE + 2, GREY, HPos::Center, VPos::Center),
        (w as i32 / 2, h as i32 / 2),
    )
    .map_err(pe)
}

/// Draws the figure title and returns the area below it.
fn draw_title<'a>(root: &Root<'a>, title: &str) -> Result<Root<'a>> {
    let (w, _) = root.dim_in_pixel();
    let (top, rest) = root.split_vertically(TITLE_H);
    // Long titles in narrow figures get a smaller font rather than being cut off.
    let mut size = TITLE_SIZE;
    while size > LABEL_SIZE && text_size(title, size).0 + 12 > w {
        size -= 1;
    }
    top.draw_text(
        title,
        &text_style(size, BLACK, HPos::Center, VPos::Center),
        (w as i32 / 2, TITLE_H as i32 / 2),
    )
    .map_err(pe)?;
    Ok(rest)
}

/// Shape of a legend entry's marker.
#[derive(Clone, Copy)]
enum Marker {
    Square,
    Dot,
    Dash,
}

/// One legend entry.
struct LegendItem {
    label: String,
    color: RGBColor,
    marker: Marker,
}

const LEGEND_MARK_W: i32 = 22;
const LEGEND_GAP: i32 = 6;
const LEGEND_SPACING: i32 = 22;

fn legend_item_width(item: &LegendItem) -> i32 {
    LEGEND_MARK_W + LEGEND_GAP + text_size(&item.label, LEGEND_SIZE).0 as i32
}

/// Splits the legend into rows no wider than `width`: indices of the items of each row.
fn legend_rows(items: &[LegendItem], width: u32) -> Vec<Vec<usize>> {
    let avail = width as i32 - 20;
    let mut rows: Vec<Vec<usize>> = Vec::new();
    let mut used = 0;
    for (i, item) in items.iter().enumerate() {
        let w = legend_item_width(item);
        match rows.last_mut() {
            Some(row) if used + LEGEND_SPACING + w <= avail => {
                row.push(i);
                used += LEGEND_SPACING + w;
            }
            _ => {
                rows.push(vec![i]);
                used = w;
            }
        }
    }
    rows
}

/// Height of the legend strip for `items` in a figure `width` wide.
fn legend_height(items: &[LegendItem], width: u32) -> u32 {
    legend_rows(items, width).len() as u32 * LEGEND_ROW_H
}

/// Draws the legend as centred rows at the top of `area`; returns the area below it.
fn draw_legend<'a>(area: &Root<'a>, items: &[LegendItem]) -> Result<Root<'a>> {
    let (w, _) = area.dim_in_pixel();
    let rows = legend_rows(items, w);
    if rows.is_empty() {
        return Ok(area.clone());
    }
    let (strip, rest) = area.split_vertically(rows.len() as u32 * LEGEND_ROW_H);
    let style = text_style(LEGEND_SIZE, BLACK, HPos::Left, VPos::Center);
    for (r, row) in rows.iter().enumerate() {
        let total: i32 = row
            .iter()
            .map(|&i| legend_item_width(&items[i]))
            .sum::<i32>()
            + LEGEND_SPACING * (row.len() as i32 - 1);
        let mut x = (w as i32 - total) / 2;
        let y = r as i32 * LEGEND_ROW_H as i32 + LEGEND_ROW_H as i32 / 2;
        for &i in row {
            let item = &items[i];
            let c = item.color;
            match item.marker {
                Marker::Square => strip.draw(&Rectangle::new(
                    [(x + 4, y - 7), (x + LEGEND_MARK_W - 4, y + 7)],
                    c.filled(),
                )),
                Marker::Dot => strip.draw(&Circle::new((x + LEGEND_MARK_W / 2, y), 5, c.filled())),
                Marker::Dash => strip.draw(&plotters::element::DashedPathElement::new(
                    vec![(x, y), (x + LEGEND_MARK_W, y)],
                    5,
                    3,
                    c.stroke_width(2),
                )),
            }
            .map_err(pe)?;
            strip
                .draw_text(&item.label, &style, (x + LEGEND_MARK_W + LEGEND_GAP, y))
                .map_err(pe)?;
            x += legend_item_width(item) + LEGEND_SPACING;
        }
    }
    Ok(rest)
}

// ---------------------------------------------------------------------------------------------
// Grouped bars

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
#[allow(clippy::too_many_arguments)]
pub fn grouped_bars(
    path: &Path,
    title: &str,
    y_label: &str,
    groups: &[String],
    variants: &[String],
    values: &[Vec<(f64, Option<f64>)>],
    y_range: (f64, f64),
    percent: bool,
    reference: Option<(f64, &str)>,
) -> Result<()> {
    ensure_font().with_context(|| format!("{}: cannot draw", path.display()))?;
    let legend: Vec<LegendItem> = variants
        .iter()
        .enumerate()
        .map(|(v, name)| LegendItem {
            label: name.clone(),
            color: variant_color(v),
            marker: Marker::Square,
        })
        .collect();
    let bars = groups.len() * variants.len().max(1);
    let width = 900u32.max(120 + bars as u32 * 56 + groups.len() as u32 * 30);
    let height = 500 + legend_height(&legend, width).saturating_sub(LEGEND_ROW_H);
    render(path, (width, height), |root| {
        let area = draw_title(root, title)?;
        let area = draw_legend(&area, &legend)?;
        draw_bars(
            root, &area, y_label, groups, variants, values, y_range, percent, reference,
        )
    })
}

#[allow(clippy::too_many_arguments)]
fn draw_bars(
    root: &Root,
    area: &Root,
    y_label: &str,
    groups: &[String],
    variants: &[String],
    values: &[Vec<(f64, Option<f64>)>],
    y_range: (f64, f64),
    percent: bool,
    reference: Option<(f64, &str)>,
) -> Result<()> {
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

// ---------------------------------------------------------------------------------------------
// Distributions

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
#[allow(clippy::too_many_arguments)]
pub fn distributions(
    path: &Path,
    title: &str,
    x_label: &str,
    groups: &[String],
    variants: &[String],
    samples: &[Vec<Vec<f32>>],
    x_range: (f64, f64),
    bins: usize,
) -> Result<()> {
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

// ---------------------------------------------------------------------------------------------
// Scatter panels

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

// ---------------------------------------------------------------------------------------------
// Image grid

/// One image cell: a row-major width x height array of values, shown with a colour map over
/// `range` (values outside are clipped); `diverging` selects a blue-white-red map centred on
/// the middle of the range, otherwise a sequential dark-to-bright map (e.g.
/// black-red-yellow-white or viridis-like).
///
/// Row 0 is drawn at the top. The sequential map is black-red-yellow-white; NaN and missing
/// values are mid grey; a cell with `width` or `height` 0 is drawn as "n/a".
#[derive(Clone, Debug)]
pub struct Cell {
    /// Number of columns of values.
    pub width: usize,
    /// Number of rows of values.
    pub height: usize,
    /// `height` rows of `width` values, row-major.
    pub values: Vec<f32>,
    /// Values mapped to the two ends of the colour map.
    pub range: (f32, f32),
    /// Blue-white-red map centred on the middle of `range` instead of black-red-yellow-white.
    pub diverging: bool,
}

/// Black-red-yellow-white ramp for `t` in [0, 1].
fn heat(t: f64) -> RGBColor {
    let u = |v: f64| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
    RGBColor(u(3.0 * t), u(3.0 * t - 1.0), u(3.0 * t - 2.0))
}

/// Blue-white-red ramp for `t` in [-1, 1].
fn blue_white_red(t: f64) -> RGBColor {
    let t = t.clamp(-1.0, 1.0);
    let u = |v: f64| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
    if t >= 0.0 {
        RGBColor(255, u(1.0 - t), u(1.0 - t))
    } else {
        RGBColor(u(1.0 + t), u(1.0 + t), 255)
    }
}

impl Cell {
    /// Colour of value `v` under this cell's map.
    fn color(&self, v: f32) -> RGBColor {
        if !v.is_finite() {
            return NAN_COLOR;
        }
        let (lo, hi) = (self.range.0 as f64, self.range.1 as f64);
        let t = if lo.is_finite() && hi.is_finite() && hi > lo {
            ((v as f64 - lo) / (hi - lo)).clamp(0.0, 1.0)
        } else {
            0.5
        };
        if self.diverging {
            blue_white_red(2.0 * t - 1.0)
        } else {
            heat(t)
        }
    }
}

/// Side of the square box each cell is drawn into.
const CELL_BOX: u32 = 110;
/// Space between cell boxes.
const CELL_PAD: u32 = 12;
/// Height of the column-label strip.
const COL_LABEL_H: u32 = 30;

/// Pixel layout of an [`image_grid`] figure.
struct GridLayout {
    rows: usize,
    cols: usize,
    /// Width of the row-label column.
    left: u32,
    /// Width of one column (at least a box and its padding, wider for long labels).
    col_w: u32,
    /// Top of the first row of boxes.
    top: u32,
}

impl GridLayout {
    fn new(row_labels: &[String], col_labels: &[String], cells: &[Vec<Option<Cell>>]) -> Self {
        let rows = row_labels.len().max(cells.len());
        let cols = col_labels
            .len()
            .max(cells.iter().map(Vec::len).max().unwrap_or(0));
        let widest = |labels: &[String]| {
            labels
                .iter()
                .map(|l| text_size(l, LABEL_SIZE).0)
                .max()
                .unwrap_or(0)
        };
        let row_w = widest(row_labels);
        let left = if row_w > 0 { row_w + 24 } else { CELL_PAD };
        let col_w = (CELL_BOX + CELL_PAD).max(widest(col_labels) + 12);
        GridLayout {
            rows,
            cols,
            left,
            col_w,
            top: TITLE_H + COL_LABEL_H,
        }
    }

    fn size(&self, title: &str) -> (u32, u32) {
        if self.rows == 0 || self.cols == 0 {
            return ((text_size(title, TITLE_SIZE).0 + 40).max(400), 200);
        }
        let w = self.left + self.cols as u32 * self.col_w + CELL_PAD;
        let w = w.max(text_size(title, TITLE_SIZE).0 + 40);
        let h = self.top + self.rows as u32 * (CELL_BOX + CELL_PAD) + CELL_PAD;
        (w, h)
    }

    /// Top-left pixel of the box of cell (r, c).
    fn box_origin(&self, r: usize, c: usize) -> (i32, i32) {
        let x = self.left + c as u32 * self.col_w + (self.col_w - CELL_BOX) / 2;
        let y = self.top + r as u32 * (CELL_BOX + CELL_PAD) + CELL_PAD / 2;
        (x as i32, y as i32)
    }

    /// Top-left pixel and pixel size of a `w` x `h` image fitted into the box of (r, c),
    /// centred and with its aspect ratio kept.
    fn image_rect(&self, r: usize, c: usize, w: usize, h: usize) -> ((i32, i32), (i32, i32)) {
        let (bx, by) = self.box_origin(r, c);
        let b = CELL_BOX as f64;
        let s = b / w.max(h).max(1) as f64;
        let dw = ((w as f64 * s).round() as i32).clamp(1, CELL_BOX as i32);
        let dh = ((h as f64 * s).round() as i32).clamp(1, CELL_BOX as i32);
        let x = bx + (CELL_BOX as i32 - dw) / 2;
        let y = by + (CELL_BOX as i32 - dh) / 2;
        ((x, y), (dw, dh))
    }
}

/// A grid of image cells: rows x columns; `cells[r][c]` None draws an empty box with the
/// text "n/a". Row labels on the left, column labels on top, a title. Each cell is drawn into
/// a fixed square box (e.g. 110 px) preserving the cell's aspect ratio, each value a filled
/// rectangle (nearest-neighbour blocks), with a thin frame around the cell.
///
/// The grid has as many rows and columns as the longest of the labels and `cells`; missing
/// entries draw as "n/a". Boxes are 110 px with 12 px between them; the figure is sized from
/// the grid plus the widest row label, and columns widen for long column labels.
pub fn image_grid(
    path: &Path,
    title: &str,
    row_labels: &[String],
    col_labels: &[String],
    cells: &[Vec<Option<Cell>>],
) -> Result<()> {
    ensure_font().with_context(|| format!("{}: cannot draw", path.display()))?;
    let layout = GridLayout::new(row_labels, col_labels, cells);
    let size = layout.size(title);
    render(path, size, |root| {
        let body = draw_title(root, title)?;
        if layout.rows == 0 || layout.cols == 0 {
            return no_data(&body);
        }
        let col_style = text_style(LABEL_SIZE, BLACK, HPos::Center, VPos::Center);
        for (c, label) in col_labels.iter().enumerate() {
            let (bx, _) = layout.box_origin(0, c);
            let pos = (bx + CELL_BOX as i32 / 2, (TITLE_H + COL_LABEL_H / 2) as i32);
            root.draw_text(label, &col_style, pos).map_err(pe)?;
        }
        let row_style = text_style(LABEL_SIZE, BLACK, HPos::Right, VPos::Center);
        for (r, label) in row_labels.iter().enumerate() {
            let (_, by) = layout.box_origin(r, 0);
            let pos = (layout.left as i32 - 12, by + CELL_BOX as i32 / 2);
            root.draw_text(label, &row_style, pos).map_err(pe)?;
        }
        for r in 0..layout.rows {
            for c in 0..layout.cols {
                let cell = cells
                    .get(r)
                    .and_then(|row| row.get(c))
                    .and_then(Option::as_ref);
                draw_cell(root, &layout, r, c, cell)?;
            }
        }
        Ok(())
    })
}

fn draw_cell(
    root: &Root,
    layout: &GridLayout,
    r: usize,
    c: usize,
    cell: Option<&Cell>,
) -> Result<()> {
    let Some(cell) = cell.filter(|cell| cell.width > 0 && cell.height > 0) else {
        let (bx, by) = layout.box_origin(r, c);
        let b = CELL_BOX as i32;
        root.draw(&Rectangle::new(
            [(bx, by), (bx + b, by + b)],
            LIGHT_GREY.stroke_width(1),
        ))
        .map_err(pe)?;
        return root
            .draw_text(
                "n/a",
                &text_style(LABEL_SIZE, GREY, HPos::Center, VPos::Center),
                (bx + b / 2, by + b / 2),
            )
            .map_err(pe);
    };
    let (w, h) = (cell.width, cell.height);
    let ((x0, y0), (dw, dh)) = layout.image_rect(r, c, w, h);
    // Value i of n covers output pixels [i d / n, (i + 1) d / n): nearest-neighbour blocks
    // when the box is larger than the image, decimation (empty spans skipped) when smaller.
    let span = |i: usize, n: usize, d: i32| {
        let d = d as usize;
        ((i * d / n) as i32, ((i + 1) * d / n) as i32)
    };
    for sy in 0..h {
        let (ya, yb) = span(sy, h, dh);
        if ya == yb {
            continue;
        }
        for sx in 0..w {
            let (xa, xb) = span(sx, w, dw);
            if xa == xb {
                continue;
            }
            let v = cell.values.get(sy * w + sx).copied().unwrap_or(f32::NAN);
            // Filled rectangles cover [upper left, lower right) in the bitmap backend.
            root.draw(&Rectangle::new(
                [(x0 + xa, y0 + ya), (x0 + xb, y0 + yb)],
                cell.color(v).filled(),
            ))
            .map_err(pe)?;
        }
    }
    root.draw(&Rectangle::new(
        [(x0 - 1, y0 - 1), (x0 + dw, y0 + dh)],
        RGBColor(60, 60, 60).stroke_width(1),
    ))
    .map_err(pe)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashSet;
    use std::path::PathBuf;

    /// Number of distinct colours in an RGB8 image.
    fn distinct_colors(img: &image::RgbImage) -> usize {
        img.pixels()
            .map(|p| p.0)
            .collect::<HashSet<[u8; 3]>>()
            .len()
    }

    /// A fresh folder under the system temp dir, removed when dropped.
    struct TempDir(PathBuf);

    impl TempDir {
        fn new(name: &str) -> Self {
            let nanos = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map(|d| d.as_nanos())
                .unwrap_or(0);
            let dir = std::env::temp_dir()
                .join(format!("tactx-plots-{name}-{}-{nanos}", std::process::id()));
            std::fs::create_dir_all(&dir).unwrap();
            TempDir(dir)
        }
        fn file(&self, name: &str) -> PathBuf {
            self.0.join(name)
        }
    }

    impl Drop for TempDir {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    fn load(path: &Path) -> image::RgbImage {
        image::open(path).unwrap().to_rgb8()
    }

    fn strings(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    /// Deterministic pseudo-random numbers in [0, 1).
    fn lcg(seed: &mut u64) -> f32 {
        *seed = seed
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((*seed >> 40) as f32) / (1u64 << 24) as f32
    }

    fn assert_figure(path: &Path, size: (u32, u32), min_colors: usize) {
        let img = load(path);
        assert_eq!(img.dimensions(), size, "{}", path.display());
        let n = distinct_colors(&img);
        assert!(n > min_colors, "{}: only {n} colours", path.display());
    }

    #[test]
    fn bars_draw_values_errors_and_reference() {
        let dir = TempDir::new("bars");
        let path = dir.file("bars.png");
        let groups = strings(&["D-E", "E-F", "F-D"]);
        let variants = strings(&["TactX", "no alignment", "raw"]);
        let values = vec![
            vec![(0.91, Some(0.02)), (0.62, Some(0.05)), (0.41, None)],
            vec![(0.88, Some(0.03)), (f64::NAN, Some(0.1)), (0.39, None)],
            vec![(0.85, None), (0.57, Some(0.04))],
        ];
        grouped_bars(
            &path,
            "Sensor-identity probe accuracy",
            "accuracy",
            &groups,
            &variants,
            &values,
            (0.0, 1.0),
            true,
            Some((1.0 / 3.0, "chance")),
        )
        .unwrap();
        assert_figure(&path, (900, 500), 10);
        let img = load(&path);
        // The first variant's colour must appear (its bars were drawn).
        let c = VARIANT_COLORS[0];
        assert!(img.pixels().any(|p| p.0 == [c.0, c.1, c.2]));
    }

    #[test]
    fn distributions_draw_histograms() {
        let dir = TempDir::new("dist");
        let path = dir.file("dist.png");
        let mut seed = 7;
        let groups = strings(&["D_DE", "D_EF", "D_FD"]);
        let variants = strings(&["positive pairs", "random pairs"]);
        let samples: Vec<Vec<Vec<f32>>> = (0..3)
            .map(|g| {
                vec![
                    (0..400)
                        .map(|_| 0.5 + 0.4 * lcg(&mut seed) - 0.05 * g as f32)
                        .collect(),
                    if g == 2 {
                        Vec::new()
                    } else {
                        (0..400).map(|_| 0.6 * lcg(&mut seed) - 0.3).collect()
                    },
                ]
            })
            .collect();
        distributions(
            &path,
            "Cosine similarity",
            "cosine",
            &groups,
            &variants,
            &samples,
            (-1.0, 1.0),
            40,
        )
        .unwrap();
        assert_figure(&path, (1050, 420), 10);
    }

    #[test]
    fn scatter_wraps_beyond_four_panels() {
        let dir = TempDir::new("scatter");
        let path = dir.file("scatter.png");
        let mut seed = 11;
        let panels: Vec<ScatterPanel> = (0..5)
            .map(|p| {
                let mut points = Vec::new();
                let mut class = Vec::new();
                for k in 0..4u8 {
                    for _ in 0..60 {
                        let (cx, cy) = (10.0 * k as f32, 5.0 * (k % 2) as f32 + p as f32);
                        points.push([cx + 3.0 * lcg(&mut seed), cy + 3.0 * lcg(&mut seed)]);
                        class.push(k);
                    }
                }
                points.push([f32::NAN, 0.0]);
                class.push(0);
                ScatterPanel {
                    title: format!("epoch {p}"),
                    points,
                    class,
                }
            })
            .collect();
        let names = strings(&["Daimon", "eFlesh", "FlexiTac", "other"]);
        scatter_panels(&path, "t-SNE of latents", &panels, &names).unwrap();
        let img = load(&path);
        let (w, h) = img.dimensions();
        assert_eq!(w, 4 * 350);
        assert_eq!(h, TITLE_H + LEGEND_ROW_H + 2 * 350);
        assert!(distinct_colors(&img) > 10);
        for c in SENSOR_COLORS {
            // Dots are drawn at 85 % opacity over white: look for each sensor colour
            // approximately.
            assert!(
                img.pixels().any(|p| {
                    let d = |a: u8, b: u8| (a as i32 - b as i32).abs();
                    d(p.0[0], c.0) + d(p.0[1], c.1) + d(p.0[2], c.2) < 60
                }),
                "missing sensor colour {c:?}"
            );
        }
    }

    #[test]
    fn image_grid_maps_values_to_colours() {
        let dir = TempDir::new("grid");
        let path = dir.file("grid.png");
        let high = Cell {
            width: 4,
            height: 4,
            values: vec![1.0; 16],
            range: (0.0, 1.0),
            diverging: false,
        };
        let low = Cell {
            values: vec![0.0; 16],
            ..high.clone()
        };
        let ramp = Cell {
            width: 16,
            height: 8,
            values: (0..128).map(|i| (i % 16) as f32 / 15.0 - 0.5).collect(),
            range: (-0.5, 0.5),
            diverging: true,
        };
        let tall = Cell {
            width: 3,
            height: 200,
            values: (0..600).map(|i| i as f32 / 600.0).collect(),
            range: (0.0, 1.0),
            diverging: false,
        };
        let rows = strings(&["Daimon", "FlexiTac"]);
        let cols = strings(&["observation", "reconstruction", "difference"]);
        let cells = vec![
            vec![Some(high.clone()), Some(low.clone()), Some(ramp)],
            vec![Some(tall), None],
        ];
        image_grid(&path, "Reconstructions", &rows, &cols, &cells).unwrap();
        let layout = GridLayout::new(&rows, &cols, &cells);
        let img = load(&path);
        assert_eq!(img.dimensions(), layout.size("Reconstructions"));
        assert!(distinct_colors(&img) > 10);
        let centre = |r: usize, c: usize| {
            let ((x, y), (w, h)) = layout.image_rect(r, c, 4, 4);
            img.get_pixel((x + w / 2) as u32, (y + h / 2) as u32).0
        };
        let (hi, lo) = (centre(0, 0), centre(0, 1));
        assert_ne!(hi, lo);
        assert_eq!(hi, [255, 255, 255]);
        assert_eq!(lo, [0, 0, 0]);
        // Cell (1, 2) is missing from `cells`: an n/a box, white inside its frame.
        let (bx, by) = layout.box_origin(1, 2);
        assert_eq!(
            img.get_pixel(bx as u32 + 5, by as u32 + 5).0,
            [255, 255, 255]
        );
    }

    #[test]
    fn empty_inputs_draw_labelled_figures() {
        let dir = TempDir::new("empty");
        let none: &[String] = &[];

        let p = dir.file("bars.png");
        grouped_bars(
            &p,
            "Empty",
            "accuracy",
            none,
            none,
            &[],
            (0.0, 1.0),
            false,
            None,
        )
        .unwrap();
        assert_figure(&p, (900, 500), 2);

        let p = dir.file("bars_nan.png");
        let values = vec![vec![(f64::NAN, Some(0.1))]];
        let one = strings(&["Self"]);
        grouped_bars(
            &p,
            "All NaN",
            "acc",
            &one,
            &one,
            &values,
            (1.0, 0.0),
            true,
            Some((f64::NAN, "x")),
        )
        .unwrap();
        assert_figure(&p, (900, 500), 2);

        let p = dir.file("dist.png");
        distributions(&p, "Empty", "cosine", none, none, &[], (f64::NAN, 1.0), 0).unwrap();
        assert_figure(&p, (350, 420), 2);

        let p = dir.file("dist_groups.png");
        let samples = vec![vec![vec![], vec![f32::NAN]]];
        distributions(
            &p,
            "Empty",
            "cosine",
            &one,
            &strings(&["a", "b"]),
            &samples,
            (0.0, 1.0),
            10,
        )
        .unwrap();
        assert_figure(&p, (350, 420), 2);

        let p = dir.file("scatter.png");
        scatter_panels(&p, "Empty", &[], none).unwrap();
        assert_figure(&p, (350, TITLE_H + 350), 2);

        let p = dir.file("scatter_empty_panel.png");
        let panel = ScatterPanel {
            title: "nothing".into(),
            ..Default::default()
        };
        scatter_panels(&p, "Empty", &[panel], &strings(&["Daimon"])).unwrap();
        assert_figure(&p, (350, TITLE_H + LEGEND_ROW_H + 350), 2);

        let p = dir.file("grid.png");
        image_grid(&p, "Empty", none, none, &[]).unwrap();
        assert_figure(&p, (400, 200), 2);

        let p = dir.file("grid_bad_cell.png");
        let bad = Cell {
            width: 0,
            height: 3,
            values: vec![],
            range: (1.0, 1.0),
            diverging: true,
        };
        let short = Cell {
            width: 2,
            height: 2,
            values: vec![0.5],
            range: (1.0, 1.0),
            diverging: false,
        };
        image_grid(&p, "Odd", none, none, &[vec![Some(bad), Some(short)]]).unwrap();
        let img = load(&p);
        assert!(distinct_colors(&img) > 2);
    }

    #[test]
    fn unwritable_path_is_an_error_naming_it() {
        let dir = TempDir::new("err");
        let blocker = dir.file("file");
        std::fs::write(&blocker, b"x").unwrap();
        let path = blocker.join("sub").join("fig.png");
        let err = scatter_panels(&path, "x", &[], &[]).unwrap_err();
        assert!(format!("{err:#}").contains(&path.display().to_string()));
    }
}
