//! The WGSL prelude: every constant that Rust and WGSL share is defined once, in Rust, and each
//! shader starts with its generated `const` declarations. No WGSL file declares one by hand;
//! `tests/shaders.rs` checks that, and that naga reads back the very values Rust holds.

use crate::bvh::traverse::{BIG, EDGE_REL, MIN_DIR, SLAB_SCALE, SPHERE_WIDEN, TMAX_SLACK};
use crate::bvh::wide::WIDE_MASK_BITS;
use crate::bvh::{LEAF_COUNT_BITS, MAX_LEAF_SIZE, NO_PRIM, STACK_SIZE};
use crate::gpu::types::{
    FIXED_MAX, FIXED_SCALE, GAP_DEPTH_REL, GAP_SCORE, HOLE_SCORE, MAX_LEVELS, MIN_WEIGHT,
    MOTION_SCORE_CAP, NEVER, REPROJECT_SPAN, RESOLVED, SKY_DEPTH, SPREAD, SURF_NONE, SURF_PLANE,
    SURF_SKY, SURF_SPHERE, SURF_STATIC, WG,
};
use crate::scene::{MAX_MATERIALS, MAX_PLANES, MAX_SPHERES};
use std::fmt::Write;

/// A constant's value, typed as WGSL declares it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    U32(u32),
    F32(f32),
}

/// One shared constant: its name in both languages and its value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Const {
    pub name: &'static str,
    pub value: Value,
}

const fn u(name: &'static str, v: u32) -> Const {
    Const {
        name,
        value: Value::U32(v),
    }
}

const fn f(name: &'static str, v: f32) -> Const {
    Const {
        name,
        value: Value::F32(v),
    }
}

// The traversal stack lives in workgroup memory, one slice per invocation, within the 16 KiB
// every device offers (shaders/common/mesh.wgsl).
const _: () = assert!(WG * STACK_SIZE * 4 <= 16384);
// linear_id splits a dispatch into SPREAD equal slices.
const _: () = assert!(SPREAD.is_power_of_two());

/// The constants of the renderer's and the ray queries' shaders.
pub const CORE: &[Const] = &[
    u("WG", WG),
    u("SPREAD", SPREAD),
    u("MAX_SPHERES", MAX_SPHERES as u32),
    u("MAX_PLANES", MAX_PLANES as u32),
    u("MAX_MATERIALS", MAX_MATERIALS as u32),
    u("MAX_LEVELS", MAX_LEVELS as u32),
    f("FIXED_SCALE", FIXED_SCALE),
    f("FIXED_MAX", FIXED_MAX),
    u("RESOLVED", RESOLVED),
    f("MIN_WEIGHT", MIN_WEIGHT),
    u("NEVER", NEVER),
    u("SURF_NONE", SURF_NONE),
    u("SURF_SKY", SURF_SKY),
    u("SURF_STATIC", SURF_STATIC),
    u("SURF_SPHERE", SURF_SPHERE),
    u("SURF_PLANE", SURF_PLANE),
    f("SKY_DEPTH", SKY_DEPTH),
    u("REPROJECT_SPAN", REPROJECT_SPAN),
    f("GAP_DEPTH_REL", GAP_DEPTH_REL),
    u("MOTION_SCORE_CAP", MOTION_SCORE_CAP),
    u("GAP_SCORE", GAP_SCORE),
    u("HOLE_SCORE", HOLE_SCORE),
    u("NO_PRIM", NO_PRIM),
    u("LEAF_COUNT_BITS", LEAF_COUNT_BITS),
    u("LEAF_COUNT_MASK", MAX_LEAF_SIZE),
    u("STACK_SIZE", STACK_SIZE),
    // One stack slice per invocation of a workgroup (shaders/common/mesh.wgsl).
    u("STACK_LANES", WG),
    // A wide walk's stack entry: node << WIDE_MASK_BITS | children still to visit.
    u("WIDE_MASK_BITS", WIDE_MASK_BITS),
    f("SLAB_SCALE", SLAB_SCALE),
    f("MIN_DIR", MIN_DIR),
    f("BIG", BIG),
    f("EDGE_REL", EDGE_REL),
    f("TMAX_SLACK", TMAX_SLACK),
    f("SPHERE_WIDEN", SPHERE_WIDEN),
];

/// `const NAME: type = value;` for each constant. An f32 is written as the shortest decimal
/// that reads back as the same f32 (Rust's `{:?}`), so the shader holds the exact value.
pub fn wgsl(consts: &[Const]) -> String {
    let mut out = String::from("// Generated from Rust (crates/rrm-core/src/gpu/prelude.rs).\n");
    for c in consts {
        let _ = match c.value {
            Value::U32(v) => writeln!(out, "const {}: u32 = {v}u;", c.name),
            Value::F32(v) => writeln!(out, "const {}: f32 = {v:?};", c.name),
        };
    }
    out
}
