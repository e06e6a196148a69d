//! The viewer's shader checks that need no GPU, as the core's (crates/rrm-core/tests/suite/cpu/
//! shaders.rs): view.wgsl (the image pass) and view_marks.wgsl (outline, cursor, letterbox)
//! with their preludes parse and validate under naga, their uniform structs have the byte
//! layout of the `#[repr(C)]` mirrors, and the flags they test are the Rust ones. Unit tests
//! rather than an integration test: cargo links no test binary of the whole tree for them.

use crate::display::{self, ViewGpu};
use crate::marks::{self, MarkGpu};
use naga::valid::{Capabilities, ValidationFlags, Validator};
use std::mem::{offset_of, size_of};

/// The module of `src`, validated.
fn module(label: &str, src: &str) -> naga::Module {
    let m = naga::front::wgsl::parse_str(src)
        .unwrap_or_else(|e| panic!("{label}: WGSL parse error:\n{}", e.emit_to_string(src)));
    Validator::new(ValidationFlags::all(), Capabilities::default())
        .validate(&m)
        .unwrap_or_else(|e| panic!("{label}: naga validation error:\n{}", e.emit_to_string(src)));
    m
}

/// Struct `name`'s (member, offset) in declaration order, and its size.
fn layout(m: &naga::Module, name: &str) -> (Vec<(String, usize)>, usize) {
    let mut layouter = naga::proc::Layouter::default();
    layouter
        .update(m.to_ctx())
        .unwrap_or_else(|e| panic!("naga layout error: {e:?}"));
    let (handle, ty) = m
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("no struct {name}"));
    let naga::TypeInner::Struct { ref members, .. } = ty.inner else {
        panic!("{name} is not a struct");
    };
    let got = members
        .iter()
        .map(|mem| (mem.name.clone().unwrap_or_default(), mem.offset as usize))
        .collect();
    (got, layouter[handle].size as usize)
}

fn expect(m: &naga::Module, name: &str, want: &[(&str, usize)], size: usize) {
    let (got, got_size) = layout(m, name);
    let want: Vec<(String, usize)> = want.iter().map(|&(n, o)| (n.to_string(), o)).collect();
    assert_eq!(
        got, want,
        "{name}'s members (name, offset) in WGSL against its Rust mirror's (a member added, \
         removed, renamed, reordered or moved on one side)"
    );
    assert_eq!(
        got_size, size,
        "{name}: WGSL size against the Rust mirror's"
    );
}

#[test]
fn the_image_pass_validates_and_has_vertex_and_fragment_stages() {
    let m = module("view.wgsl", &display::shader_source());
    let stages: Vec<naga::ShaderStage> = m.entry_points.iter().map(|e| e.stage).collect();
    assert!(
        stages.contains(&naga::ShaderStage::Vertex)
            && stages.contains(&naga::ShaderStage::Fragment),
        "{stages:?}"
    );
}

#[test]
fn view_has_the_layout_of_view_gpu() {
    let m = module("view.wgsl", &display::shader_source());
    let want = [
        ("origin", offset_of!(ViewGpu, origin)),
        ("size", offset_of!(ViewGpu, size)),
        ("frame", offset_of!(ViewGpu, frame)),
        ("n", offset_of!(ViewGpu, n)),
        ("flags", offset_of!(ViewGpu, flags)),
        ("_pad", offset_of!(ViewGpu, _pad)),
    ];
    expect(&m, "View", &want, size_of::<ViewGpu>());
}

#[test]
fn the_marks_pass_has_the_layout_of_mark_gpu() {
    let m = module("view_marks.wgsl", &marks::shader_source());
    let want = [
        ("rect", offset_of!(MarkGpu, rect)),
        ("colour", offset_of!(MarkGpu, colour)),
        ("ring", offset_of!(MarkGpu, ring)),
    ];
    expect(&m, "Mark", &want, size_of::<MarkGpu>());
    let (members, size) = layout(&m, "Marks");
    let names: Vec<&str> = members.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["screen", "count", "flags", "marks"]);
    assert_eq!(
        size,
        16 + marks::MAX_MARKS * size_of::<MarkGpu>(),
        "Marks: a 16-byte header, then MAX_MARKS marks"
    );
}

#[test]
fn the_preludes_give_the_passes_the_rust_flags() {
    let value = |m: &naga::Module, name: &str| {
        let (_, c) = m
            .constants
            .iter()
            .find(|(_, c)| c.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("const {name} is not in the pass's WGSL"));
        match m.global_expressions[c.init] {
            naga::Expression::Literal(naga::Literal::U32(v)) => v,
            ref e => panic!("const {name}: not a u32 literal: {e:?}"),
        }
    };
    let view = module("view.wgsl", &display::shader_source());
    for (name, want) in [
        ("AGE", display::FLAG_AGE),
        ("PHASE", display::FLAG_PHASE),
        ("SRGB_TARGET", display::FLAG_SRGB_TARGET),
        ("BGRA_BUFFER", display::FLAG_BGRA_BUFFER),
        ("NEVER", rrm_core::render::NEVER),
    ] {
        assert_eq!(value(&view, name), want, "view.wgsl {name}");
    }
    let m = module("view_marks.wgsl", &marks::shader_source());
    assert_eq!(value(&m, "MAX_MARKS") as usize, marks::MAX_MARKS);
    assert_eq!(value(&m, "SRGB_TARGET"), display::FLAG_SRGB_TARGET);
}
