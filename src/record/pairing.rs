//! Pairing two streams at a matched rate (the paper's Appendix A) and cutting the paired
//! stream into contact-gated trajectories.

use std::collections::VecDeque;

use sensor_models::{Observation, Sample};

use super::RecordConfig;
use crate::dataset::pairing::contact_gate;

/// One paired frame at a tick of the matched rate.
#[derive(Debug, Clone)]
pub struct PairedFrame {
    /// The tick (s, on the host clock).
    pub time: f64,
    /// Left and right observations.
    pub obs: [Observation; 2],
    /// The contact gate's label.
    pub contact: bool,
}

/// Nearest-timestamp pairing of two streams at a matched rate.
#[derive(Debug)]
pub struct Pairer {
    period: f64,
    tolerance: f64,
    queues: [VecDeque<Sample>; 2],
    ended: [bool; 2],
    start: Option<f64>,
    tick: u64,
    /// Ticks dropped because a stream had no sample within the tolerance.
    pub dropped: u64,
}

impl Pairer {
    /// Whether stream `side` has samples waiting to be paired.
    pub fn has_samples(&self, side: usize) -> bool {
        !self.queues[side].is_empty()
    }

    /// Pairing at `rate_hz`, each sample within `tolerance_s` of its tick.
    pub fn new(rate_hz: f64, tolerance_s: f64) -> Self {
        Self {
            period: 1.0 / rate_hz,
            tolerance: tolerance_s,
            queues: Default::default(),
            ended: [false; 2],
            start: None,
            tick: 0,
            dropped: 0,
        }
    }

    /// A sample of stream `side` (0 left, 1 right); samples of one stream come in time order.
    pub fn push(&mut self, side: usize, s: Sample) {
        self.queues[side].push_back(s);
    }

    /// Stream `side` has ended: its last samples are paired without waiting for later ones.
    pub fn end(&mut self, side: usize) {
        self.ended[side] = true;
    }

    /// Drops the samples of `side` before its nearest one to `t` (they can be nearest to no
    /// later tick), so the queue's front is that nearest sample; `false` while it is not known
    /// yet (no sample at or after `t` has arrived and the stream goes on).
    fn settle(&mut self, side: usize, t: f64) -> bool {
        let q = &mut self.queues[side];
        if !self.ended[side] && q.iter().all(|s| s.time_s < t) {
            return false;
        }
        let best = (0..q.len())
            .min_by(|&a, &b| (q[a].time_s - t).abs().total_cmp(&(q[b].time_s - t).abs()));
        if let Some(b) = best {
            q.drain(..b);
        }
        true
    }

    /// Every paired frame that can be formed now, in tick order.
    pub fn pop(&mut self) -> Vec<PairedFrame> {
        let mut out = Vec::new();
        if self.start.is_none() {
            match (self.queues[0].front(), self.queues[1].front()) {
                (Some(a), Some(b)) => self.start = Some(a.time_s.max(b.time_s)),
                _ => return out,
            }
        }
        let start = self.start.expect("set above");
        loop {
            let t = start + self.tick as f64 * self.period;
            if !(self.settle(0, t) && self.settle(1, t)) {
                break;
            }
            let (Some(sa), Some(sb)) = (self.queues[0].front(), self.queues[1].front()) else {
                break; // a stream ended with nothing left
            };
            // A stream that ended before this tick has nothing more to pair.
            let over = |ended: bool, s: &Sample| ended && s.time_s < t - self.tolerance;
            if over(self.ended[0], sa) || over(self.ended[1], sb) {
                break;
            }
            self.tick += 1;
            if (sa.time_s - t).abs() > self.tolerance || (sb.time_s - t).abs() > self.tolerance {
                self.dropped += 1;
                continue;
            }
            let obs = [sa.observation.clone(), sb.observation.clone()];
            out.push(PairedFrame {
                time: t,
                contact: contact_gate([&obs[0], &obs[1]]),
                obs,
            });
        }
        out
    }
}

/// Cuts the paired stream into trajectories, one per grasp.
#[derive(Debug)]
pub struct Segmenter {
    lead: usize,
    gap: usize,
    max: usize,
    recent: VecDeque<PairedFrame>,
    active: Vec<PairedFrame>,
    last_contact: usize,
}

impl Segmenter {
    /// Segmentation with `cfg`'s lead, gap and longest trajectory.
    pub fn new(cfg: &RecordConfig) -> Self {
        Self {
            lead: cfg.frames(cfg.lead_s),
            gap: cfg.frames(cfg.gap_s).max(1),
            max: cfg.frames(cfg.max_trajectory_s).max(1),
            recent: VecDeque::new(),
            active: Vec::new(),
            last_contact: 0,
        }
    }

    /// Whether a trajectory is open (a grasp is under way).
    pub fn in_contact(&self) -> bool {
        !self.active.is_empty()
    }

    /// Takes the next paired frame; returns a trajectory when one has closed.
    pub fn push(&mut self, f: PairedFrame) -> Option<Vec<PairedFrame>> {
        if self.active.is_empty() {
            if f.contact {
                self.active.extend(self.recent.drain(..));
                self.last_contact = self.active.len();
                self.active.push(f);
            } else {
                self.recent.push_back(f);
                while self.recent.len() > self.lead {
                    self.recent.pop_front();
                }
            }
            return None;
        }
        if f.contact {
            self.last_contact = self.active.len();
        }
        self.active.push(f);
        let idle = self.active.len() - 1 - self.last_contact;
        if idle >= self.gap || self.active.len() >= self.max {
            return self.close();
        }
        None
    }

