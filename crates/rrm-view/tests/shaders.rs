//! The viewer's two passes (shaders/view.wgsl, shaders/view_marks.wgsl): each parses and
//! validates as it is assembled (prelude and file), and each uniform struct has the size of
//! its Rust mirror.

use naga::valid::{Capabilities, ValidationFlags, Validator};
use rrm_view::{display, marks};

/// The module, validated, and the byte size naga lays struct `name` out with.
fn struct_size(label: &str, src: &str, name: &str) -> usize {
    let module = naga::front::wgsl::parse_str(src)
        .unwrap_or_else(|e| panic!("{label}: WGSL parse error:\n{}", e.emit_to_string(src)));
    Validator::new(ValidationFlags::all(), Capabilities::empty())
        .validate(&module)
        .unwrap_or_else(|e| panic!("{label}: naga validation error:\n{}", e.emit_to_string(src)));
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).expect("layout");
    let (handle, _) = module
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("{label}: no struct {name}"));
    layouter[handle].size as usize
}

#[test]
fn the_view_passes_validate_and_their_structs_match_the_rust_mirrors() {
    let view = display::shader_source();
    assert_eq!(
        struct_size("view", &view, "View"),
        std::mem::size_of::<display::ViewGpu>()
    );
    let m = marks::shader_source();
    let mark = std::mem::size_of::<marks::MarkGpu>();
    assert_eq!(struct_size("view marks", &m, "Mark"), mark);
    assert_eq!(
        struct_size("view marks", &m, "Marks"),
        16 + marks::MAX_MARKS * mark
    );
}
