//! Shader checks that need no GPU: every assembled pass parses and validates under naga, and the
//! WGSL structs in shaders/common/types.wgsl have the byte layout of their `#[repr(C)]` Rust
//! mirrors in `rrm_core::gpu::types`. "A program" is one of the renderer's passes
//! (`rrm_core::render::Pass`) or the ray queries' trace program.

use std::mem::{offset_of, size_of};

use naga::valid::{Capabilities, ValidationFlags, Validator};
use rrm_core::gpu::prelude::Const;
use rrm_core::gpu::types::{
    ControlGpu, DispatchArgsGpu, FrameGpu, MaterialGpu, NodeGpu, PassInfoGpu, PlaneGpu, QueryGpu,
    QueryHitGpu, QueryRayGpu, RayGpu, SceneGpu, SphereGpu, TriGpu, WG,
};
use rrm_core::query::trace_source;
use rrm_core::render::{shaders, Pass};

/// What wgpu hands naga for the device `rrm_core::gpu::Gpu` opens on plain Vulkan: TIMESTAMP_QUERY
/// maps to no naga capability, and the downlevel flags of a compliant device give
/// MULTISAMPLED_SHADING | CUBE_ARRAY_TEXTURES, which is exactly `Capabilities::default()`. (Vulkan
/// may add SHADER_FLOAT16_IN_FLOAT32; the shaders need none of it, so leaving it out only makes
/// the check stricter.) The optional features add theirs, and only the passes that need them
/// get them here.
fn device_capabilities() -> Capabilities {
    Capabilities::default()
}

/// What SHADER_INT64 | SHADER_INT64_ATOMIC_MIN_MAX (`Gpu::int64_atomics`) give naga.
const INT64_ATOMICS: Capabilities =
    Capabilities::SHADER_INT64.union(Capabilities::SHADER_INT64_ATOMIC_MIN_MAX);

/// One program: its name, its source with and without ray queries, and whether it needs 64-bit
/// atomics.
struct Program {
    name: &'static str,
    source: Box<dyn Fn(bool) -> String>,
    int64_atomics: bool,
    /// The constants its prelude holds besides `gpu::prelude::CORE`.
    consts: Vec<Const>,
}

fn programs() -> Vec<Program> {
    let mut v: Vec<Program> = Pass::ALL
        .iter()
        .map(|&pass| Program {
            name: pass.name(),
            source: Box::new(move |hw| shaders::source(pass, hw, false)),
            int64_atomics: pass.needs_int64_atomics(),
            consts: shaders::constants(),
        })
        .collect();
    v.push(Program {
        name: "trace",
        source: Box::new(|hw| trace_source(hw, false)),
        int64_atomics: false,
        consts: Vec::new(),
    });
    v
}

/// Every constant a prelude defines, in any program.
fn all_constants() -> Vec<Const> {
    let core = rrm_core::gpu::prelude::CORE.iter().copied();
    core.chain(shaders::constants()).collect()
}

fn parse(what: &str, src: &str) -> naga::Module {
    naga::front::wgsl::parse_str(src)
        .unwrap_or_else(|e| panic!("{what}: WGSL parse error:\n{}", e.emit_to_string(src)))
}

