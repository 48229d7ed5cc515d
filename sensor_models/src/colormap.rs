//! The colour maps every picture of the project uses: the Daimon composite's depth panel,
//! the probe figures (`tactx probe --save`) and the report's image grids.

fn unit(v: f64) -> u8 {
    (v.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// Black-red-yellow-white ramp for `t` in [0, 1] (clamped), as RGB.
pub fn heat(t: f64) -> [u8; 3] {
    [unit(3.0 * t), unit(3.0 * t - 1.0), unit(3.0 * t - 2.0)]
}

/// Blue-white-red ramp for `t` in [-1, 1] (clamped): white at 0, red for positive, blue for
/// negative, as RGB.
pub fn diverging(t: f64) -> [u8; 3] {
    let t = t.clamp(-1.0, 1.0);
    if t >= 0.0 {
        [255, unit(1.0 - t), unit(1.0 - t)]
    } else {
        [unit(1.0 + t), unit(1.0 + t), 255]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramps_end_where_they_say() {
        assert_eq!(heat(0.0), [0, 0, 0]);
        assert_eq!(heat(1.0 / 3.0), [255, 0, 0]);
        assert_eq!(heat(2.0 / 3.0), [255, 255, 0]);
        assert_eq!(heat(1.0), [255, 255, 255]);
        assert_eq!(heat(7.0), heat(1.0));
        assert_eq!(diverging(0.0), [255, 255, 255]);
        assert_eq!(diverging(1.0), [255, 0, 0]);
        assert_eq!(diverging(-1.0), [0, 0, 255]);
    }
}
