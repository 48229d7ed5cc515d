//! Observations as pictures a person can look at (`tactx probe --save FILE.png`).

use std::path::Path;

use anyhow::{Context, Result};
use image::{Rgb, RgbImage};

use sensor_models::daimon::COMPOSITE_SHAPE;
use sensor_models::observation::{DAIMON_SIZE, FLEXITAC_COLS, FLEXITAC_ROWS};
use sensor_models::{DaimonObservation, EFleshObservation, FlexiTacObservation};

const BACKGROUND: Rgb<u8> = Rgb([24, 24, 28]);

/// [`sensor_models::colormap::heat`] as an image pixel.
pub fn heat(t: f64) -> Rgb<u8> {
    Rgb(sensor_models::colormap::heat(t))
}

/// [`sensor_models::colormap::diverging`] as an image pixel.
pub fn diverging(t: f64) -> Rgb<u8> {
    Rgb(sensor_models::colormap::diverging(t))
}

fn max_abs(v: &[f32]) -> f64 {
    v.iter().fold(0.0f32, |a, x| a.max(x.abs())) as f64
}

/// Daimon: depth, shear x and shear y side by side (224 px each; depth on a heat scale to
/// its own peak, shear on a diverging scale to the larger peak), the 240 x 320 composite
/// below them.
pub fn daimon(obs: &DaimonObservation, composite: &[u8]) -> RgbImage {
    let n = DAIMON_SIZE;
    let (ch, cw) = COMPOSITE_SHAPE;
    let mut img = RgbImage::from_pixel(3 * n as u32, (n + ch) as u32, BACKGROUND);
    let (depth, sx, sy) = (obs.channel(0), obs.channel(1), obs.channel(2));
    let dmax = max_abs(&depth).max(1e-6);
    let smax = max_abs(&sx).max(max_abs(&sy)).max(1e-6);
    for j in 0..n {
        for i in 0..n {
            let k = j * n + i;
            // Row 0 is pad y = -h/2: draw it at the bottom so the picture has y up.
            let y = (n - 1 - j) as u32;
            img.put_pixel(i as u32, y, heat(depth[k] as f64 / dmax));
            img.put_pixel((n + i) as u32, y, diverging(sx[k] as f64 / smax));
            img.put_pixel((2 * n + i) as u32, y, diverging(sy[k] as f64 / smax));
        }
    }
    for y in 0..ch {
        for x in 0..cw {
            let k = (y * cw + x) * 3;
            img.put_pixel(
                x as u32,
                (n + y) as u32,
                Rgb([composite[k], composite[k + 1], composite[k + 2]]),
            );
        }
    }
    img
}

/// FlexiTac: the processed 12 x 16 grid, 24 px per taxel on a heat scale from 0 to 1,
/// row 0 at the bottom.
pub fn flexitac(obs: &FlexiTacObservation) -> RgbImage {
    let s = 24u32;
    let mut img = RgbImage::from_pixel(
        FLEXITAC_COLS as u32 * s,
        FLEXITAC_ROWS as u32 * s,
        BACKGROUND,
    );
    for r in 0..FLEXITAC_ROWS {
        for c in 0..FLEXITAC_COLS {
            let colour = heat(obs.pressure[r * FLEXITAC_COLS + c] as f64);
            let y0 = (FLEXITAC_ROWS - 1 - r) as u32 * s;
            for dy in 1..s - 1 {
                for dx in 1..s - 1 {
                    img.put_pixel(c as u32 * s + dx, y0 + dy, colour);
                }
            }
        }
    }
    img
}

/// eFlesh: the pad seen from above (y up), each magnetometer a disc coloured by its change of
/// Bz (diverging, to the largest |dB|) with an arrow for its change of (Bx, By).
pub fn eflesh(obs: &EFleshObservation, magnetometers: &[[f64; 2]], width: f64) -> RgbImage {
    let size = 320u32;
    let mut img = RgbImage::from_pixel(size, size, BACKGROUND);
    let scale = size as f64 / (1.4 * width);
    let to_px = |x: f64, y: f64| (size as f64 / 2.0 + x * scale, size as f64 / 2.0 - y * scale);
    let bmax = obs.field_ut.iter().fold(1e-3f32, |a, v| a.max(v.abs())) as f64;
    let (x0, y0) = to_px(-width / 2.0, width / 2.0);
    let side = width * scale;
    draw_rect(&mut img, x0, y0, side, side, Rgb([90, 90, 100]));
    for (i, [mx, my]) in magnetometers.iter().enumerate() {
        let (bx, by, bz) = (
            obs.field_ut[3 * i] as f64,
            obs.field_ut[3 * i + 1] as f64,
            obs.field_ut[3 * i + 2] as f64,
        );
        let (cx, cy) = to_px(*mx, *my);
        draw_disc(&mut img, cx, cy, 14.0, diverging(bz / bmax));
        let len = 40.0 / bmax;
        draw_line(
            &mut img,
            cx,
            cy,
            cx + bx * len,
            cy - by * len,
            Rgb([120, 255, 120]),
        );
    }
    img
}

fn draw_disc(img: &mut RgbImage, cx: f64, cy: f64, r: f64, c: Rgb<u8>) {
    for y in (cy - r) as i64..=(cy + r) as i64 {
        for x in (cx - r) as i64..=(cx + r) as i64 {
            let (dx, dy) = (x as f64 - cx, y as f64 - cy);
            if dx * dx + dy * dy <= r * r
                && x >= 0
                && y >= 0
                && (x as u32) < img.width()
                && (y as u32) < img.height()
            {
                img.put_pixel(x as u32, y as u32, c);
            }
        }
    }
}

fn draw_line(img: &mut RgbImage, x0: f64, y0: f64, x1: f64, y1: f64, c: Rgb<u8>) {
    let steps = ((x1 - x0).abs().max((y1 - y0).abs()).ceil() as usize).max(1);
    for s in 0..=steps {
        let t = s as f64 / steps as f64;
        let (x, y) = (x0 + t * (x1 - x0), y0 + t * (y1 - y0));
        for (ox, oy) in [(0i64, 0i64), (1, 0), (0, 1)] {
            let (px, py) = (x as i64 + ox, y as i64 + oy);
            if px >= 0 && py >= 0 && (px as u32) < img.width() && (py as u32) < img.height() {
                img.put_pixel(px as u32, py as u32, c);
            }
        }
    }
}

fn draw_rect(img: &mut RgbImage, x: f64, y: f64, w: f64, h: f64, c: Rgb<u8>) {
    draw_line(img, x, y, x + w, y, c);
    draw_line(img, x + w, y, x + w, y + h, c);
    draw_line(img, x + w, y + h, x, y + h, c);
    draw_line(img, x, y + h, x, y, c);
}

/// Writes `img` as PNG atomically (temporary name, then rename).
pub fn save_png(img: &RgbImage, path: &Path) -> Result<()> {
    crate::dataset::atomic::write_with(path, |tmp| {
        img.save_with_format(tmp, image::ImageFormat::Png)
    })
    .with_context(|| format!("{}: cannot write PNG", path.display()))
}