#[test]
fn every_pass_parses_and_validates() {
    // Each pass with the WGSL traversal, and with ray queries (validated with the capability
    // the device has when it offers EXPERIMENTAL_RAY_QUERY).
    for (p, hardware) in programs().iter().flat_map(|p| [(p, false), (p, true)]) {
        let name = format!("{}{}", p.name, if hardware { " (ray queries)" } else { "" });
        let name = name.as_str();
        let src = (p.source)(hardware);
        let module = parse(name, &src);
        let mut caps = device_capabilities();
        if hardware {
            caps |= Capabilities::RAY_QUERY;
        }
        if p.int64_atomics {
            caps |= INT64_ATOMICS;
        }
        // `validate` (not `validate_resolved`): the overrides are left for pipeline creation to fill.
        Validator::new(ValidationFlags::all(), caps)
            .validate(&module)
            .unwrap_or_else(|e| {
                panic!("{name}: naga validation error:\n{}", e.emit_to_string(&src))
            });

        let entry_points: Vec<&str> = module
            .entry_points
            .iter()
            .map(|ep| ep.name.as_str())
            .collect();
        let ep = module
            .entry_points
            .iter()
            .find(|ep| ep.name == "main")
            .unwrap_or_else(|| {
                panic!("{name}: no entry point named \"main\" (found {entry_points:?})")
            });
        assert_eq!(
            ep.stage,
            naga::ShaderStage::Compute,
            "{name}: entry point \"main\" is not a compute shader"
        );
        // `@workgroup_size(WG)` names a `const`, which the WGSL frontend evaluates while parsing:
        // the size is in `workgroup_size` and no override expression is left behind.
        assert!(
            ep.workgroup_size_overrides.is_none(),
            "{name}: workgroup size depends on an override; it must be the const WG"
        );
        assert_eq!(
            ep.workgroup_size,
            [WG, 1, 1],
            "{name}: workgroup size differs from rrm_core::gpu::types::WG"
        );
    }
}

/// `src` validated with `caps`, its overrides set to `consts`, written as SPIR-V as wgpu does
/// at pipeline creation (naga's SPIR-V writer has panicked on WGSL that validates).
fn to_spirv(name: &str, src: &str, caps: Capabilities, consts: &[(&str, f64)]) {
    let module = parse(name, src);
    let mut v = Validator::new(ValidationFlags::all(), caps);
    v.subgroup_stages(naga::valid::ShaderStages::COMPUTE)
        .subgroup_operations(naga::valid::SubgroupOperationSet::all());
    let info = v
        .validate(&module)
        .unwrap_or_else(|e| panic!("{name}: naga validation error:\n{}", e.emit_to_string(src)));
    let mut pc = naga::back::PipelineConstants::default();
    for &(k, x) in consts {
        pc.insert(k.to_string(), x);
    }
    let (m, i) = naga::back::pipeline_constants::process_overrides(
        &module,
        &info,
        Some((naga::ShaderStage::Compute, "main")),
        &pc,
    )
    .unwrap_or_else(|e| panic!("{name}: overrides: {e}"));
    naga::back::spv::write_vec(&m, &i, &naga::back::spv::Options::default(), None)
        .unwrap_or_else(|e| panic!("{name}: SPIR-V: {e}"));
}

#[test]
fn every_traversal_compiles_to_spirv_in_every_tracing_program() {
    // The renderer's tracing passes and the ray queries, specialised to each WGSL traversal
    // and bounds: the packet walks take other code paths (the subgroups' needs SUBGROUP).
    use rrm_core::bvh::{Bounds, MeshFeatures, Traversal};
    use rrm_core::gpu::mesh::MeshChunks;
    use rrm_core::gpu::pipelines::mesh_constants;
    let walks = [
        Traversal::Stack,
        Traversal::Stackless,
        Traversal::Wide,
        Traversal::Packet,
        Traversal::Interval,
        Traversal::Subgroup,
    ];
    for t in walks {
        for bounds in [Bounds::Aabb, Bounds::Sphere] {
            let consts = mesh_constants(
                Some(MeshFeatures {
                    traversal: t,
                    bounds,
                }),
                MeshChunks::default(),
            );
            let subgroup = t == Traversal::Subgroup;
            let caps = match subgroup {
                true => device_capabilities() | Capabilities::SUBGROUP,
                false => device_capabilities(),
            };
            let name = format!("trace {t:?}/{bounds:?}");
            to_spirv(&name, &trace_source(false, subgroup), caps, &consts);
            // With the packet walk, the primary pass also traces its shadow rays in packets.
            let mut with_shadows = consts.clone();
            with_shadows.push(("MESH_SHADOW_PACKET", f64::from(t.in_packets())));
            for pass in [Pass::Primary, Pass::Secondary] {
                let name = format!("{} {t:?}/{bounds:?}", pass.name());
                to_spirv(
                    &name,
                    &shaders::source(pass, false, subgroup),
                    caps,
                    &with_shadows,
                );
            }
        }
    }
}

