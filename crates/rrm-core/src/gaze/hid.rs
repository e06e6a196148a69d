//! HID eye trackers (usage page 0x12, "Eye and Head Trackers", HUTRR74): a report-descriptor
//! parser and a Tracking Data input-report parser. Pure functions on bytes; reading the device
//! is left to hidapi in Python.
//!
//! The Tracking Data collection (usage 0x10) carries the Sensor Timestamp (0x20, often as eight
//! 8-bit fields) and the Gaze Point (0x24), a physical collection of Position X (0x21) and
//! Position Y (0x22), in micrometres from the top-left of the calibrated screen.

use super::{DropReason, Parsed, Raw};
use crate::error::{invalid, Result};

pub const PAGE_EYE_HEAD_TRACKERS: u16 = 0x12;
pub const USAGE_EYE_TRACKER: u16 = 0x01;
pub const USAGE_TRACKING_DATA: u16 = 0x10;
pub const USAGE_SENSOR_TIMESTAMP: u16 = 0x20;
pub const USAGE_POSITION_X: u16 = 0x21;
pub const USAGE_POSITION_Y: u16 = 0x22;
pub const USAGE_GAZE_POINT: u16 = 0x24;

/// Limits against hostile descriptors.
const MAX_DESCRIPTOR: usize = 4096;
const MAX_FIELDS: usize = 4096;
const MAX_REPORT_BITS: u32 = 8 * 4096;
const MAX_DEPTH: usize = 32;

/// One input field (one report-count element) of a report.
#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    pub report_id: u8,
    pub bit_offset: u32,
    pub bit_size: u32,
    pub page: u16,
    pub usage: u16,
    pub logical_min: i64,
    pub logical_max: i64,
    pub unit: u32,
    pub unit_exponent: i8,
    /// Usages (page << 16 | usage) of the enclosing collections, outermost first.
    pub collections: Vec<u32>,
}

/// The input fields of a descriptor and where the Tracking Data report's values lie.
#[derive(Debug, Clone, PartialEq)]
pub struct Descriptor {
    pub fields: Vec<Field>,
    /// Whether reports start with a report-id byte.
    pub uses_report_ids: bool,
    pub tracking: Option<Tracking>,
}

/// Field indices of the Tracking Data values, all in one report.
#[derive(Debug, Clone, PartialEq)]
pub struct Tracking {
    pub report_id: u8,
    /// Input report length in bytes, without the report-id byte.
    pub report_len: usize,
    pub timestamp: Vec<usize>,
    pub gaze_x: usize,
    pub gaze_y: usize,
}

/// A parsed Tracking Data report, values in the device's units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingData {
    pub report_id: u8,
    pub timestamp: u64,
    /// The timestamp in microseconds (by the field's unit exponent when its unit is seconds;
    /// taken as microseconds otherwise, as HUTRR74 specifies).
    pub timestamp_us: u64,
    pub gaze_x: i64,
    pub gaze_y: i64,
    /// Both gaze values lie within their logical range (HID's convention for "no data").
    pub valid: bool,
}

#[derive(Clone, Default)]
struct Globals {
    page: u16,
    logical_min: i64,
    logical_max: i64,
    unit: u32,
    unit_exponent: i8,
    report_size: u32,
    report_id: u8,
    report_count: u32,
}

fn unsigned(d: &[u8]) -> u32 {
    d.iter().rev().fold(0u32, |a, &b| a << 8 | u32::from(b))
}

fn signed(d: &[u8]) -> i64 {
    match d.len() {
        0 => 0,
        1 => i64::from(d[0] as i8),
        2 => i64::from(i16::from_le_bytes([d[0], d[1]])),
        _ => i64::from(i32::from_le_bytes([d[0], d[1], d[2], d[3]])),
    }
}

