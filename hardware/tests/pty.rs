//! Driver against emulator end to end over a pseudo-terminal, for eFlesh (binary and text
//! modes) and FlexiTac: what the emulator sends as the device's bytes is what the driver
//! decodes, and the device disappearing ends the stream with a clear error.

use std::io::Write;

use hardware::driver::{EFleshDriver, EFleshMode, FlexiTacDriver, open_serial};
use hardware::eflesh;
use hardware::emulate::{self, open_pty};
use hardware::flexitac::{self, Layout};
use sensor_models::{EFleshObservation, FlexiTacObservation, Health, Observation, TactileSource};

/// The chips' rest field of the model's parameter file (uT).
fn rest_field() -> [f64; 15] {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/sensors/eflesh.toml");
    let params: sensor_models::EFleshParams =
        toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    sensor_models::EFlesh::new(params).rest_field_ut()
}

fn observations(n: usize) -> Vec<EFleshObservation> {
    (0..n)
        .map(|k| {
            let mut field_ut = [0f32; 15];
            for (c, v) in field_ut.iter_mut().enumerate() {
                *v = ((k * 15 + c) as f32 * 37.3).sin() * 900.0;
            }
            EFleshObservation { field_ut }
        })
        .collect()
}

/// A pseudo-terminal and its device opened as a serial port, or None (with a note) where
/// the machine has none to give and `TACTX_NO_PTY=1` says so; a failure otherwise.
fn pty(baud: u32) -> Option<(emulate::Pty, Box<dyn serialport::SerialPort>)> {
    if !emulate::pty_tests_can_run() {
        return None;
    }
    let p = open_pty().expect("a pseudo-terminal opened a moment ago");
    let port = open_serial(&p.path, baud).expect("its device opened a moment ago");
    Some((p, port))
}

fn collect(src: &mut dyn TactileSource) -> (Vec<Observation>, Option<String>) {
    let mut out = Vec::new();
    loop {
        match src.next_sample() {
            Ok(Some(s)) => out.push(s.observation),
            Ok(None) => return (out, None),
            Err(e) => return (out, Some(e.to_string())),
        }
    }
}

/// Closes the device once the reader has taken everything written (a pty drops what is still
/// queued when its master closes), or after 10 s.
fn close_once_read(master: serialport::TTYPort, slave: serialport::TTYPort) {
    let until = std::time::Instant::now() + std::time::Duration::from_secs(10);
    while emulate::unread(&slave) > 0 && std::time::Instant::now() < until {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    std::thread::sleep(std::time::Duration::from_millis(50));
    drop(master);
}

fn eflesh_round_trip(mode: EFleshMode) {
    let rest = rest_field();
    let obs = observations(40);
    let Some((pty, port)) = pty(115_200) else {
        return;
    };
    let mut driver = EFleshDriver::new(&pty.path, port, mode, 5);
    assert_eq!(driver.health(), Health::Zeroing);
    let (mut master, slave) = (pty.master, pty.slave);
    let writer = std::thread::spawn(move || {
        let zero = EFleshObservation {
            field_ut: [0.0; 15],
        };
        let mut pacer = emulate::Pacer::new(2000.0);
        for o in std::iter::repeat_n(&zero, 5).chain(&obs) {
            let f = emulate::eflesh_frame(o, &rest, 31.5);
            let bytes = match mode {
                EFleshMode::Binary => eflesh::encode_binary(&f).to_vec(),
                EFleshMode::Text => eflesh::encode_text(&f).into_bytes(),
            };
            master.write_all(&bytes).unwrap();
            pacer.wait();
        }
        master.flush().unwrap();
        // The device disappears.
        close_once_read(master, slave);
        obs
    });
    let (got, end) = collect(&mut driver);
    let sent = writer.join().unwrap();
    assert_eq!(got.len(), sent.len(), "{end:?}");
    for (g, s) in got.iter().zip(&sent) {
        let Observation::EFlesh(g) = g else {
            panic!("{g:?}")
        };
        for (a, b) in g.field_ut.iter().zip(&s.field_ut) {
            // float32 rounding of a field of ~10 mT: a few thousandths of a uT.
            assert!((a - b).abs() < 0.01, "{a} vs {b}");
        }
    }
    assert!(
        matches!(driver.health(), Health::Lost { .. }),
        "{:?}",
        driver.health()
    );
    if let Some(e) = end {
        assert!(
            e.contains(&pty.path) && e.contains("stopped answering"),
            "{e}"
        );
    }
}

#[test]
fn eflesh_binary_mode_over_a_pty() {
    eflesh_round_trip(EFleshMode::Binary);
}

#[test]
fn eflesh_text_mode_over_a_pty() {
    eflesh_round_trip(EFleshMode::Text);
}

#[test]
fn flexitac_over_a_pty_with_the_host_processing() {
    let layout = Layout::R12X32;
    let rest: Vec<u8> = (0..192).map(|i| 60 + (i % 7) as u8).collect();
    let frames: Vec<FlexiTacObservation> = (0..12)
        .map(|k| FlexiTacObservation {
            raw: rest
                .iter()
                .enumerate()
                .map(|(i, r)| r.saturating_add(((i * 13 + k * 29) % 160) as u8))
                .collect(),
            pressure: Vec::new(),
        })
        .collect();
    let Some((pty, port)) = pty(2_000_000) else {
        return;
    };
    let mut driver = FlexiTacDriver::new(&pty.path, port, layout, (0, 0)).unwrap();
    let (mut master, slave) = (pty.master, pty.slave);
    let sent = frames.clone();
    let rest_obs = FlexiTacObservation {
        raw: rest.clone(),
        pressure: Vec::new(),
    };
    let writer = std::thread::spawn(move || {
        let mut pacer = emulate::Pacer::new(1000.0);
        // Garbage first: the driver starts mid-stream.
        master.write_all(&[0x55, 0x13, 0xAA]).unwrap();
        for o in std::iter::repeat_n(&rest_obs, flexitac::BASELINE_FRAMES).chain(&frames) {
            master
                .write_all(&flexitac::encode(&emulate::flexitac_frame(o, layout)))
                .unwrap();
            pacer.wait();
        }
        master.flush().unwrap();
        close_once_read(master, slave);
    });
    let (got, _) = collect(&mut driver);
    writer.join().unwrap();
    assert_eq!(got.len(), sent.len());
    for (g, s) in got.iter().zip(&sent) {
        let Observation::FlexiTac(g) = g else {
            panic!("{g:?}")
        };
        assert_eq!(g.raw, s.raw);
        for ((p, r), b) in g.pressure.iter().zip(&s.raw).zip(&rest) {
            let want = ((*r as f32 - *b as f32 - 25.0).clamp(0.0, 100.0)) / 100.0;
            assert_eq!(*p, want);
        }
    }
    assert!(FlexiTacDriver::new("x", std::io::empty(), Layout::R12X16, (1, 0)).is_err());
}
