//! What the benches share.

/// The image size: RRM_BENCH_SIZE=WxH, else `default`.
pub fn size(default: (u32, u32)) -> (u32, u32) {
    std::env::var("RRM_BENCH_SIZE")
        .ok()
        .and_then(|s| {
            let (w, h) = s.split_once('x')?;
            Some((w.parse().ok()?, h.parse().ok()?))
        })
        .unwrap_or(default)
}
