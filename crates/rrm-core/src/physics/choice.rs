//! Which representation of the static mesh a body collides with, with hysteresis.
//!
//! Representations are numbered by fineness: 0 is the coarsest cut, the last is the exact
//! triangle mesh. A body is made finer at once when its eccentricity asks for it, and made
//! coarser only when a `hysteresis` degrees smaller eccentricity would still allow it, and only to
//! a representation it does not overlap (coarse bounds contain the finer ones, so a body resting
//! on a fine one sits inside a coarse one; switching then would push it out: energy from
//! nowhere).

/// The representation for the next step.
/// `need`: the coarsest fineness allowed at the body's eccentricity; `allow`: the same at the
/// eccentricity less the hysteresis band (>= `need`); `overlaps(f)`: whether the body overlaps
/// representation `f`.
pub fn next(current: u32, need: u32, allow: u32, overlaps: impl Fn(u32) -> bool) -> u32 {
    debug_assert!(allow >= need);
    if current < need {
        return need;
    }
    if current > allow {
        if let Some(f) = (allow..current).find(|&f| !overlaps(f)) {
            return f;
        }
    }
    current
}

#[cfg(test)]
mod tests {
    use super::next;

    #[test]
    fn refines_at_once_and_coarsens_only_past_the_band() {
        let free = |_| false;
        assert_eq!(next(0, 1, 1, free), 1, "needs the exact mesh: switch now");
        assert_eq!(next(1, 0, 1, free), 1, "inside the band: keep");
        assert_eq!(next(1, 0, 0, free), 0, "past the band: coarsen");
        assert_eq!(next(3, 1, 2, free), 2, "coarsen as far as the band allows");
    }

    #[test]
    fn never_coarsens_into_an_overlapped_bound() {
        assert_eq!(next(3, 0, 0, |f| f < 2), 2, "the coarsest free one");
        assert_eq!(next(3, 0, 0, |_| true), 3, "all overlapped: stay");
    }
}
