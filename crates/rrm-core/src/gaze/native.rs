//! The native gaze datagram: 32 bytes, little-endian.
//!
//! | offset | size | field                                                        |
//! |-------:|-----:|--------------------------------------------------------------|
//! |      0 |    4 | magic `b"RRMG"`                                              |
//! |      4 |    2 | version, u16 = 1                                             |
//! |      6 |    2 | flags, u16: bit 0 valid, bit 1 normalised; other bits zero   |
//! |      8 |    4 | sequence, u32, +1 per datagram (wraps)                       |
//! |     12 |    4 | reserved, u32 (ignored; send 0)                              |
//! |     16 |    8 | timestamp, u64, microseconds on the tracker's clock          |
//! |     24 |    4 | x, f32: tracker pixels, or [0, 1] of the screen if normalised |
//! |     28 |    4 | y, f32, likewise (top-left origin, y down)                   |

use super::{DropReason, Parsed, Raw};

pub const MAGIC: [u8; 4] = *b"RRMG";
pub const VERSION: u16 = 1;
pub const LEN: usize = 32;
pub const FLAG_VALID: u16 = 1;
pub const FLAG_NORMALISED: u16 = 2;

/// Builds a datagram.
pub fn encode(seq: u32, t_us: u64, x: f32, y: f32, valid: bool, normalised: bool) -> [u8; LEN] {
    let mut d = [0u8; LEN];
    let flags = if valid { FLAG_VALID } else { 0 } | if normalised { FLAG_NORMALISED } else { 0 };
    d[0..4].copy_from_slice(&MAGIC);
    d[4..6].copy_from_slice(&VERSION.to_le_bytes());
    d[6..8].copy_from_slice(&flags.to_le_bytes());
    d[8..12].copy_from_slice(&seq.to_le_bytes());
    d[16..24].copy_from_slice(&t_us.to_le_bytes());
    d[24..28].copy_from_slice(&x.to_le_bytes());
    d[28..32].copy_from_slice(&y.to_le_bytes());
    d
}

fn u16_at(d: &[u8], i: usize) -> u16 {
    u16::from_le_bytes([d[i], d[i + 1]])
}