/// Parses a report descriptor (items per the HID 1.11 spec, section 6.2.2).
pub fn parse_descriptor(desc: &[u8]) -> Result<Descriptor> {
    if desc.is_empty() || desc.len() > MAX_DESCRIPTOR {
        return Err(invalid(format!(
            "a report descriptor must be 1 to {MAX_DESCRIPTOR} bytes, got {}",
            desc.len()
        )));
    }
    let mut g = Globals::default();
    let mut stack: Vec<Globals> = vec![];
    let mut usages: Vec<u32> = vec![];
    let mut usage_range: Option<(u32, u32)> = None;
    let mut collections: Vec<u32> = vec![];
    let mut fields: Vec<Field> = vec![];
    let mut bits: std::collections::HashMap<u8, u32> = Default::default();
    let mut uses_ids = false;
    let mut i = 0;
    while i < desc.len() {
        let prefix = desc[i];
        if prefix == 0xFE {
            // Long item: size, tag, data. None are defined; skip.
            let n = *desc
                .get(i + 1)
                .ok_or_else(|| invalid("descriptor ends inside a long item"))?
                as usize;
            i += 3 + n;
            continue;
        }
        let size = [0, 1, 2, 4][(prefix & 3) as usize];
        let data = desc
            .get(i + 1..i + 1 + size)
            .ok_or_else(|| invalid(format!("descriptor ends inside the item at byte {i}")))?;
        let (kind, tag) = ((prefix >> 2) & 3, prefix >> 4);
        let u = unsigned(data);
        match (kind, tag) {
            // Main items.
            (0, 0x8) => {
                // Input. Constant fields are padding; array fields carry no values we read.
                let (count, bsize) = (g.report_count, g.report_size);
                let total = count
                    .checked_mul(bsize)
                    .ok_or_else(|| invalid("report too large"))?;
                let off = bits.entry(g.report_id).or_insert(0);
                if *off + total > MAX_REPORT_BITS || fields.len() + count as usize > MAX_FIELDS {
                    return Err(invalid(
                        "the descriptor describes reports larger than 4096 bytes",
                    ));
                }
                let constant = u & 1 != 0;
                let variable = u & 2 != 0;
                // Before any Report Size the fields have 0 bits: no value to read.
                if !constant && variable && bsize > 0 {
                    for k in 0..count {
                        let usage = match usage_range {
                            // Saturating: a range may start at u32::MAX.
                            Some((lo, hi)) => lo.saturating_add(k).min(hi),
                            None => *usages.get(k as usize).or(usages.last()).unwrap_or(&0),
                        };
                        let page = if usage > 0xFFFF {
                            (usage >> 16) as u16
                        } else {
                            g.page
                        };
                        fields.push(Field {
                            report_id: g.report_id,
                            bit_offset: *off + k * bsize,
                            bit_size: bsize,
                            page,
                            usage: usage as u16,
                            logical_min: g.logical_min,
                            logical_max: g.logical_max,
                            unit: g.unit,
                            unit_exponent: g.unit_exponent,
                            collections: collections.clone(),
                        });
                    }
                }
                *off += total;
                usages.clear();
                usage_range = None;
            }
            (0, 0x9) | (0, 0xB) => {
                // Output and Feature: not read; they use their own offsets.
                usages.clear();
                usage_range = None;
            }
            (0, 0xA) => {
                if collections.len() >= MAX_DEPTH {
                    return Err(invalid("collections nested deeper than 32"));
                }
                let usage = usages.first().copied().unwrap_or(0);
                let full = if usage > 0xFFFF {
                    usage
                } else {
                    u32::from(g.page) << 16 | usage
                };
                collections.push(full);
                usages.clear();
                usage_range = None;
            }
            (0, 0xC) => {
                collections
                    .pop()
                    .ok_or_else(|| invalid("End Collection without a Collection"))?;
            }
            // Global items.
            (1, 0x0) => g.page = u as u16,
            (1, 0x1) => g.logical_min = signed(data),
            (1, 0x2) => {
                // Signed if the minimum is negative, else unsigned (the common convention).
                g.logical_max = if g.logical_min < 0 {
                    signed(data)
                } else {
                    i64::from(u)
                };
            }
            (1, 0x5) => {
                // 4-bit two's complement.
                let e = (u & 0xF) as i8;
                g.unit_exponent = if e > 7 { e - 16 } else { e };
            }
            (1, 0x6) => g.unit = u,
            (1, 0x7) => {
                if u == 0 || u > 64 {
                    return Err(invalid(format!(
                        "report size must be 1 to 64 bits, got {u}"
                    )));
                }
                g.report_size = u;
            }
            (1, 0x8) => {
                if u == 0 || u > 255 {
                    return Err(invalid(format!("report id must be 1 to 255, got {u}")));
                }
                g.report_id = u as u8;
                uses_ids = true;
            }
            (1, 0x9) => {
                if u > 4096 {
                    return Err(invalid(format!("report count {u} is too large")));
                }
                g.report_count = u;
            }
            (1, 0xA) => {
                if stack.len() >= 16 {
                    return Err(invalid("Push nested deeper than 16"));
                }
                stack.push(g.clone());
            }
            (1, 0xB) => g = stack.pop().ok_or_else(|| invalid("Pop without Push"))?,
            // Local items.
            (2, 0x0) => usages.push(if size == 4 { u } else { u & 0xFFFF }),
            (2, 0x1) => usage_range = Some((u, usage_range.map_or(u, |r| r.1))),
            (2, 0x2) => usage_range = Some((usage_range.map_or(0, |r| r.0), u)),
            _ => {}
        }
        i += 1 + size;
    }
    if !collections.is_empty() {
        return Err(invalid("the descriptor ends with a collection still open"));
    }
    let tracking = find_tracking(&fields, &bits);
    Ok(Descriptor {
        fields,
        uses_report_ids: uses_ids,
        tracking,
    })
}

