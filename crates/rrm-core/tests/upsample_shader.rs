//! The spatial-degradation upsample pass parses and validates under naga, with the workgroup size
//! the host divides by.

use naga::valid::{Capabilities, ValidationFlags, Validator};
use rrm_core::gpu::types::WG;
use rrm_core::render::upsample;

#[test]
fn upsample_pass_parses_and_validates() {
    let src = upsample::source();
    let module = naga::front::wgsl::parse_str(&src)
        .unwrap_or_else(|e| panic!("upsample: WGSL parse error:\n{}", e.emit_to_string(&src)));
    Validator::new(ValidationFlags::all(), Capabilities::default())
        .validate(&module)
        .unwrap_or_else(|e| {
            panic!(
                "upsample: naga validation error:\n{}",
                e.emit_to_string(&src)
            )
        });
    let ep = module
        .entry_points
        .iter()
        .find(|ep| ep.name == "main")
        .expect("upsample: no entry point named main");
    assert_eq!(ep.stage, naga::ShaderStage::Compute);
    assert_eq!(ep.workgroup_size, [WG, 1, 1]);
}
