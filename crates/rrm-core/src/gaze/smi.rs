//! SMI iView X remote-interface sample lines:
//! `ET_SPL <timestamp> <eye> <x> [<x>] <y> [<y>] ...`
//!
//! `<eye>` is `l`, `r` or `b`; binocular lines carry x for both eyes, then y for both, and the
//! eyes are averaged. Fields after the gaze (pupil sizes, eye positions) are ignored. iView X
//! reports 0 for an eye it has lost: a lost eye is left out of the average, and a sample with
//! no eye is invalid. Other `ET_` lines (calibration, `ET_FRM`, `ET_STR` echoes...) are
//! well-formed but carry no sample. The timestamp is the tracker clock in microseconds.

use super::{DropReason, Parsed, Raw};

/// Longest line accepted, bytes.
pub const MAX_LINE: usize = 1024;

/// The command that starts iView X streaming, and the one that stops it.
pub const START: &[u8] = b"ET_STR\n";
pub const STOP: &[u8] = b"ET_EST\n";

fn num(tok: Option<&str>) -> Result<f64, DropReason> {
    let t = tok.ok_or(DropReason::Truncated)?;
    let v: f64 = t.parse().map_err(|_| DropReason::Garbage)?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(DropReason::NonFinite)
    }
}

/// Parses one line (without its terminator).
pub fn parse_line(line: &[u8]) -> Parsed {
    if line.len() > MAX_LINE {
        return Parsed::Dropped(DropReason::Oversized);
    }
    let Ok(text) = std::str::from_utf8(line) else {
        return Parsed::Dropped(DropReason::Garbage);
    };
    let mut tok = text.split_ascii_whitespace();
    let Some(head) = tok.next() else {
        return Parsed::Dropped(DropReason::Empty);
    };
    if head != "ET_SPL" {
        let command = head.len() > 3
            && head.starts_with("ET_")
            && head
                .bytes()
                .all(|b| b.is_ascii_uppercase() || b.is_ascii_digit() || b == b'_');
        return if command {
            Parsed::Ignored
        } else {
            Parsed::Dropped(DropReason::Garbage)
        };
    }
    match sample(&mut tok) {
        Ok(r) => Parsed::Sample(r),
        Err(d) => Parsed::Dropped(d),
    }
}

fn sample<'a>(tok: &mut impl Iterator<Item = &'a str>) -> Result<Raw, DropReason> {
    let ts = tok.next().ok_or(DropReason::Truncated)?;
    if ts.is_empty() || ts.len() > 20 || !ts.bytes().all(|b| b.is_ascii_digit()) {
        return Err(DropReason::BadTimestamp);
    }
    let t_us: u64 = ts.parse().map_err(|_| DropReason::BadTimestamp)?;
    let eye = tok.next().ok_or(DropReason::Truncated)?;
    let eyes: Vec<(f64, f64)> = match eye.to_ascii_lowercase().as_str() {
        "l" | "r" => {
            let x = num(tok.next())?;
            vec![(x, num(tok.next())?)]
        }
        "b" => {
            let (xl, xr) = (num(tok.next())?, num(tok.next())?);
            let (yl, yr) = (num(tok.next())?, num(tok.next())?);
            vec![(xl, yl), (xr, yr)]
        }
        _ => return Err(DropReason::Garbage),
    };
    let seen: Vec<_> = eyes
        .into_iter()
        .filter(|&(x, y)| x != 0.0 || y != 0.0)
        .collect();
    let n = seen.len() as f64;
    let (x, y) = if seen.is_empty() {
        (0.0, 0.0)
    } else {
        // Each divided first: the mean of two finite values then stays finite.
        (
            seen.iter().map(|p| p.0 / n).sum::<f64>(),
            seen.iter().map(|p| p.1 / n).sum::<f64>(),
        )
    };
    Ok(Raw {
        t_us,
        x,
        y,
        valid: !seen.is_empty(),
        normalised: false,
        seq: None,
    })
}

