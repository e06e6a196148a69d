//! The view pass's shader checks that need no GPU, as the core's (crates/rrm-core/tests/
//! shaders.rs): view.wgsl with its prelude parses and validates under naga, its `View` has the
//! byte layout of the `#[repr(C)]` mirror `ViewGpu`, and the flags it tests are the Rust ones.

use naga::valid::{Capabilities, ValidationFlags, Validator};
use rrm_view::display::{self, ViewGpu};
use std::mem::{offset_of, size_of};

fn module() -> naga::Module {
    let src = display::shader_source();
    naga::front::wgsl::parse_str(&src)
        .unwrap_or_else(|e| panic!("view.wgsl: WGSL parse error:\n{}", e.emit_to_string(&src)))
}

#[test]
fn the_view_pass_parses_and_validates() {
    let src = display::shader_source();
    let m = module();
    Validator::new(ValidationFlags::all(), Capabilities::default())
        .validate(&m)
        .unwrap_or_else(|e| {
            panic!(
                "view.wgsl: naga validation error:\n{}",
                e.emit_to_string(&src)
            )
        });
    let stages: Vec<naga::ShaderStage> = m.entry_points.iter().map(|e| e.stage).collect();
    assert!(
        stages.contains(&naga::ShaderStage::Vertex)
            && stages.contains(&naga::ShaderStage::Fragment),
        "{stages:?}"
    );
}

#[test]
fn view_has_the_layout_of_view_gpu() {
    // (WGSL member, offset in ViewGpu), in declaration order.
    let want = [
        ("origin", offset_of!(ViewGpu, origin)),
        ("size", offset_of!(ViewGpu, size)),
        ("fovea", offset_of!(ViewGpu, fovea)),
        ("gaze", offset_of!(ViewGpu, gaze)),
        ("frame", offset_of!(ViewGpu, frame)),
        ("n", offset_of!(ViewGpu, n)),
        ("flags", offset_of!(ViewGpu, flags)),
        ("outline", offset_of!(ViewGpu, outline)),
        ("_pad", offset_of!(ViewGpu, _pad)),
    ];
    let m = module();
    let mut layouter = naga::proc::Layouter::default();
    layouter
        .update(m.to_ctx())
        .unwrap_or_else(|e| panic!("naga layout error: {e:?}"));
    let (handle, ty) = m
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some("View"))
        .expect("struct View in view.wgsl");
    let naga::TypeInner::Struct { ref members, span } = ty.inner else {
        panic!("View is not a struct");
    };
    assert_eq!(layouter[handle].size, span);
    assert_eq!(
        span as usize,
        size_of::<ViewGpu>(),
        "View is {span} bytes in WGSL, ViewGpu {}",
        size_of::<ViewGpu>()
    );
    let got: Vec<(&str, usize)> = members
        .iter()
        .map(|mem| (mem.name.as_deref().unwrap_or("?"), mem.offset as usize))
        .collect();
    assert_eq!(
        got, want,
        "View's members (name, offset) in WGSL against ViewGpu's (a member added, removed, \
         renamed, reordered or moved on one side)"
    );
}

#[test]
fn the_prelude_gives_the_view_pass_the_rust_flags() {
    let m = module();
    let value = |name: &str| {
        let (_, c) = m
            .constants
            .iter()
            .find(|(_, c)| c.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("const {name} is not in the view pass's WGSL"));
        match m.global_expressions[c.init] {
            naga::Expression::Literal(naga::Literal::U32(v)) => v,
            ref e => panic!("const {name}: not a u32 literal: {e:?}"),
        }
    };
    for (name, want) in [
        ("FOVEA", display::FLAG_FOVEA),
        ("CURSOR", display::FLAG_CURSOR),
        ("AGE", display::FLAG_AGE),
        ("PHASE", display::FLAG_PHASE),
        ("NEVER", rrm_core::render::NEVER),
    ] {
        assert_eq!(value(name), want, "{name}");
    }
}