    /// Closes the open trajectory, if any (at the end of a session): up to `lead` frames
    /// after its last contact are kept, the rest go back to the idle history.
    pub fn close(&mut self) -> Option<Vec<PairedFrame>> {
        if self.active.is_empty() {
            return None;
        }
        let keep = (self.last_contact + 1 + self.lead).min(self.active.len());
        let rest = self.active.split_off(keep);
        self.recent = rest.into_iter().collect();
        while self.recent.len() > self.lead {
            self.recent.pop_front();
        }
        Some(std::mem::take(&mut self.active))
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Observations and samples for the tests of this module and of the session.
    pub(crate) mod support {
        use sensor_models::{EFleshObservation, FlexiTacObservation, Observation, Sample};

        /// An eFlesh frame of field `v` on every channel.
        pub fn ef(v: f32) -> Observation {
            Observation::EFlesh(EFleshObservation { field_ut: [v; 15] })
        }

        /// A FlexiTac frame of pressure `p` on every taxel.
        pub fn ft(p: f32) -> Observation {
            Observation::FlexiTac(FlexiTacObservation {
                raw: vec![0; 192],
                pressure: vec![p; 192],
            })
        }

        /// `o` at host time `t`.
        pub fn sample(t: f64, o: Observation) -> Sample {
            Sample {
                time_s: t,
                observation: o,
            }
        }
    }
    use support::*;

    #[test]
    fn pairing_takes_the_nearest_sample_of_each_stream_at_each_tick() {
        let mut p = Pairer::new(10.0, 0.03);
        // Left at 50 Hz, values = time; right at 20 Hz with a 7 ms offset.
        for k in 0..50 {
            let t = k as f64 * 0.02;
            p.push(0, sample(t, ef(t as f32)));
        }
        for k in 0..20 {
            let t = 0.007 + k as f64 * 0.05;
            p.push(1, sample(t, ft(t as f32)));
        }
        p.end(0);
        p.end(1);
        let frames = p.pop();
        assert!(frames.len() >= 9, "{}", frames.len());
        for (k, f) in frames.iter().enumerate() {
            let t = 0.007 + k as f64 * 0.1;
            assert!((f.time - t).abs() < 1e-9);
            let (Observation::EFlesh(l), Observation::FlexiTac(r)) = (&f.obs[0], &f.obs[1]) else {
                panic!()
            };
            // The nearest left sample is on the 20 ms grid, within 10 ms.
            assert!((l.field_ut[0] as f64 - t).abs() <= 0.01 + 1e-6, "{k}");
            assert!((r.pressure[0] as f64 - t).abs() < 1e-6, "{k}");
        }
    }

    #[test]
    fn a_tick_without_a_sample_in_tolerance_is_dropped_not_invented() {
        let mut p = Pairer::new(10.0, 0.02);
        for k in 0..30 {
            // The left stream has a hole from 70 to 130 ms.
            if !(7..13).contains(&k) {
                p.push(0, sample(k as f64 * 0.01, ef(0.0)));
            }
            p.push(1, sample(k as f64 * 0.01, ft(0.0)));
        }
        p.end(0);
        p.end(1);
        let times: Vec<f64> = p.pop().iter().map(|f| f.time).collect();
        assert_eq!(p.dropped, 1, "{times:?}");
        assert_eq!(times.len(), 3, "{times:?}");
        assert!(times.iter().all(|&t| (t - 0.1).abs() > 1e-9), "{times:?}");
    }

    #[test]
    fn a_grasp_becomes_one_trajectory_with_its_lead_and_tail() {
        let cfg = RecordConfig {
            rate_hz: 10.0,
            gap_s: 0.5,
            lead_s: 0.2,
            ..Default::default()
        };
        let mut seg = Segmenter::new(&cfg);
        let mut out = Vec::new();
        // 10 idle, 6 contact, 2 idle, 3 contact, 10 idle, 4 contact then the session ends.
        let pattern = [
            (10, false),
            (6, true),
            (2, false),
            (3, true),
            (10, false),
            (4, true),
        ];
        let mut k = 0;
        for (n, c) in pattern {
            for _ in 0..n {
                let f = PairedFrame {
                    time: k as f64 * 0.1,
                    obs: [ef(0.0), ft(if c { 0.5 } else { 0.0 })],
                    contact: c,
                };
                k += 1;
                out.extend(seg.push(f));
            }
        }
        out.extend(seg.close());
        assert_eq!(
            out.len(),
            2,
            "one grasp despite the short break, then the last"
        );
        let first = &out[0];
        // 2 lead + 6 + 2 + 3 contact + 2 tail.
        assert_eq!(first.len(), 15);
        assert!((first[0].time - 0.8).abs() < 1e-9);
        assert!(!first[0].contact && first[2].contact && !first[14].contact);
        // The last grasp: 2 lead frames (the idle history), 4 contact, closed at the end.
        assert_eq!(out[1].len(), 6);
        assert!(out[1][5].contact);
    }
}