/// Parses one datagram. A valid sample must have finite coordinates; an invalid one may carry
/// anything there (trackers send NaN or zeros when the eye is lost).
pub fn parse(d: &[u8]) -> Parsed {
    if d.is_empty() {
        return Parsed::Dropped(DropReason::Empty);
    }
    if d.len() >= 4 && d[0..4] != MAGIC {
        return Parsed::Dropped(DropReason::BadMagic);
    }
    if d.len() < LEN {
        return Parsed::Dropped(DropReason::Truncated);
    }
    if d.len() > LEN {
        return Parsed::Dropped(DropReason::Oversized);
    }
    if u16_at(d, 4) != VERSION {
        return Parsed::Dropped(DropReason::BadVersion);
    }
    let flags = u16_at(d, 6);
    if flags & !(FLAG_VALID | FLAG_NORMALISED) != 0 {
        return Parsed::Dropped(DropReason::BadFlags);
    }
    let seq = u32::from_le_bytes(d[8..12].try_into().unwrap_or_default());
    let t_us = u64::from_le_bytes(d[16..24].try_into().unwrap_or_default());
    let x = f32::from_le_bytes(d[24..28].try_into().unwrap_or_default());
    let y = f32::from_le_bytes(d[28..32].try_into().unwrap_or_default());
    let valid = flags & FLAG_VALID != 0;
    if valid && !(x.is_finite() && y.is_finite()) {
        return Parsed::Dropped(DropReason::NonFinite);
    }
    Parsed::Sample(Raw {
        t_us,
        x: f64::from(x),
        y: f64::from(y),
        valid,
        normalised: flags & FLAG_NORMALISED != 0,
        seq: Some(seq),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gaze::feed::{Checks, Config, Feed};
    use crate::rng::Rng;

    #[test]
    fn round_trip_and_layout() {
        let d = encode(7, 123_456, 10.5, -2.25, true, false);
        assert_eq!(&d[0..4], b"RRMG");
        assert_eq!(d[4..8], [1, 0, 1, 0]);
        assert_eq!(d[8..12], [7, 0, 0, 0]);
        assert_eq!(&d[16..24], &123_456u64.to_le_bytes());
        let Parsed::Sample(r) = parse(&d) else {
            panic!()
        };
        assert_eq!(
            (r.t_us, r.x, r.y, r.valid, r.normalised, r.seq),
            (123_456, 10.5, -2.25, true, false, Some(7))
        );
        let Parsed::Sample(r) = parse(&encode(1, 2, 0.5, 0.5, false, true)) else {
            panic!()
        };
        assert!(!r.valid && r.normalised);
    }

    #[test]
    fn each_bad_input_has_its_reason() {
        let good = encode(1, 1000, 1.0, 2.0, true, false);
        let with = |f: &dyn Fn(&mut Vec<u8>)| {
            let mut v = good.to_vec();
            f(&mut v);
            parse(&v)
        };
        assert_eq!(parse(&[]), Parsed::Dropped(DropReason::Empty));
        assert_eq!(parse(&good[..31]), Parsed::Dropped(DropReason::Truncated));
        assert_eq!(parse(&good[..3]), Parsed::Dropped(DropReason::Truncated));
        assert_eq!(with(&|v| v.push(0)), Parsed::Dropped(DropReason::Oversized));
        assert_eq!(
            with(&|v| v[0] = b'X'),
            Parsed::Dropped(DropReason::BadMagic)
        );
        assert_eq!(with(&|v| v[4] = 2), Parsed::Dropped(DropReason::BadVersion));
        assert_eq!(with(&|v| v[6] = 4), Parsed::Dropped(DropReason::BadFlags));
        assert_eq!(
            with(&|v| v[24..28].copy_from_slice(&f32::NAN.to_le_bytes())),
            Parsed::Dropped(DropReason::NonFinite)
        );
        assert_eq!(
            with(&|v| v[28..32].copy_from_slice(&f32::INFINITY.to_le_bytes())),
            Parsed::Dropped(DropReason::NonFinite)
        );
        // An invalid sample may carry NaN.
        assert!(matches!(
            parse(&encode(1, 1, f32::NAN, f32::NAN, false, false)),
            Parsed::Sample(_)
        ));
    }

    /// Seeded random mutations of valid datagrams through the parser and a feed: no panic, and
    /// everything accepted is finite and in range.
    #[test]
    fn fuzz_parser_and_feed() {
        let mut rng = Rng::new(0xF00D);
        let feed = Feed::new(Config::default(), Checks { clock: true }).unwrap();
        let m = feed.config().mapping;
        let specials: [[u8; 4]; 6] = [
            f32::NAN.to_le_bytes(),
            f32::INFINITY.to_le_bytes(),
            f32::NEG_INFINITY.to_le_bytes(),
            f32::MAX.to_le_bytes(),
            1e-45f32.to_le_bytes(),
            [0xFF; 4],
        ];
        let (mut accepted, n) = (0u64, 200_000u64);
        for i in 0..n {
            let mut d = encode(
                i as u32,
                1_000 * i,
                (rng.uniform() * 1920.0) as f32,
                (rng.uniform() * 1080.0) as f32,
                rng.uniform() < 0.9,
                rng.uniform() < 0.1,
            )
            .to_vec();
            for _ in 0..(rng.next_u64() % 4) {
                let k = (rng.next_u64() as usize) % d.len().max(1);
                match rng.next_u64() % 6 {
                    0 if !d.is_empty() => d[k] ^= 1 << (rng.next_u64() % 8),
                    1 if !d.is_empty() => d[k] = rng.next_u64() as u8,
                    2 => d.truncate(k),
                    3 => d.extend((0..rng.next_u64() % 40).map(|_| rng.next_u64() as u8)),
                    4 if d.len() >= 32 => {
                        let at = 24 + 4 * (rng.next_u64() % 2) as usize;
                        d[at..at + 4].copy_from_slice(&specials[(rng.next_u64() % 6) as usize]);
                    }
                    _ if d.len() >= 24 => d[16..24].copy_from_slice(&rng.next_u64().to_le_bytes()),
                    _ => {}
                }
            }
            let p = parse(&d);
            if let Parsed::Sample(r) = p {
                if r.valid {
                    assert!(r.x.is_finite() && r.y.is_finite());
                }
            }
            if feed.ingest(p, 1_000_000 * i) {
                accepted += 1;
                let s = feed.latest().unwrap();
                if s.valid {
                    let (tx, ty) = m.to_tracker_from_render(s.raw_x, s.raw_y);
                    assert!(m.in_range(tx, ty), "{s:?}");
                }
                assert!(s.t_us < 1 << 63);
            }
            if let Some(s) = feed.latest() {
                assert!(s.x.is_nan() == s.y.is_nan());
                assert!(!s.x.is_infinite() && !s.y.is_infinite(), "{s:?}");
            }
        }
        let st = feed.stats();
        assert_eq!(st.received, n);
        assert_eq!(st.received, st.accepted + st.ignored + st.dropped_total());
        assert!(accepted > n / 10 && st.dropped_total() > n / 10, "{st:?}");
    }
}