#[test]
fn only_the_one_pass_scatter_needs_64_bit_atomics() {
    // The device asks for them only where the adapter has them, and the renderer falls back to
    // the two-pass scatter without: a pass that needed them and said not would fail to build on
    // such a device, and one that said so needlessly would lose the fallback.
    for p in programs() {
        let src = (p.source)(false);
        let ok = Validator::new(ValidationFlags::all(), device_capabilities())
            .validate(&parse(p.name, &src))
            .is_ok();
        assert_eq!(
            ok, !p.int64_atomics,
            "{}: validates without 64-bit atomics: {ok}",
            p.name
        );
    }
}

/// One WGSL struct and where each of its members lives in the Rust mirror: (WGSL member name,
/// byte offset in the Rust struct), in WGSL declaration order.
struct Mirror {
    wgsl: &'static str,
    rust: &'static str,
    rust_size: usize,
    members: Vec<(&'static str, usize)>,
}

fn mirrors() -> Vec<Mirror> {
    const F32: usize = size_of::<f32>();
    const U32: usize = size_of::<u32>();
    vec![
        Mirror {
            wgsl: "Frame",
            rust: "FrameGpu",
            rust_size: size_of::<FrameGpu>(),
            members: vec![
                ("eye", offset_of!(FrameGpu, eye)),
                ("corner", offset_of!(FrameGpu, corner)),
                ("du", offset_of!(FrameGpu, du)),
                ("dv", offset_of!(FrameGpu, dv)),
                ("size", offset_of!(FrameGpu, size)),
                ("block", offset_of!(FrameGpu, block)),
                ("blocks", offset_of!(FrameGpu, blocks)),
                ("group", offset_of!(FrameGpu, group)),
                ("groups", offset_of!(FrameGpu, groups)),
                ("cell", offset_of!(FrameGpu, cell)),
                ("fovea_origin", offset_of!(FrameGpu, fovea_origin)),
                ("fovea_size", offset_of!(FrameGpu, fovea_size)),
                ("frame", offset_of!(FrameGpu, frame)),
                ("queue_capacity", offset_of!(FrameGpu, queue_capacity)),
                ("mode", offset_of!(FrameGpu, mode)),
                ("upsample", offset_of!(FrameGpu, upsample)),
                ("reproject", offset_of!(FrameGpu, reproject)),
                ("hole_base", offset_of!(FrameGpu, hole_base)),
                ("listed", offset_of!(FrameGpu, listed)),
                ("units", offset_of!(FrameGpu, units)),
                ("cells", offset_of!(FrameGpu, cells)),
                ("scored", offset_of!(FrameGpu, scored)),
                ("_pad", offset_of!(FrameGpu, _pad)),
            ],
        },
        Mirror {
            wgsl: "Sphere",
            rust: "SphereGpu",
            rust_size: size_of::<SphereGpu>(),
            members: vec![
                ("center_radius", offset_of!(SphereGpu, center_radius)),
                ("material", offset_of!(SphereGpu, material)),
            ],
        },
        Mirror {
            wgsl: "Plane",
            rust: "PlaneGpu",
            rust_size: size_of::<PlaneGpu>(),
            members: vec![
                ("origin", offset_of!(PlaneGpu, origin)),
                ("normal", offset_of!(PlaneGpu, normal)),
                ("u", offset_of!(PlaneGpu, u)),
                ("v", offset_of!(PlaneGpu, v)),
                ("material", offset_of!(PlaneGpu, material)),
            ],
        },
        Mirror {
            wgsl: "Material",
            rust: "MaterialGpu",
            rust_size: size_of::<MaterialGpu>(),
            members: vec![
                ("albedo", offset_of!(MaterialGpu, albedo)),
                ("albedo2", offset_of!(MaterialGpu, albedo2)),
                ("coef", offset_of!(MaterialGpu, coef)),
                ("optics", offset_of!(MaterialGpu, optics)),
            ],
        },
        Mirror {
            wgsl: "Scene",
            rust: "SceneGpu",
            rust_size: size_of::<SceneGpu>(),
            members: vec![
                ("light_pos", offset_of!(SceneGpu, light_pos)),
                ("light_color", offset_of!(SceneGpu, light_color)),
                ("sky_top", offset_of!(SceneGpu, sky_top)),
                ("sky_horizon", offset_of!(SceneGpu, sky_horizon)),
                ("spheres", offset_of!(SceneGpu, spheres)),
                ("planes", offset_of!(SceneGpu, planes)),
                ("materials", offset_of!(SceneGpu, materials)),
            ],
        },
        Mirror {
            wgsl: "Ray",
            rust: "RayGpu",
            rust_size: size_of::<RayGpu>(),
            members: vec![
                ("ox", offset_of!(RayGpu, o)),
                ("oy", offset_of!(RayGpu, o) + F32),
                ("oz", offset_of!(RayGpu, o) + 2 * F32),
                ("dx", offset_of!(RayGpu, d)),
                ("dy", offset_of!(RayGpu, d) + F32),
                ("dz", offset_of!(RayGpu, d) + 2 * F32),
                ("wr", offset_of!(RayGpu, w)),
                ("wg", offset_of!(RayGpu, w) + F32),
                ("wb", offset_of!(RayGpu, w) + 2 * F32),
                ("pixel", offset_of!(RayGpu, pixel)),
            ],
        },
        Mirror {
            wgsl: "Control",
            rust: "ControlGpu",
            rust_size: size_of::<ControlGpu>(),
            members: vec![
                ("count", offset_of!(ControlGpu, count)),
                ("dropped", offset_of!(ControlGpu, dropped)),
                ("holes", offset_of!(ControlGpu, holes)),
                ("filled", offset_of!(ControlGpu, filled)),
                ("_pad0", offset_of!(ControlGpu, _pad)),
            ],
        },
        Mirror {
            wgsl: "DispatchArgs",
            rust: "DispatchArgsGpu",
            rust_size: size_of::<DispatchArgsGpu>(),
            members: vec![("args", offset_of!(DispatchArgsGpu, args))],
        },
        Mirror {
            wgsl: "BvhNode",
            rust: "NodeGpu",
            rust_size: size_of::<NodeGpu>(),
            members: vec![
                ("lo", offset_of!(NodeGpu, lo)),
                ("escape", offset_of!(NodeGpu, escape)),
                ("hi", offset_of!(NodeGpu, hi)),
                ("packed", offset_of!(NodeGpu, packed)),
            ],
        },
        Mirror {
            wgsl: "Tri",
            rust: "TriGpu",
            rust_size: size_of::<TriGpu>(),
            members: vec![
                ("v0", offset_of!(TriGpu, v0)),
                ("prim", offset_of!(TriGpu, prim)),
                ("v1", offset_of!(TriGpu, v1)),
                ("material", offset_of!(TriGpu, material)),
                ("v2", offset_of!(TriGpu, v2)),
                ("_pad", offset_of!(TriGpu, _pad)),
            ],
        },
        Mirror {
            wgsl: "QueryRay",
            rust: "QueryRayGpu",
            rust_size: size_of::<QueryRayGpu>(),
            members: vec![
                ("o", offset_of!(QueryRayGpu, o)),
                ("tmax", offset_of!(QueryRayGpu, tmax)),
                ("d", offset_of!(QueryRayGpu, d)),
                ("_pad", offset_of!(QueryRayGpu, _pad)),
            ],
        },
        Mirror {
            wgsl: "QueryHit",
            rust: "QueryHitGpu",
            rust_size: size_of::<QueryHitGpu>(),
            members: vec![
                ("t", offset_of!(QueryHitGpu, t)),
                ("prim", offset_of!(QueryHitGpu, prim)),
                ("u", offset_of!(QueryHitGpu, u)),
                ("v", offset_of!(QueryHitGpu, v)),
            ],
        },
        Mirror {
            wgsl: "Query",
            rust: "QueryGpu",
            rust_size: size_of::<QueryGpu>(),
            members: vec![
                ("count", offset_of!(QueryGpu, count)),
                ("_pad0", offset_of!(QueryGpu, _pad)),
                ("_pad1", offset_of!(QueryGpu, _pad) + U32),
                ("_pad2", offset_of!(QueryGpu, _pad) + 2 * U32),
            ],
        },
        Mirror {
            wgsl: "PassInfo",
            rust: "PassInfoGpu",
            rust_size: size_of::<PassInfoGpu>(),
            members: vec![
                ("level", offset_of!(PassInfoGpu, level)),
                ("_pad0", offset_of!(PassInfoGpu, _pad)),
                ("_pad1", offset_of!(PassInfoGpu, _pad) + U32),
                ("_pad2", offset_of!(PassInfoGpu, _pad) + 2 * U32),
            ],
        },
    ]
}

#[test]
fn gpu_struct_layouts_match_rust_mirrors() {
    // The renderer's declarations (its primary pass holds every struct of types.wgsl), and the
    // ray-query program (mesh.wgsl + trace.wgsl).
    let modules: Vec<(naga::Module, naga::proc::Layouter)> = [
        shaders::source(Pass::Primary, false, false),
        trace_source(false, false),
    ]
    .iter()
    .map(|src| {
        let module = parse("common", src);
        let mut layouter = naga::proc::Layouter::default();
        layouter
            .update(module.to_ctx())
            .unwrap_or_else(|e| panic!("naga layout error: {e:?}"));
        (module, layouter)
    })
    .collect();

    for m in mirrors() {
        let (module, layouter) = modules
            .iter()
            .find(|(module, _)| {
                module
                    .types
                    .iter()
                    .any(|(_, ty)| ty.name.as_deref() == Some(m.wgsl))
            })
            .unwrap_or_else(|| panic!("struct {}: not declared in the WGSL", m.wgsl));
        let (handle, ty) = module
            .types
            .iter()
            .find(|(_, ty)| ty.name.as_deref() == Some(m.wgsl))
            .expect("found above");
        let naga::TypeInner::Struct { ref members, span } = ty.inner else {
            panic!("{}: not a WGSL struct", m.wgsl);
        };

        let size = layouter[handle].size;
        assert_eq!(
            size, span,
            "struct {}: naga's layout and struct span disagree",
            m.wgsl
        );
        assert_eq!(
            size as usize, m.rust_size,
            "struct {}: WGSL size {size} bytes, Rust {} is {} bytes",
            m.wgsl, m.rust, m.rust_size
        );

        let wgsl_names: Vec<&str> = members
            .iter()
            .map(|mem| mem.name.as_deref().unwrap_or("<unnamed>"))
            .collect();
        let table_names: Vec<&str> = m.members.iter().map(|&(name, _)| name).collect();
        assert_eq!(
            wgsl_names, table_names,
            "struct {}: the WGSL members differ from the ones this test maps onto {} \
             (a member was added, removed, renamed or reordered on one side)",
            m.wgsl, m.rust
        );

        for (mem, &(name, rust_offset)) in members.iter().zip(&m.members) {
            assert_eq!(
                mem.offset as usize, rust_offset,
                "struct {}, member {name}: WGSL offset {}, Rust {} offset {rust_offset}",
                m.wgsl, mem.offset, m.rust
            );
        }
    }
}

#[test]
fn wide_nodes_lie_in_the_slot_fields_wide_node_reads() {
    // mesh_wide.wgsl's wide_node(k) reads node slots 2k + 2 (a) and 2k + 3 (b) as BvhNode:
    // origin = a.lo, meta = a.escape, qlo = a.hi, child 0 = a.packed, qhi = b.lo,
    // child 1 = b.escape, children 2 and 3 = b.hi.xy. WideNodeGpu must put them there.
    use rrm_core::bvh::WideNodeGpu as W;
    let n = size_of::<NodeGpu>();
    for (field, got, want) in [
        ("origin", offset_of!(W, origin), offset_of!(NodeGpu, lo)),
        ("meta", offset_of!(W, meta), offset_of!(NodeGpu, escape)),
        ("qlo", offset_of!(W, qlo), offset_of!(NodeGpu, hi)),
        ("child0", offset_of!(W, child0), offset_of!(NodeGpu, packed)),
        ("qhi", offset_of!(W, qhi), n + offset_of!(NodeGpu, lo)),
        (
            "child1",
            offset_of!(W, child1),
            n + offset_of!(NodeGpu, escape),
        ),
        (
            "child23",
            offset_of!(W, child23),
            n + offset_of!(NodeGpu, hi),
        ),
    ] {
        assert_eq!(got, want, "WideNodeGpu::{field}");
    }
    assert_eq!(size_of::<W>(), 2 * n);
}

#[test]
fn mesh_wgsl_declares_every_chunk_binding_the_host_binds() {
    // gpu/mesh.rs binds MAX_MESH_CHUNKS chunks of nodes and of triangles, interleaved, in group
    // 3; mesh.wgsl must declare exactly those, of the node and triangle types.
    use rrm_core::gpu::mesh::MAX_MESH_CHUNKS;
    let module = parse("trace", &trace_source(false, false));
    let mut found: Vec<(u32, String)> = module
        .global_variables
        .iter()
        .filter_map(|(_, g)| {
            let b = g.binding.as_ref().filter(|b| b.group == 3)?;
            let elem = match &module.types[g.ty].inner {
                naga::TypeInner::Array { base, .. } => module.types[*base].name.clone(),
                _ => None,
            };
            Some((b.binding, elem.unwrap_or_default()))
        })
        .collect();
    found.sort();
    let want: Vec<(u32, String)> = (0..2 * MAX_MESH_CHUNKS as u32)
        .map(|b| (b, if b % 2 == 0 { "BvhNode" } else { "Tri" }.to_string()))
        .collect();
    assert_eq!(found, want);
}

/// Every WGSL file of the crate, read from disk as a hand would edit it.
fn wgsl_files() -> Vec<(String, String)> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shaders");
    let mut out = Vec::new();
    for dir in [root.clone(), root.join("common")] {
        for e in std::fs::read_dir(&dir).expect("shaders/") {
            let p = e.expect("entry").path();
            if p.extension().is_some_and(|x| x == "wgsl") {
                let text = std::fs::read_to_string(&p).expect("readable");
                out.push((p.display().to_string(), text));
            }
        }
    }
    assert!(out.len() >= 10, "found only {} WGSL files", out.len());
    out
}