/// Splits a datagram into lines (`\n` or `\r\n`); blank lines between are skipped. An empty
/// datagram yields one `Empty` drop.
pub fn parse_datagram(d: &[u8], mut each: impl FnMut(Parsed)) {
    if d.is_empty() {
        each(Parsed::Dropped(DropReason::Empty));
        return;
    }
    for line in d.split(|&b| b == b'\n') {
        let line = line.strip_suffix(b"\r").unwrap_or(line);
        if line.iter().all(|b| b.is_ascii_whitespace()) && !line.is_empty() {
            each(Parsed::Dropped(DropReason::Garbage));
        } else if !line.is_empty() {
            each(parse_line(line));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gaze::feed::{Checks, Config, Feed};
    use crate::rng::Rng;

    fn raw(p: Parsed) -> Raw {
        match p {
            Parsed::Sample(r) => r,
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn monocular_and_binocular() {
        let r = raw(parse_line(b"ET_SPL 91555722812 l 420.5 380 11.0 4.2"));
        assert_eq!(
            (r.t_us, r.x, r.y, r.valid, r.seq),
            (91_555_722_812, 420.5, 380.0, true, None)
        );
        let r = raw(parse_line(
            b"ET_SPL 100 b 400 420 380 390 11 11 0 0 600 600",
        ));
        assert_eq!((r.x, r.y), (410.0, 385.0));
        // One eye lost: the other alone.
        let r = raw(parse_line(b"ET_SPL 100 b 0 420 0 390"));
        assert_eq!((r.x, r.y, r.valid), (420.0, 390.0, true));
        assert!(!raw(parse_line(b"ET_SPL 100 b 0 0 0 0")).valid);
        assert!(!raw(parse_line(b"ET_SPL 100 r 0 0")).valid);
    }

    /// Found by tests/suite/cpu/fuzz_parsers.rs: two eyes near f64::MAX summed to infinity, a valid
    /// sample with an infinite x.
    #[test]
    fn the_mean_of_huge_eyes_is_finite() {
        let r = raw(parse_line(
            b"ET_SPL 3 b 1.7976931348623157e308 1.7976931348623157e308 3 5",
        ));
        assert_eq!((r.x, r.y, r.valid), (f64::MAX, 4.0, true));
    }

    #[test]
    fn other_lines_and_garbage() {
        assert_eq!(parse_line(b"ET_FRM \"%TS %SX %SY\""), Parsed::Ignored);
        assert_eq!(parse_line(b"ET_CAL 9"), Parsed::Ignored);
        for g in [
            &b"hello world"[..],
            b"\xff\xfe",
            b"ET_SPL 100 q 1 2",
            b"ET_SPL 100 l x 2",
            b"et_spl 1 l 1 1",
            b"ET_",
        ] {
            assert_eq!(
                parse_line(g),
                Parsed::Dropped(DropReason::Garbage),
                "{:?}",
                String::from_utf8_lossy(g)
            );
        }
        assert_eq!(
            parse_line(b"ET_SPL 100 b 1 2 3"),
            Parsed::Dropped(DropReason::Truncated)
        );
        assert_eq!(
            parse_line(b"ET_SPL"),
            Parsed::Dropped(DropReason::Truncated)
        );
        assert_eq!(
            parse_line(b"ET_SPL 100 l nan 2"),
            Parsed::Dropped(DropReason::NonFinite)
        );
        assert_eq!(
            parse_line(b"ET_SPL 100 l 1 inf"),
            Parsed::Dropped(DropReason::NonFinite)
        );
        assert_eq!(
            parse_line(b"ET_SPL -5 l 1 2"),
            Parsed::Dropped(DropReason::BadTimestamp)
        );
        assert_eq!(
            parse_line(b"ET_SPL 99999999999999999999999 l 1 2"),
            Parsed::Dropped(DropReason::BadTimestamp)
        );
        assert_eq!(
            parse_line(&[b'A'; MAX_LINE + 1]),
            Parsed::Dropped(DropReason::Oversized)
        );
    }

    #[test]
    fn datagrams_split_into_lines() {
        let mut got = vec![];
        parse_datagram(b"ET_SPL 1 l 1 2\r\nET_SPL 2 l 3 4\n\nET_FRM x\n", |p| {
            got.push(p)
        });
        assert_eq!(got.len(), 3);
        assert_eq!(got[2], Parsed::Ignored);
        got.clear();
        parse_datagram(b"", |p| got.push(p));
        assert_eq!(got, vec![Parsed::Dropped(DropReason::Empty)]);
    }

    /// Seeded random mutations of sample lines through the parser and a feed.
    #[test]
    fn fuzz_parser_and_feed() {
        let mut rng = Rng::new(0x5EED);
        let feed = Feed::new(Config::default(), Checks { clock: true }).unwrap();
        let m = feed.config().mapping;
        let pieces: [&[u8]; 12] = [
            b" ",
            b"nan",
            b"inf",
            b"-",
            b"e308",
            b"ET_",
            b"\xff",
            b"0",
            b"1e400",
            b"b",
            b"\t",
            b"99999999999999999999",
        ];
        let n = 200_000u64;
        let mut accepted = 0;
        for i in 0..n {
            let eye = ["l", "r", "b"][(rng.next_u64() % 3) as usize];
            let mut line = if eye == "b" {
                format!(
                    "ET_SPL {} b {:.2} {:.2} {:.2} {:.2} 11 11",
                    1000 * i,
                    rng.uniform() * 1920.0,
                    rng.uniform() * 1920.0,
                    rng.uniform() * 1080.0,
                    rng.uniform() * 1080.0
                )
            } else {
                format!(
                    "ET_SPL {} {eye} {:.2} {:.2} 11",
                    1000 * i,
                    rng.uniform() * 1920.0,
                    rng.uniform() * 1080.0
                )
            }
            .into_bytes();
            for _ in 0..(rng.next_u64() % 4) {
                let k = (rng.next_u64() as usize) % line.len().max(1);
                match rng.next_u64() % 5 {
                    0 if !line.is_empty() => line[k] = rng.next_u64() as u8,
                    1 => line.truncate(k),
                    2 => {
                        let p = pieces[(rng.next_u64() % 12) as usize];
                        line.splice(k..k, p.iter().copied());
                    }
                    3 if !line.is_empty() => {
                        line.remove(k);
                    }
                    _ => line.extend((0..rng.next_u64() % 2000).map(|_| b'7')),
                }
            }
            let mut got = vec![];
            parse_datagram(&line, |p| got.push(p));
            for p in got {
                if let Parsed::Sample(r) = p {
                    assert!(r.x.is_finite() && r.y.is_finite(), "{r:?}");
                }
                if feed.ingest(p, 1_000_000 * i) {
                    accepted += 1;
                    let s = feed.latest().unwrap();
                    if s.valid {
                        let (tx, ty) = m.to_tracker_from_render(s.raw_x, s.raw_y);
                        assert!(m.in_range(tx, ty), "{s:?}");
                        assert!(s.x.is_finite() && s.y.is_finite());
                    }
                }
            }
        }
        let st = feed.stats();
        assert_eq!(st.received, st.accepted + st.ignored + st.dropped_total());
        assert!(accepted > n / 10 && st.dropped_total() > n / 20, "{st:?}");
    }
}
