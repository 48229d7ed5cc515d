//! The 240 x 320 composite visualization of a Daimon frame (the paper's raw-Daimon policy
//! input): computed only when asked for ([`super::Daimon::composite`], the recorder and the
//! probe), never as part of an observation.

use super::DaimonParams;
use crate::observation::{DAIMON_SIZE, DaimonObservation};

/// Height and width of the composite visualization (px).
pub const COMPOSITE_SHAPE: (usize, usize) = (240, 320);

/// The composite of [`super::Daimon::composite`], from the parameters alone.
pub fn composite(obs: &DaimonObservation, params: &DaimonParams) -> Vec<u8> {
    let depth_fs = params.composite_depth_full_scale_mm;
    let shear_fs = params.composite_shear_full_scale_mm;
    let gel_width_mm = params.width * 1e3;
    let (h, w) = COMPOSITE_SHAPE;
    let (ph, pw) = (h / 2, w / 2);
    let n = DAIMON_SIZE;
    let mut out = vec![0u8; h * w * 3];
    let sample = |c: usize, u: f64, v: f64| -> f64 {
        // (u, v) in [0, 1): position in the gel image; nearest pixel.
        let i = ((u * n as f64) as usize).min(n - 1);
        let j = ((v * n as f64) as usize).min(n - 1);
        obs.image[(j * n + i) * 3 + c] as f64
    };
    let mut put = |x: usize, y: usize, rgb: [u8; 3]| {
        let k = (y * w + x) * 3;
        out[k..k + 3].copy_from_slice(&rgb);
    };
    let unit = |v: f64| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
    // Panel coordinates: the gel (a square) is shown stretched to the 160 x 120 panel.
    for py in 0..ph {
        for px in 0..pw {
            let (u, v) = ((px as f64 + 0.5) / pw as f64, (py as f64 + 0.5) / ph as f64);
            let (d, sx, sy) = (sample(0, u, v), sample(1, u, v), sample(2, u, v));
            // Depth: a black-red-yellow-white heat ramp.
            let t = d / depth_fs;
            put(px, py, crate::colormap::heat(t));
            // Deformation magnitude, grey.
            let m = (d * d + sx * sx + sy * sy).sqrt() / depth_fs;
            let g = unit(m);
            put(pw + px, py, [g, g, g]);
            // Shear: hue = direction, value = magnitude.
            let s = sx.hypot(sy) / shear_fs;
            put(px, ph + py, hsv(sy.atan2(sx), 1.0, s.min(1.0)));
        }
    }
    // Markers: a 12 x 9 grid of dots printed on the gel, moved by the shear field
    // (exaggerated 10x so that tenths of a millimetre show), brighter where pressed.
    const EXAGGERATE: f64 = 10.0;
    for my in 0..9 {
        for mx in 0..12 {
            let (u, v) = ((mx as f64 + 0.5) / 12.0, (my as f64 + 0.5) / 9.0);
            let (d, sx, sy) = (sample(0, u, v), sample(1, u, v), sample(2, u, v));
            let cx = (u + EXAGGERATE * sx / gel_width_mm) * pw as f64;
            let cy = (v + EXAGGERATE * sy / gel_width_mm) * ph as f64;
            let b = unit(0.5 + 0.5 * d / depth_fs);
            for dy in -2i64..=2 {
                for dx in -2i64..=2 {
                    if dx * dx + dy * dy > 5 {
                        continue;
                    }
                    let (x, y) = (cx as i64 + dx, cy as i64 + dy);
                    if x >= 0 && y >= 0 && (x as usize) < pw && (y as usize) < ph {
                        put(pw + x as usize, ph + y as usize, [b, b, b]);
                    }
                }
            }
        }
    }
    out
}

/// HSV to RGB bytes, hue in radians.
fn hsv(hue: f64, s: f64, v: f64) -> [u8; 3] {
    let h = (hue.rem_euclid(std::f64::consts::TAU) / std::f64::consts::TAU) * 6.0;
    let c = v * s;
    let x = c * (1.0 - ((h % 2.0) - 1.0).abs());
    let (r, g, b) = match h as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = v - c;
    let b8 = |t: f64| ((t + m).clamp(0.0, 1.0) * 255.0).round() as u8;
    [b8(r), b8(g), b8(b)]
}
