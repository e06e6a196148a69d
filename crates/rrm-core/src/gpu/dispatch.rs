//! Sizing of compute dispatches (the host side of shaders/common/dispatch.wgsl).

use super::types::{SPREAD, WG};
use crate::error::{invalid, Result};

/// Workgroup grid for `workgroups`: split over x and y when it exceeds the per-dimension limit,
/// and padded so that x * y is a multiple of SPREAD (linear_id interleaves workgroups in SPREAD
/// slices; padding invocations own no work).
pub fn dims(workgroups: u32, max: u32) -> (u32, u32) {
    let max = max - max % SPREAD;
    let w = workgroups.max(1);
    let y = w.div_ceil(max);
    (w.div_ceil(y).next_multiple_of(SPREAD), y)
}

/// The grid for one invocation per item, WG invocations per workgroup.
pub fn for_invocations(items: u64, max: u32) -> Result<(u32, u32)> {
    let workgroups = u32::try_from(items.div_ceil(u64::from(WG)))
        .map_err(|_| invalid(format!("{items} invocations are too many to dispatch")))?;
    Ok(dims(workgroups, max))
}

#[cfg(test)]
mod tests {
    use super::dims;

    #[test]
    fn splits_only_past_the_limit_and_pads_to_the_interleave() {
        assert_eq!(dims(100, 65535), (112, 1));
        assert_eq!(dims(1, 65535), (16, 1));
        let (x, y) = dims(200_000, 65535);
        assert!(x <= 65535 && x * y >= 200_000 && y == 4 && (x * y) % 16 == 0);
        for w in [1, 15, 16, 17, 65535, 65536, 1_000_003] {
            let (x, y) = dims(w, 65535);
            assert!(
                x <= 65535 && x * y >= w && (x * y) % 16 == 0,
                "{w}: {x} x {y}"
            );
        }
    }
}