fn in_collection(f: &Field, usage: u16) -> bool {
    f.collections
        .iter()
        .any(|&c| c == u32::from(PAGE_EYE_HEAD_TRACKERS) << 16 | u32::from(usage))
}

fn find_tracking(fields: &[Field], bits: &std::collections::HashMap<u8, u32>) -> Option<Tracking> {
    let on_page = |f: &Field, u: u16| f.page == PAGE_EYE_HEAD_TRACKERS && f.usage == u;
    let gx = fields
        .iter()
        .position(|f| on_page(f, USAGE_POSITION_X) && in_collection(f, USAGE_GAZE_POINT))?;
    let id = fields[gx].report_id;
    let gy = fields.iter().position(|f| {
        f.report_id == id && on_page(f, USAGE_POSITION_Y) && in_collection(f, USAGE_GAZE_POINT)
    })?;
    let timestamp: Vec<usize> = (0..fields.len())
        .filter(|&i| fields[i].report_id == id && on_page(&fields[i], USAGE_SENSOR_TIMESTAMP))
        .collect();
    let ts_bits: u32 = timestamp.iter().map(|&i| fields[i].bit_size).sum();
    if timestamp.is_empty() || ts_bits > 64 {
        return None;
    }
    Some(Tracking {
        report_id: id,
        report_len: bits.get(&id).map_or(0, |b| b.div_ceil(8) as usize),
        timestamp,
        gaze_x: gx,
        gaze_y: gy,
    })
}

/// Bits [offset, offset + size) of `data`, little-endian (size <= 64).
fn extract(data: &[u8], offset: u32, size: u32) -> u64 {
    let mut v = 0u64;
    for k in 0..size {
        let bit = offset + k;
        if data[(bit / 8) as usize] >> (bit % 8) & 1 == 1 {
            v |= 1 << k;
        }
    }
    v
}

fn value(f: &Field, data: &[u8]) -> i64 {
    let v = extract(data, f.bit_offset, f.bit_size);
    if f.logical_min < 0 && f.bit_size < 64 && v >> (f.bit_size - 1) & 1 == 1 {
        (v | !0u64 << f.bit_size) as i64
    } else {
        v as i64
    }
}

const NO_TRACKING: &str = "the report descriptor has no Tracking Data report with a Sensor \
     Timestamp and a Gaze Point (usage page 0x12)";

impl Descriptor {
    /// Parses an input report (with its report-id byte first when the descriptor uses ids).
    /// Reports of other ids are `Ignored`; short ones are `Truncated`.
    pub fn parse_report(
        &self,
        report: &[u8],
    ) -> std::result::Result<Option<TrackingData>, DropReason> {
        let t = self.tracking.as_ref().ok_or(DropReason::Garbage)?;
        if report.is_empty() {
            return Err(DropReason::Empty);
        }
        let data = if self.uses_report_ids {
            if report[0] != t.report_id {
                return Ok(None);
            }
            &report[1..]
        } else {
            report
        };
        if data.len() < t.report_len {
            return Err(DropReason::Truncated);
        }
        let mut ts = 0u64;
        let mut shift = 0;
        for &i in &t.timestamp {
            let f = &self.fields[i];
            ts |= extract(data, f.bit_offset, f.bit_size) << shift;
            shift += f.bit_size;
        }
        let tf = &self.fields[t.timestamp[0]];
        // Unit 0x1001: SI linear, seconds to the power 1.
        let timestamp_us = if tf.unit == 0x1001 {
            let s = ts as f64 * 10f64.powi(i32::from(tf.unit_exponent));
            (s * 1e6).min(u64::MAX as f64) as u64
        } else {
            ts
        };
        let (fx, fy) = (&self.fields[t.gaze_x], &self.fields[t.gaze_y]);
        let (gx, gy) = (value(fx, data), value(fy, data));
        let in_range = |f: &Field, v: i64| {
            f.logical_min >= f.logical_max || (f.logical_min..=f.logical_max).contains(&v)
        };
        Ok(Some(TrackingData {
            report_id: t.report_id,
            timestamp: ts,
            timestamp_us,
            gaze_x: gx,
            gaze_y: gy,
            valid: in_range(fx, gx) && in_range(fy, gy),
        }))
    }