#[test]
fn no_wgsl_file_declares_a_constant_the_prelude_defines() {
    for (path, text) in wgsl_files() {
        for c in all_constants() {
            for decl in ["const", "override"] {
                let pattern = format!("{decl} {}:", c.name);
                assert!(
                    !text.contains(&pattern),
                    "{path} declares `{pattern}` by hand; it comes from the Rust prelude"
                );
            }
        }
    }
}

/// The value naga evaluated for a module-scope constant.
fn naga_const(module: &naga::Module, name: &str) -> naga::Literal {
    let (_, c) = module
        .constants
        .iter()
        .find(|(_, c)| c.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("const {name} is not in the assembled WGSL"));
    match module.global_expressions[c.init] {
        naga::Expression::Literal(l) => l,
        ref e => panic!("const {name}: not a literal after evaluation: {e:?}"),
    }
}

#[test]
fn the_prelude_gives_every_pass_the_exact_rust_values() {
    use rrm_core::gpu::prelude::{Value, CORE};
    for p in programs() {
        let module = parse(p.name, &(p.source)(false));
        for c in CORE.iter().chain(&p.consts) {
            let got = naga_const(&module, c.name);
            match (c.value, got) {
                (Value::U32(want), naga::Literal::U32(v)) => {
                    assert_eq!(v, want, "{}: {} in WGSL", c.name, p.name)
                }
                // Bit for bit: the decimal written must read back as the same f32.
                (Value::F32(want), naga::Literal::F32(v)) => assert_eq!(
                    v.to_bits(),
                    want.to_bits(),
                    "{}: {v:e} in WGSL, {want:e} in Rust",
                    c.name
                ),
                (want, got) => panic!("{}: Rust {want:?}, WGSL {got:?}", c.name),
            }
        }
    }
}
