//! The newest sample, written by one thread and read by any, without locks.
//!
//! Two seqlock-guarded slots: the writer fills the slot that is not published and then
//! publishes it, so a reader never waits for a writer, even one that is descheduled halfway
//! through a write (a single seqlock would make the reader spin until the writer runs again).
//! A reader retries only when the writer completes two more writes during its read, which takes
//! microseconds, so `load` is effectively wait-free.

use super::Sample;
use std::sync::atomic::{fence, AtomicU64, AtomicUsize, Ordering};

const WORDS: usize = 10;

#[derive(Default)]
struct Seq {
    seq: AtomicU64,
    words: [AtomicU64; WORDS],
}

/// A single-writer, many-reader cell holding the newest `Sample`.
#[derive(Default)]
pub struct Slot {
    slots: [Seq; 2],
    /// Index of the published slot + 1; 0 while empty.
    published: AtomicUsize,
}

fn encode(s: &Sample) -> [u64; WORDS] {
    let flags = u64::from(s.valid) | u64::from(s.saccade) << 1 | u64::from(s.seq.is_some()) << 2;
    [
        s.t_us,
        s.x.to_bits(),
        s.y.to_bits(),
        s.raw_x.to_bits(),
        s.raw_y.to_bits(),
        flags,
        u64::from(s.seq.unwrap_or(0)),
        s.arrival_ns,
        s.available_ns,
        0,
    ]
}

fn decode(w: &[u64; WORDS]) -> Sample {
    Sample {
        t_us: w[0],
        x: f64::from_bits(w[1]),
        y: f64::from_bits(w[2]),
        raw_x: f64::from_bits(w[3]),
        raw_y: f64::from_bits(w[4]),
        valid: w[5] & 1 != 0,
        saccade: w[5] & 2 != 0,
        seq: (w[5] & 4 != 0).then_some(w[6] as u32),
        stale: false,
        arrival_ns: w[7],
        available_ns: w[8],
    }
}

impl Slot {
    /// Publishes `s`. Callers must serialise writes (the feed holds its state lock).
    pub fn store(&self, s: &Sample) {
        let target = match self.published.load(Ordering::Relaxed) {
            1 => 1,
            _ => 0,
        };
        let slot = &self.slots[target];
        let seq = slot.seq.load(Ordering::Relaxed);
        slot.seq.store(seq.wrapping_add(1), Ordering::Relaxed);
        fence(Ordering::Release);
        for (w, v) in slot.words.iter().zip(encode(s)) {
            w.store(v, Ordering::Relaxed);
        }
        slot.seq.store(seq.wrapping_add(2), Ordering::Release);
        self.published.store(target + 1, Ordering::Release);
    }

    /// The newest published sample, or None before the first.
    pub fn load(&self) -> Option<Sample> {
        loop {
            let p = self.published.load(Ordering::Acquire);
            if p == 0 {
                return None;
            }
            let slot = &self.slots[p - 1];
            let s1 = slot.seq.load(Ordering::Acquire);
            if s1 & 1 == 1 {
                // The writer has moved on to this slot again: the other one is complete.
                std::hint::spin_loop();
                continue;
            }
            let mut w = [0u64; WORDS];
            for (o, a) in w.iter_mut().zip(&slot.words) {
                *o = a.load(Ordering::Relaxed);
            }
            fence(Ordering::Acquire);
            if slot.seq.load(Ordering::Relaxed) == s1 {
                return Some(decode(&w));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;

    fn sample(i: u64) -> Sample {
        Sample {
            t_us: i,
            x: i as f64,
            y: -(i as f64),
            raw_x: 2.0 * i as f64,
            raw_y: 0.5,
            valid: i.is_multiple_of(2),
            stale: false,
            saccade: i.is_multiple_of(3),
            seq: (!i.is_multiple_of(5)).then_some(i as u32),
            arrival_ns: i * 7,
            available_ns: i * 11,
        }
    }

    #[test]
    fn round_trips() {
        let s = Slot::default();
        assert!(s.load().is_none());
        for i in [1, 2, 3, 10, 15] {
            s.store(&sample(i));
            assert_eq!(s.load(), Some(sample(i)));
        }
    }

    #[test]
    fn readers_never_see_a_torn_sample() {
        let s = Arc::new(Slot::default());
        let w = {
            let s = s.clone();
            std::thread::spawn(move || {
                for i in 1..200_000u64 {
                    s.store(&sample(i));
                }
            })
        };
        let mut last = 0;
        let mut reads = 0u64;
        while !w.is_finished() || reads < 1000 {
            if let Some(x) = s.load() {
                assert_eq!(x, sample(x.t_us), "torn read");
                assert!(x.t_us >= last, "went back from {last} to {}", x.t_us);
                last = x.t_us;
                reads += 1;
            }
        }
        w.join().unwrap();
        assert_eq!(s.load().unwrap().t_us, 199_999);
    }
}
