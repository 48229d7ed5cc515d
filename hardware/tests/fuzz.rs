//! The parsers over arbitrary byte streams (no panic, nothing invented from nothing) and
//! over valid frames spliced with garbage and fed in arbitrary chunks (every valid frame
//! after a resynchronization is recovered, in order).

use hardware::daimon;
use hardware::eflesh::{self, BinaryParser, BoardFrame, TextParser};
use hardware::flexitac::{self, FrameParser, Layout};
use proptest::prelude::*;

fn board_frame() -> impl Strategy<Value = BoardFrame> {
    (
        proptest::array::uniform15(-12_000.0f32..12_000.0),
        proptest::array::uniform5(-40.0f32..125.0),
    )
        .prop_map(|(field_ut, temperature_c)| BoardFrame {
            field_ut,
            temperature_c,
        })
}

/// Feeds `bytes` to `push` in the chunk sizes given (cycled).
fn feed<T>(bytes: &[u8], chunks: &[usize], mut push: impl FnMut(&[u8]) -> Vec<T>) -> Vec<T> {
    let mut out = Vec::new();
    let mut at = 0;
    let mut k = 0;
    while at < bytes.len() {
        let n = chunks[k % chunks.len()].max(1).min(bytes.len() - at);
        out.extend(push(&bytes[at..at + n]));
        at += n;
        k += 1;
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn arbitrary_bytes_never_panic(
        bytes in proptest::collection::vec(any::<u8>(), 0..2000),
        chunks in proptest::collection::vec(1usize..300, 1..8),
    ) {
        let mut b = BinaryParser::new();
        let frames = feed(&bytes, &chunks, |c| b.push(c));
        prop_assert_eq!(b.stats().frames as usize, frames.len());
        let mut t = TextParser::new();
        feed(&bytes, &chunks, |c| t.push(c));
        let mut d = daimon::FrameParser::new();
        let fields = feed(&bytes, &chunks, |c| d.push(c));
        prop_assert_eq!(d.stats().frames as usize, fields.len());
        for layout in [Layout::R12X16, Layout::R12X32, Layout::R16X32] {
            let mut f = FrameParser::new(layout);
            let frames = feed(&bytes, &chunks, |c| f.push(c));
            prop_assert!(frames.iter().all(|fr| fr.len() == layout.taxels()));
            f.finish();
        }
    }

    #[test]
    fn binary_frames_after_garbage_are_all_recovered(
        segments in proptest::collection::vec(
            (proptest::collection::vec(any::<u8>(), 0..120), proptest::collection::vec(board_frame(), 1..4)),
            1..5,
        ),
        chunks in proptest::collection::vec(1usize..200, 1..6),
    ) {
        let mut bytes = Vec::new();
        let mut want = Vec::new();
        for (garbage, frames) in &segments {
            bytes.extend(garbage);
            for f in frames {
                bytes.extend(eflesh::encode_binary(f));
                want.push(*f);
            }
        }
        let mut p = BinaryParser::new();
        let got = feed(&bytes, &chunks, |c| p.push(c));
        prop_assert_eq!(got, want);
    }

    #[test]
    fn text_frames_after_garbage_are_all_recovered(
        segments in proptest::collection::vec(
            ("[ -~]{0,60}", proptest::collection::vec(board_frame(), 1..4)),
            1..5,
        ),
        chunks in proptest::collection::vec(1usize..200, 1..6),
    ) {
        let mut bytes = Vec::new();
        let mut want = Vec::new();
        for (garbage, frames) in &segments {
            // Garbage ends its line: a text frame starts a line.
            bytes.extend(garbage.as_bytes());
            bytes.extend(b"\r\n");
            for f in frames {
                bytes.extend(eflesh::encode_text(f).as_bytes());
                want.push(*f);
            }
        }
        let mut p = TextParser::new();
        let got = feed(&bytes, &chunks, |c| p.push(c));
        prop_assert_eq!(got, want);
    }

    #[test]
    fn flexitac_frames_after_garbage_are_all_recovered(
        segments in proptest::collection::vec(
            // Garbage without the header's first byte, so it cannot hold a header itself,
            // and none or longer than a frame, so no header inside a frame's taxels can be
            // "confirmed" by the header after the garbage.
            (prop_oneof![
                Just(Vec::new()),
                proptest::collection::vec(any::<u8>().prop_filter("not 0xAA", |b| *b != 0xAA), 200..300),
             ],
             proptest::collection::vec(proptest::collection::vec(any::<u8>(), 192), 1..4)),
            1..5,
        ),
        chunks in proptest::collection::vec(1usize..500, 1..6),
    ) {
        let layout = Layout::R12X16;
        let mut bytes = Vec::new();
        let mut want: Vec<Vec<u8>> = Vec::new();
        let last = segments.len() - 1;
        for (k, (garbage, frames)) in segments.iter().enumerate() {
            bytes.extend(garbage);
            for (j, f) in frames.iter().enumerate() {
                bytes.extend(flexitac::encode(f));
                // A frame is confirmed by the header that follows it: the last one of a
                // segment followed by garbage is lost unless the garbage is empty.
                let confirmed = j + 1 < frames.len()
                    || k == last
                    || segments[k + 1].0.is_empty();
                if confirmed {
                    want.push(f.clone());
                }
            }
        }
        let mut p = FrameParser::new(layout);
        let mut got = feed(&bytes, &chunks, |c| p.push(c));
        got.extend(p.finish());
        prop_assert_eq!(got, want);
    }

    #[test]
    fn daimon_frames_after_garbage_and_torn_frames_are_all_recovered(
        segments in proptest::collection::vec(
            (
                proptest::collection::vec(any::<u8>(), 0..80),
                // A torn frame before the garbage: a valid frame cut short by this many bytes.
                proptest::option::of(1usize..60),
                proptest::collection::vec(
                    (1usize..4, 1usize..5, proptest::collection::vec(-5.0f32..5.0, 48)),
                    1..3,
                ),
            ),
            1..5,
        ),
        chunks in proptest::collection::vec(1usize..300, 1..6),
    ) {
        let mut bytes = Vec::new();
        let mut want = Vec::new();
        for (garbage, torn, frames) in &segments {
            if let Some(cut) = torn {
                let f = daimon::encode(2, 2, &[0.5; 12], None);
                bytes.extend(&f[..f.len().saturating_sub(*cut)]);
            }
            bytes.extend(garbage);
            for (rows, cols, pool) in frames {
                let values = pool[..rows * cols * 3].to_vec();
                bytes.extend(daimon::encode(*rows, *cols, &values, Some(1.5)));
                want.push((*rows, *cols, values));
            }
        }
        let mut p = daimon::FrameParser::new();
        let got: Vec<(usize, usize, Vec<f32>)> = feed(&bytes, &chunks, |c| p.push(c))
            .into_iter()
            .map(|f| (f.rows, f.cols, f.values))
            .collect();
        prop_assert_eq!(got, want);
    }
}
