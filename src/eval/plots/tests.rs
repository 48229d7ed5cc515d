//! Figures drawn and read back.

use super::grid::GridLayout;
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
        let dir =
            std::env::temp_dir().join(format!("tactx-plots-{name}-{}-{nanos}", std::process::id()));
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
        &Bars {
            title: "Sensor-identity probe accuracy",
            y_label: "accuracy",
            groups: &groups,
            variants: &variants,
            values: &values,
            y_range: (0.0, 1.0),
            percent: true,
            reference: Some((1.0 / 3.0, "chance")),
        },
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
        &Distributions {
            title: "Cosine similarity",
            x_label: "cosine",
            groups: &groups,
            variants: &variants,
            samples: &samples,
            x_range: (-1.0, 1.0),
            bins: 40,
        },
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
        &Bars {
            title: "Empty",
            y_label: "accuracy",
            groups: none,
            variants: none,
            values: &[],
            y_range: (0.0, 1.0),
            percent: false,
            reference: None,
        },
    )
    .unwrap();
    assert_figure(&p, (900, 500), 2);

    let p = dir.file("bars_nan.png");
    let values = vec![vec![(f64::NAN, Some(0.1))]];
    let one = strings(&["Self"]);
    grouped_bars(
        &p,
        &Bars {
            title: "All NaN",
            y_label: "acc",
            groups: &one,
            variants: &one,
            values: &values,
            y_range: (1.0, 0.0),
            percent: true,
            reference: Some((f64::NAN, "x")),
        },
    )
    .unwrap();
    assert_figure(&p, (900, 500), 2);

    let p = dir.file("dist.png");
    distributions(
        &p,
        &Distributions {
            title: "Empty",
            x_label: "cosine",
            groups: none,
            variants: none,
            samples: &[],
            x_range: (f64::NAN, 1.0),
            bins: 0,
        },
    )
    .unwrap();
    assert_figure(&p, (350, 420), 2);

    let p = dir.file("dist_groups.png");
    let samples = vec![vec![vec![], vec![f32::NAN]]];
    distributions(
        &p,
        &Distributions {
            title: "Empty",
            x_label: "cosine",
            groups: &one,
            variants: &strings(&["a", "b"]),
            samples: &samples,
            x_range: (0.0, 1.0),
            bins: 10,
        },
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
