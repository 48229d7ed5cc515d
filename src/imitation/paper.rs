//! The paper's policy results (Section 4.4 and Appendix E), transcribed from its tables, for
//! the report to set beside ours.

use sensor_models::SensorKind;

/// The task settings of the paper's tables, in their column order.
pub const SETTINGS: [&str; 5] = [
    "pick_and_place",
    "pick_and_place_ood",
    "insertion",
    "wiping",
    "reorientation",
];

/// The transfer directions of the cross-sensor table (source, deploy), in its row order.
pub const DIRECTIONS: [(SensorKind, SensorKind); 6] = [
    (SensorKind::Daimon, SensorKind::EFlesh),
    (SensorKind::Daimon, SensorKind::FlexiTac),
    (SensorKind::EFlesh, SensorKind::Daimon),
    (SensorKind::EFlesh, SensorKind::FlexiTac),
    (SensorKind::FlexiTac, SensorKind::Daimon),
    (SensorKind::FlexiTac, SensorKind::EFlesh),
];

/// The headline: vision-only and TactX transfer averaged over every direction and task (%).
pub const HEADLINE: (f64, f64) = (27.5, 45.9);

/// The paper's cross-sensor table (successes of 10, mean and std over 3 runs): per method
/// (vision, binary contact, TactX), per direction in [`DIRECTIONS`] order, per setting in
/// [`SETTINGS`] order.
pub const CROSS: [[[(f64, f64); 5]; 6]; 3] = [
    [
        [(5.3, 0.9), (1.7, 0.9), (2.7, 0.5), (3.0, 0.0), (0.3, 0.5)],
        [(5.3, 0.5), (1.3, 0.5), (1.3, 0.9), (1.3, 0.9), (0.7, 0.9)],
        [(7.7, 0.5), (0.0, 0.0), (3.7, 0.5), (0.0, 0.0), (7.0, 0.0)],
        [(1.3, 0.5), (0.7, 0.5), (0.3, 0.5), (0.3, 0.5), (1.3, 0.5)],
        [(7.0, 0.8), (6.0, 0.0), (3.3, 0.5), (0.7, 0.5), (7.3, 0.9)],
        [(6.7, 0.5), (1.0, 0.0), (5.0, 0.0), (0.3, 0.5), (0.0, 0.0)],
    ],
    [
        [(4.0, 0.0), (1.3, 0.9), (2.7, 2.1), (2.0, 2.8), (1.7, 1.7)],
        [(3.3, 1.2), (2.7, 0.5), (2.0, 0.8), (2.0, 1.4), (4.0, 1.6)],
        [(3.3, 0.9), (0.0, 0.0), (0.3, 0.5), (1.0, 1.4), (2.3, 2.1)],
        [(4.0, 1.6), (1.3, 1.2), (0.7, 0.9), (0.3, 0.5), (6.0, 2.2)],
        [(3.3, 1.7), (2.7, 1.7), (6.7, 0.5), (1.3, 1.9), (7.3, 2.4)],
        [(1.0, 0.8), (2.7, 1.9), (0.3, 0.5), (1.0, 0.8), (2.7, 0.9)],
    ],
    [
        [(8.3, 0.5), (1.0, 0.0), (4.0, 0.8), (4.0, 0.0), (3.7, 0.9)],
        [(5.3, 1.2), (2.0, 0.8), (1.3, 1.9), (0.3, 0.5), (6.7, 0.9)],
        [(9.0, 1.4), (0.7, 0.5), (6.0, 1.6), (6.0, 0.8), (5.0, 1.4)],
        [(1.3, 0.9), (0.0, 0.0), (3.7, 1.2), (1.3, 0.5), (5.0, 0.8)],
        [(8.0, 1.4), (8.3, 1.2), (8.3, 0.9), (6.3, 0.9), (7.7, 1.2)],
        [(6.7, 0.9), (3.0, 0.8), (4.7, 0.5), (5.7, 0.5), (4.3, 0.5)],
    ],
];
/// The paper's in-domain table (successes of 10): per method (vision, raw tactile, TactX),
/// per sensor (D, E, F), per setting in [`SETTINGS`] order.
pub const IN_DOMAIN: [[[u32; 5]; 3]; 3] = [
    [[9, 8, 2, 4, 9], [9, 6, 2, 0, 8], [7, 6, 8, 9, 7]],
    [[9, 7, 7, 10, 8], [10, 9, 7, 6, 10], [9, 8, 8, 9, 10]],
    [[10, 5, 5, 5, 10], [10, 8, 5, 8, 9], [10, 9, 8, 9, 10]],
];

/// The row of `(source, deploy)` in [`DIRECTIONS`].
pub fn direction(source: SensorKind, deploy: SensorKind) -> Option<usize> {
    DIRECTIONS.iter().position(|&d| d == (source, deploy))
}

/// The column of a setting in [`SETTINGS`].
pub fn setting(name: &str) -> Option<usize> {
    SETTINGS.iter().position(|&s| s == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_transcription_gives_the_paper_headline() {
        // The abstract's 27.5 % (vision-only) and 45.9 % (TactX) are the means of the
        // cross-sensor table's entries, of 10 trials each.
        let mean = |m: usize| {
            let all: Vec<f64> = CROSS[m].iter().flatten().map(|&(v, _)| v).collect();
            10.0 * all.iter().sum::<f64>() / all.len() as f64
        };
        assert!((mean(0) - HEADLINE.0).abs() < 0.05, "{}", mean(0));
        assert!((mean(2) - HEADLINE.1).abs() < 0.05, "{}", mean(2));
        // The same-sensor averages table: P&P, vision 8.33 = mean of 9, 9, 7.
        let avg: f64 = IN_DOMAIN[0].iter().map(|s| s[0] as f64).sum::<f64>() / 3.0;
        assert!((avg - 8.33).abs() < 0.01);
    }
}
