//! The WGSL prelude: every constant that Rust and WGSL share is defined once, in Rust, and each
//! shader starts with its generated `const` declarations. No WGSL file declares one by hand;
//! `tests/suite/cpu/shaders.rs` checks that, and that naga reads back the very values Rust holds.

use crate::bvh::traverse::{
    BIG, EDGE_REL, MIN_DIR, NODE_SLACK, SLAB_SCALE, SPHERE_WIDEN, TMAX_SLACK,
};
use crate::bvh::wide::WIDE_MASK_BITS;
use crate::bvh::{LEAF_COUNT_BITS, MAX_LEAF_SIZE, NO_PRIM, PACKET_RAYS, STACK_SIZE};
use crate::gpu::types::{MAX_LEVELS, SPREAD, WG};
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

impl Const {
    pub const fn u32(name: &'static str, v: u32) -> Const {
        Const {
            name,
            value: Value::U32(v),
        }
    }

    pub const fn f32(name: &'static str, v: f32) -> Const {
        Const {
            name,
            value: Value::F32(v),
        }
    }
}

const fn u(name: &'static str, v: u32) -> Const {
    Const::u32(name, v)
}

const fn f(name: &'static str, v: f32) -> Const {
    Const::f32(name, v)
}

// The traversal stack lives in workgroup memory, one slice per invocation, within the 16 KiB
// every device offers (shaders/common/mesh.wgsl).
const _: () = assert!(WG * STACK_SIZE * 4 <= 16384);
// linear_id splits a dispatch into SPREAD equal slices.
const _: () = assert!(SPREAD.is_power_of_two());

/// The constants every program shares (the renderer's passes and the ray queries); each
/// program adds its own (`render::shaders::CONSTS`).
pub const CORE: &[Const] = &[
    u("WG", WG),
    u("SPREAD", SPREAD),
    u("MAX_SPHERES", MAX_SPHERES as u32),
    u("MAX_PLANES", MAX_PLANES as u32),
    u("MAX_MATERIALS", MAX_MATERIALS as u32),
    u("MAX_LEVELS", MAX_LEVELS as u32),
    u("NO_PRIM", NO_PRIM),
    u("LEAF_COUNT_BITS", LEAF_COUNT_BITS),
    u("LEAF_COUNT_MASK", MAX_LEAF_SIZE),
    u("STACK_SIZE", STACK_SIZE),
    // One stack slice per invocation of a workgroup (shaders/common/mesh.wgsl).
    u("STACK_LANES", WG),
    // A wide walk's stack entry: node << WIDE_MASK_BITS | children still to visit.
    u("WIDE_MASK_BITS", WIDE_MASK_BITS),
    // A packet walk's: node << PACKET_MASK_BITS | the packet's rays in it.
    u("PACKET_RAYS", PACKET_RAYS),
    u("PACKET_MASK_BITS", PACKET_RAYS),
    f("SLAB_SCALE", SLAB_SCALE),
    f("MIN_DIR", MIN_DIR),
    f("BIG", BIG),
    f("EDGE_REL", EDGE_REL),
    f("TMAX_SLACK", TMAX_SLACK),
    f("NODE_SLACK", NODE_SLACK),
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