    /// An eye tracker's descriptor: one with a Tracking Data report, or an error saying so.
    pub fn eye_tracker(desc: &[u8]) -> Result<Descriptor> {
        let d = parse_descriptor(desc)?;
        if d.tracking.is_none() {
            return Err(crate::error::invalid(NO_TRACKING));
        }
        Ok(d)
    }

    /// The Tracking Data of one report, as an error for anything else (another report id, a
    /// bad report): what a caller that asked for this one report wants.
    pub fn tracking_data(&self, report: &[u8]) -> Result<TrackingData> {
        use crate::error::invalid;
        match self.parse_report(report) {
            Ok(Some(t)) => Ok(t),
            Ok(None) => Err(invalid(format!(
                "report id {} is not the Tracking Data report ({})",
                report[0],
                self.tracking.as_ref().map_or(0, |t| t.report_id)
            ))),
            Err(DropReason::Garbage) => Err(invalid(NO_TRACKING)),
            Err(e) => Err(invalid(format!("bad report: {}", e.name()))),
        }
    }

    /// A report as a feed input: gaze in the device's units (micrometres on the screen).
    pub fn parse_sample(&self, report: &[u8]) -> Parsed {
        match self.parse_report(report) {
            Err(d) => Parsed::Dropped(d),
            Ok(None) => Parsed::Ignored,
            Ok(Some(t)) => Parsed::Sample(Raw {
                t_us: t.timestamp_us,
                x: t.gaze_x as f64,
                y: t.gaze_y as f64,
                valid: t.valid,
                normalised: false,
                seq: None,
            }),
        }
    }
}

/// A realistic eye-tracker report descriptor, written from the HID Usage Tables' "Eye and Head
/// Trackers" page in the layout of the Windows eye-tracker HID sample: report 0x10 (Tracking
/// Data) with 3 padding bytes, an 8-byte sensor timestamp, the gaze point (two signed 32-bit
/// values) and both eye positions (three each); then a Capabilities feature report.
pub const EXAMPLE_DESCRIPTOR: &[u8] = &[
    0x05, 0x12, //       Usage Page (Eye and Head Trackers)
    0x09, 0x01, //       Usage (Eye Tracker)
    0xA1, 0x01, //       Collection (Application)
    0x09, 0x10, //         Usage (Tracking Data)
    0xA1, 0x02, //         Collection (Logical)
    0x85, 0x10, //           Report ID (0x10)
    0x15, 0x00, //           Logical Minimum (0)
    0x26, 0xFF, 0x00, //     Logical Maximum (255)
    0x75, 0x08, //           Report Size (8)
    0x95, 0x03, //           Report Count (3)
    0x81, 0x03, //           Input (Constant, Variable): padding
    0x09, 0x20, //           Usage (Sensor Timestamp)
    0x95, 0x08, //           Report Count (8)
    0x81, 0x02, //           Input (Data, Variable, Absolute)
    0x95, 0x01, //           Report Count (1)
    0x75, 0x20, //           Report Size (32)
    0x17, 0x00, 0x00, 0x00, 0x80, // Logical Minimum (-2^31)
    0x27, 0xFF, 0xFF, 0xFF, 0x7F, // Logical Maximum (2^31 - 1)
    0x09, 0x24, //           Usage (Gaze Point)
    0xA1, 0x00, //           Collection (Physical)
    0x95, 0x02, //             Report Count (2)
    0x09, 0x21, //             Usage (Position X)
    0x09, 0x22, //             Usage (Position Y)
    0x81, 0x02, //             Input (Data, Variable, Absolute)
    0xC0, //                 End Collection
    0x09, 0x25, //           Usage (Left Eye Position)
    0xA1, 0x00, //           Collection (Physical)
    0x95, 0x03, //             Report Count (3)
    0x09, 0x21, 0x09, 0x22, 0x09, 0x23, // Usage (Position X, Y, Z)
    0x81, 0x02, //             Input (Data, Variable, Absolute)
    0xC0, //                 End Collection
    0x09, 0x26, //           Usage (Right Eye Position)
    0xA1, 0x00, //           Collection (Physical)
    0x95, 0x03, //             Report Count (3)
    0x09, 0x21, 0x09, 0x22, 0x09, 0x23, // Usage (Position X, Y, Z)
    0x81, 0x02, //             Input (Data, Variable, Absolute)
    0xC0, //                 End Collection
    0xC0, //               End Collection
    0x09, 0x11, //         Usage (Capabilities)
    0xA1, 0x02, //         Collection (Logical)
    0x85, 0x11, //           Report ID (0x11)
    0x75, 0x08, 0x95, 0x01, // Report Size (8), Report Count (1)
    0x15, 0x01, 0x25, 0x04, // Logical Minimum (1), Logical Maximum (4)
    0x0A, 0x00, 0x01, //     Usage (Tracker Quality)
    0xB1, 0x03, //           Feature (Constant, Variable)
    0xC0, //               End Collection
    0xC0, //             End Collection
];

