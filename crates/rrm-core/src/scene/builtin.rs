//! Built-in scenes.

use super::{Camera, Light, Material, Plane, Scene, Sphere};
use glam::Vec3;

/// The classic Whitted scene (the paper's Fig. 11a/b): a red and yellow checkerboard floor, a
/// mirror sphere behind a glass sphere, one point light with hard shadows, and a sky.
pub fn whitted(depth: u32) -> Scene {
    let floor = Material {
        checker: Some((Vec3::new(0.95, 0.85, 0.15), 1.0)),
        ..Material::diffuse(Vec3::new(0.85, 0.12, 0.08))
    };
    let mirror = Material {
        albedo: Vec3::splat(0.9),
        ambient: 0.02,
        diffuse: 0.08,
        specular: 0.6,
        shininess: 60.0,
        reflectivity: 0.85,
        ..Material::diffuse(Vec3::ONE)
    };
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
        camera: Camera {
            eye: Vec3::new(0.0, 1.6, 5.5),
            target: Vec3::new(0.0, 0.9, 0.0),
            up: Vec3::Y,
            fov_deg: 45.0,
        },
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
        materials: vec![floor, mirror, glass],
        light: Light {
            position: Vec3::new(4.0, 7.0, 4.0),
            color: Vec3::splat(1.0),
        },
        sky_top: Vec3::new(0.15, 0.35, 0.8),
        sky_horizon: Vec3::new(0.75, 0.85, 1.0),
        max_depth: depth,
        shadows: true,
    }
}
