//! Built-in scenes.

use super::{Camera, Light, Material, MeshObject, Plane, Scene, Sphere};
use crate::bvh::BuildParams;
use crate::mesh::Mesh;
use glam::Vec3;
use std::sync::Arc;

/// The Whitted scene's view.
pub const WHITTED_CAMERA: Camera = Camera {
    eye: Vec3::new(0.0, 1.6, 5.5),
    target: Vec3::new(0.0, 0.9, 0.0),
    up: Vec3::Y,
    fov_deg: 45.0,
};

/// The view of a mesh on the floor (scaled to stand 1 unit tall).
pub const MESH_CAMERA: Camera = Camera {
    eye: Vec3::new(0.0, 0.75, 2.6),
    target: Vec3::new(0.0, 0.45, 0.0),
    up: Vec3::Y,
    fov_deg: 40.0,
};

/// The view of a mesh beside the mirror sphere: a little higher, right and back.
pub const MESH_MIRROR_CAMERA: Camera = Camera {
    eye: Vec3::new(0.3, 0.9, 2.9),
    ..MESH_CAMERA
};

/// The classic Whitted scene (the paper's Fig. 11a/b): a red and yellow checkerboard floor, a
/// mirror sphere behind a glass sphere, one point light with hard shadows, and a sky.
pub fn whitted(depth: u32) -> Scene {
    let floor = Material {
        checker: Some((Vec3::new(0.95, 0.85, 0.15), 1.0)),
        ..Material::diffuse(Vec3::new(0.85, 0.12, 0.08))
    };
    let mirror = mirror();
    let glass = Material {
        albedo: Vec3::splat(1.0),
        ambient: 0.0,
        diffuse: 0.0,
        specular: 0.7,
        shininess: 120.0,
        transparency: 0.95,
        ior: 1.5,
        ..Material::diffuse(Vec3::ONE)
    };
    Scene {
        camera: WHITTED_CAMERA,
        spheres: vec![
            Sphere {
                name: "mirror".into(),
                center: Vec3::new(-0.9, 1.1, -0.8),
                radius: 1.0,
                material: 1,
            },
            Sphere {
                name: "glass".into(),
                center: Vec3::new(0.85, 0.8, 1.0),
                radius: 0.75,
                material: 2,
            },
        ],
        planes: vec![Plane {
            name: "floor".into(),
            origin: Vec3::ZERO,
            u: Vec3::Z,
            v: Vec3::X,
            half_extent: (12.0, 12.0),
            material: 0,
        }],
        meshes: vec![],
        materials: vec![floor, mirror, glass],
        light: Light {
            position: Vec3::new(4.0, 7.0, 4.0),
            color: Vec3::splat(1.0),
        },
        sky_top: Vec3::new(0.15, 0.35, 0.8),
        sky_horizon: Vec3::new(0.75, 0.85, 1.0),
        max_depth: depth,
        shadows: true,
        bvh: BuildParams::default(),
        traversal: None,
    }
}

/// A polished mirror: a little diffuse and specular light, 85% reflection.
fn mirror() -> Material {
    Material {
        albedo: Vec3::splat(0.9),
        ambient: 0.02,
        diffuse: 0.08,
        specular: 0.6,
        shininess: 60.0,
        reflectivity: 0.85,
        ..Material::diffuse(Vec3::ONE)
    }
}

fn checker_floor() -> Material {
    Material {
        checker: Some((Vec3::new(0.78, 0.78, 0.74), 0.25)),
        ..Material::diffuse(Vec3::new(0.32, 0.36, 0.42))
    }
}

/// Scales and moves a mesh so that it stands on y = 0, centred on the y axis, `height` tall.
fn stand(mesh: &Mesh, height: f32) -> Mesh {
    let (lo, hi) = mesh.bounds();
    let s = height / (hi.y - lo.y).max(f32::MIN_POSITIVE);
    let c = Vec3::new((lo.x + hi.x) * 0.5, lo.y, (lo.z + hi.z) * 0.5);
    let v = mesh
        .vertices()
        .iter()
        .map(|&p| ((p - c) * s).to_array())
        .collect();
    Mesh::new(v, mesh.faces().to_vec()).expect("scaling keeps a valid mesh valid")
}