/// A Tracking Data report for `EXAMPLE_DESCRIPTOR`: report id, padding, timestamp, gaze point,
/// and both eye positions (zeros).
pub fn example_report(timestamp_us: u64, gaze_x_um: i32, gaze_y_um: i32) -> Vec<u8> {
    let mut r = vec![0x10, 0, 0, 0];
    r.extend_from_slice(&timestamp_us.to_le_bytes());
    r.extend_from_slice(&gaze_x_um.to_le_bytes());
    r.extend_from_slice(&gaze_y_um.to_le_bytes());
    r.extend_from_slice(&[0u8; 24]);
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    #[test]
    fn example_descriptor_layout() {
        let d = parse_descriptor(EXAMPLE_DESCRIPTOR).unwrap();
        let t = d.tracking.clone().unwrap();
        assert!(d.uses_report_ids);
        assert_eq!(t.report_id, 0x10);
        // 3 + 8 bytes, then 2 + 3 + 3 int32s.
        assert_eq!(t.report_len, 3 + 8 + 8 * 4);
        assert_eq!(t.timestamp.len(), 8);
        assert_eq!(d.fields[t.gaze_x].bit_offset, 88);
        assert_eq!(d.fields[t.gaze_y].bit_offset, 120);
        assert_eq!(d.fields[t.gaze_x].logical_min, -(1 << 31));
        // The left eye's X is a Position X too, but not in the Gaze Point collection.
        assert_eq!(
            d.fields
                .iter()
                .filter(|f| f.usage == USAGE_POSITION_X)
                .count(),
            3
        );
    }

    #[test]
    fn parses_a_report() {
        let d = parse_descriptor(EXAMPLE_DESCRIPTOR).unwrap();
        let r = example_report(0x0123_4567_89AB_CDEF, 265_650, -12);
        let t = d.parse_report(&r).unwrap().unwrap();
        assert_eq!(
            (t.timestamp_us, t.gaze_x, t.gaze_y, t.valid),
            (0x0123_4567_89AB_CDEF, 265_650, -12, true)
        );
        assert_eq!(d.parse_report(&r[..20]), Err(DropReason::Truncated));
        assert_eq!(d.parse_report(&[0x11, 1]), Ok(None));
        assert_eq!(d.parse_report(&[]), Err(DropReason::Empty));
    }

    #[test]
    fn bit_packed_fields_and_seconds() {
        // No report ids; a 12-bit timestamp in ms (unit seconds, exponent -3), 10-bit unsigned x/y.
        let desc = [
            0x05, 0x12, 0x09, 0x01, 0xA1, 0x01, 0x09, 0x10, 0xA1, 0x02, //
            0x09, 0x20, 0x75, 0x0C, 0x95, 0x01, 0x66, 0x01, 0x10, 0x55, 0x0D, 0x81, 0x02, //
            0x09, 0x24, 0xA1, 0x00, 0x15, 0x00, 0x26, 0xFF, 0x03, 0x75, 0x0A, 0x95, 0x02, //
            0x09, 0x21, 0x09, 0x22, 0x81, 0x02, 0xC0, 0xC0, 0xC0,
        ];
        let d = parse_descriptor(&desc).unwrap();
        assert!(!d.uses_report_ids);
        // ts = 0x123 ms, x = 0x2AB, y = 0x3CD: bits laid out little-endian.
        let v: u64 = 0x123 | 0x2AB << 12 | 0x3CD << 22;
        let t = d.parse_report(&v.to_le_bytes()[..4]).unwrap().unwrap();
        assert_eq!(
            (t.timestamp, t.timestamp_us, t.gaze_x, t.gaze_y),
            (0x123, 0x123 * 1000, 0x2AB, 0x3CD)
        );
    }

    #[test]
    fn bad_descriptors_are_errors() {
        assert!(parse_descriptor(&[]).is_err());
        assert!(parse_descriptor(&[0xA1, 0x01]).is_err()); // collection left open
        assert!(parse_descriptor(&[0xC0]).is_err());
        assert!(parse_descriptor(&[0x27, 0xFF]).is_err()); // item cut short
        assert!(parse_descriptor(&[0x75, 0x00]).is_err());
        assert!(parse_descriptor(&[0xB4]).is_err()); // Pop without Push
        let d = parse_descriptor(&[0x05, 0x01, 0x09, 0x02]).unwrap(); // a mouse page: no tracking
        assert!(d.tracking.is_none());
        assert_eq!(d.parse_report(&[1, 2]), Err(DropReason::Garbage));
    }

    /// Found by tests/suite/cpu/fuzz_parsers.rs: an Input before any Report Size made 0-bit fields, whose
    /// sign extension (a negative Logical Minimum) computes `bit_size - 1` and overflowed.
    #[test]
    fn an_input_before_a_report_size_makes_no_fields() {
        // Usage Page (0x12), Logical Minimum (-128), Report Count (2), Usage (X), Input.
        let desc = [0x05, 0x12, 0x15, 0x80, 0x95, 0x02, 0x09, 0x21, 0x81, 0x02];
        assert!(parse_descriptor(&desc).unwrap().fields.is_empty());
    }

    /// Found by tests/suite/cpu/fuzz_parsers.rs: a Usage Minimum of u32::MAX overflowed counting the
    /// range's usages (a panic in debug builds, usage 0 in release ones).
    #[test]
    fn a_usage_range_at_u32_max_stays_there() {
        // Report Size (8), Report Count (2), Usage Minimum and Maximum (u32::MAX), Input.
        let desc = [
            0x75, 0x08, 0x95, 0x02, 0x1B, 0xFF, 0xFF, 0xFF, 0xFF, 0x2B, 0xFF, 0xFF, 0xFF, 0xFF,
            0x81, 0x02,
        ];
        let d = parse_descriptor(&desc).unwrap();
        let usages: Vec<_> = d.fields.iter().map(|f| (f.page, f.usage)).collect();
        assert_eq!(usages, vec![(0xFFFF, 0xFFFF); 2]);
    }

    /// Seeded mutations of the descriptor and of reports: never a panic.
    #[test]
    fn fuzz_descriptor_and_reports() {
        let mut rng = Rng::new(0x41D);
        let good = parse_descriptor(EXAMPLE_DESCRIPTOR).unwrap();
        for i in 0..100_000u64 {
            let mut d = EXAMPLE_DESCRIPTOR.to_vec();
            for _ in 0..1 + rng.next_u64() % 3 {
                let k = (rng.next_u64() as usize) % d.len();
                match rng.next_u64() % 3 {
                    0 => d[k] = rng.next_u64() as u8,
                    1 => d.truncate(k.max(1)),
                    _ => d.insert(k, rng.next_u64() as u8),
                }
            }
            if let Ok(p) = parse_descriptor(&d) {
                let _ = p.parse_report(&example_report(i, 1, 2));
            }
            let mut r = example_report(
                i,
                (rng.next_u64() >> 33) as i32,
                -((rng.next_u64() >> 33) as i32),
            );
            let k = (rng.next_u64() as usize) % r.len();
            r[k] = rng.next_u64() as u8;
            r.truncate((rng.next_u64() as usize) % 60);
            if let Ok(Some(t)) = good.parse_report(&r) {
                assert!(t.gaze_x.abs() <= 1 << 31 && t.gaze_y.abs() <= 1 << 31);
            }
        }
    }
}
