//! Which representation of the static mesh a body collides with, with hysteresis.
//!
//! Representations are numbered by fineness: 0 is the coarsest, the last is the exact triangle
//! mesh. A body is made finer at once when its eccentricity asks for it, and made coarser only
//! when a `hysteresis` degrees smaller eccentricity would still allow it. Either way it goes only
//! to a representation it does not overlap: coarse bounds contain the true surface, so a body
//! resting on a finer one sits inside a coarser one, and switching would push it out (energy from
//! nowhere); simplified levels are not nested, so a finer level can overlap a body resting on a
//! coarser one, and a two-sided trimesh pushes a body inside it farther in. The exact mesh is
//! never overlapped (no body is inside the true solid).

/// The representation for the next step.
/// `need`: the coarsest fineness allowed at the body's eccentricity; `allow`: the same at the
/// eccentricity less the hysteresis band (>= `need`); `exact`: the exact mesh's number;
/// `overlaps(f)`: whether the body overlaps coarse representation `f`.
pub fn next(
    current: u32,
    need: u32,
    allow: u32,
    exact: u32,
    overlaps: impl Fn(u32) -> bool,
) -> u32 {
    debug_assert!(allow >= need && exact >= allow);
    if current < need {
        return (need..exact).find(|&f| !overlaps(f)).unwrap_or(exact);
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
        assert_eq!(
            next(0, 1, 1, 1, free),
            1,
            "needs the exact mesh: switch now"
        );
        assert_eq!(next(1, 0, 1, 1, free), 1, "inside the band: keep");
        assert_eq!(next(1, 0, 0, 1, free), 0, "past the band: coarsen");
        assert_eq!(
            next(3, 1, 2, 3, free),
            2,
            "coarsen as far as the band allows"
        );
    }

    #[test]
    fn never_coarsens_into_an_overlapped_bound() {
        assert_eq!(next(3, 0, 0, 3, |f| f < 2), 2, "the coarsest free one");
        assert_eq!(next(3, 0, 0, 3, |_| true), 3, "all overlapped: stay");
    }

    #[test]
    fn refines_past_an_overlapped_level() {
        assert_eq!(next(0, 1, 1, 3, |f| f == 1), 2, "the next free one");
        assert_eq!(
            next(0, 1, 1, 3, |_| true),
            3,
            "all overlapped: the exact mesh"
        );
    }
}