/// The paper's Fig. 11c: a mesh (the Stanford bunny) on a textured floor, one light, primary
/// rays and shadows (depth 0). The mesh is scaled to 1 unit tall and centred in view.
pub fn mesh_floor(mesh: &Mesh) -> Scene {
    let body = Material {
        specular: 0.25,
        shininess: 30.0,
        ..Material::diffuse(Vec3::new(0.85, 0.75, 0.62))
    };
    Scene {
        camera: MESH_CAMERA,
        spheres: vec![],
        planes: vec![Plane {
            name: "floor".into(),
            origin: Vec3::ZERO,
            u: Vec3::Z,
            v: Vec3::X,
            half_extent: (8.0, 8.0),
            material: 0,
        }],
        meshes: vec![MeshObject {
            name: "mesh".into(),
            mesh: Arc::new(stand(mesh, 1.0)),
            material: 1,
        }],
        materials: vec![checker_floor(), body],
        light: Light {
            position: Vec3::new(2.5, 4.0, 3.0),
            color: Vec3::splat(1.0),
        },
        sky_top: Vec3::new(0.15, 0.35, 0.8),
        sky_horizon: Vec3::new(0.75, 0.85, 1.0),
        max_depth: 0,
        shadows: true,
        bvh: BuildParams::default(),
        traversal: None,
    }
}

/// A mesh beside a mirror sphere, so secondary rays hit the mesh: depth `depth` (at least 1).
pub fn mesh_mirror(mesh: &Mesh, depth: u32) -> Scene {
    let mut s = mesh_floor(mesh);
    s.meshes[0].mesh = Arc::new({
        let m = &s.meshes[0].mesh;
        let v = m
            .vertices()
            .iter()
            .map(|&p| (p + Vec3::new(0.55, 0.0, 0.2)).to_array())
            .collect();
        Mesh::new(v, m.faces().to_vec()).expect("a moved mesh stays valid")
    });
    s.materials.push(mirror());
    s.spheres.push(Sphere {
        name: "mirror".into(),
        center: Vec3::new(-0.6, 0.55, -0.3),
        radius: 0.55,
        material: 2,
    });
    s.camera = MESH_MIRROR_CAMERA;
    s.max_depth = depth.max(1);
    s
}

/// Ball radius of the physics scene (m, the mesh standing 1 m tall).
pub const RAIN_RADIUS: f32 = 0.04;

/// The paper's physics scene (its Fig. 13): `bodies` balls held above a mesh on the floor, to be
/// dropped by `rrm.physics`. Their positions are random for `seed` (the same on every machine):
/// over the mesh's footprint, 1.2 to 2.4 m up, never overlapping.
pub fn mesh_rain(mesh: &Mesh, bodies: usize, seed: u64) -> crate::Result<Scene> {
    if bodies == 0 || bodies > super::MAX_SPHERES {
        return Err(crate::error::invalid(format!(
            "bodies must be in 1..={}, got {bodies}",
            super::MAX_SPHERES
        )));
    }
    let mut s = mesh_floor(mesh);
    let (lo, hi) = s.meshes[0].mesh.bounds();
    s.materials.push(Material {
        specular: 0.5,
        shininess: 40.0,
        ..Material::diffuse(Vec3::new(0.8, 0.15, 0.12))
    });
    let mut rng = seed ^ 0x005E_ED0F_BA11;
    // splitmix64: a fixed, portable sequence.
    let mut unit = move || {
        rng = rng.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = rng;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
    };
    let r = RAIN_RADIUS;
    while s.spheres.len() < bodies {
        let c = Vec3::new(
            lo.x + (hi.x - lo.x) * unit(),
            1.2 + 1.2 * unit(),
            lo.z + (hi.z - lo.z) * unit(),
        );
        if s.spheres.iter().all(|o| o.center.distance(c) > 2.5 * r) {
            s.spheres.push(Sphere {
                name: format!("ball{}", s.spheres.len()),
                center: c,
                radius: r,
                material: 2,
            });
        }
    }
    Ok(s)
}
