//! The scene model: camera, spheres, finite planes, triangle meshes, materials, one point light
//! and a sky.

mod builtin;
pub mod registry;
mod serial;

pub use builtin::{
    mesh_floor, mesh_mirror, mesh_rain, whitted, MESH_CAMERA, MESH_MIRROR_CAMERA, RAIN_RADIUS,
    WHITTED_CAMERA,
};
pub use serial::EXTENSION as FILE_EXTENSION;

use crate::bvh::{BuildParams, MeshFeatures, Traversal};
use crate::error::{check_finite, invalid, Result};
use crate::mesh::Mesh;
use glam::Vec3;
use std::sync::Arc;

/// Pinhole camera; `fov_deg` is the vertical field of view.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    pub eye: Vec3,
    pub target: Vec3,
    pub up: Vec3,
    pub fov_deg: f32,
}

/// The camera's image plane for a `width` x `height` image: the direction from the eye to the
/// top-left corner and the steps per pixel right (`du`) and down (`dv`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImagePlane {
    pub corner: Vec3,
    pub du: Vec3,
    pub dv: Vec3,
}

impl Camera {
    pub fn validate(&self) -> Result<()> {
        check_finite("camera eye", &self.eye.to_array())?;
        check_finite("camera target", &self.target.to_array())?;
        check_finite("camera up", &self.up.to_array())?;
        if !(self.fov_deg > 0.0 && self.fov_deg < 180.0) {
            return Err(invalid(format!(
                "fov_deg must be in (0, 180), got {}",
                self.fov_deg
            )));
        }
        let w = self.target - self.eye;
        if w.length() <= 1e-6 * (1.0 + self.eye.length()) {
            return Err(invalid("camera eye and target must differ"));
        }
        if w.normalize().cross(self.up).length() < 1e-6 {
            return Err(invalid(
                "camera up must not be parallel to the view direction",
            ));
        }
        Ok(())
    }

    /// Where `p` appears in a `width` x `height` image (pixels, top-left origin, the inverse of
    /// `image_plane`); None behind the eye.
    pub fn project(&self, p: Vec3, width: u32, height: u32) -> Option<(f32, f32)> {
        self.projector(width, height).project(p)
    }

    /// `project` with what depends only on the camera and the image computed once.
    pub fn projector(&self, width: u32, height: u32) -> Projector {
        let plane = self.image_plane(width, height);
        Projector {
            eye: self.eye,
            forward: (self.target - self.eye).normalize(),
            corner: plane.corner,
            // du and dv are orthogonal to the view direction: a dot product scaled by these.
            du: plane.du / plane.du.length_squared(),
            dv: plane.dv / plane.dv.length_squared(),
        }
    }

    pub fn image_plane(&self, width: u32, height: u32) -> ImagePlane {
        let w = (self.target - self.eye).normalize();
        let u = w.cross(self.up).normalize();
        let v = u.cross(w);
        let half_h = (self.fov_deg.to_radians() * 0.5).tan();
        let half_w = half_h * width as f32 / height as f32;
        ImagePlane {
            corner: w - u * half_w + v * half_h,
            du: u * (2.0 * half_w / width as f32),
            dv: -v * (2.0 * half_h / height as f32),
        }
    }
}

/// A camera's projection onto one image size (`Camera::projector`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projector {
    eye: Vec3,
    forward: Vec3,
    corner: Vec3,
    du: Vec3,
    dv: Vec3,
}

impl Projector {
    /// As `Camera::project`.
    pub fn project(&self, p: Vec3) -> Option<(f32, f32)> {
        let d = p - self.eye;
        let z = d.dot(self.forward);
        if z <= 0.0 {
            return None;
        }
        // On the plane one unit ahead, corner + du x + dv y.
        let q = d / z - self.corner;
        Some((q.dot(self.du), q.dot(self.dv)))
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    pub albedo: Vec3,
    /// Second colour and square size of a checkerboard in world x/z; `None` for a plain colour.
    pub checker: Option<(Vec3, f32)>,
    pub ambient: f32,
    pub diffuse: f32,
    pub specular: f32,
    pub shininess: f32,
    /// Weight of the mirror reflection.
    pub reflectivity: f32,
    /// Weight of the light that passes the surface, split by Schlick's Fresnel term.
    pub transparency: f32,
    pub ior: f32,
}

impl Material {
    pub fn diffuse(albedo: Vec3) -> Self {
        Material {
            albedo,
            checker: None,
            ambient: 0.1,
            diffuse: 0.9,
            specular: 0.0,
            shininess: 1.0,
            reflectivity: 0.0,
            transparency: 0.0,
            ior: 1.0,
        }
    }

    fn validate(&self, i: usize) -> Result<()> {
        let mut v = vec![
            self.ambient,
            self.diffuse,
            self.specular,
            self.shininess,
            self.reflectivity,
            self.transparency,
            self.ior,
        ];
        v.extend(self.albedo.to_array());
        if let Some((c, s)) = self.checker {
            v.extend(c.to_array());
            v.push(s);
            if s <= 0.0 {
                return Err(invalid(format!("material {i}: checker size must be > 0")));
            }
        }
        check_finite(&format!("material {i}"), &v)?;
        if self.transparency > 0.0 && self.ior <= 0.0 {
            return Err(invalid(format!("material {i}: ior must be > 0")));
        }
        if self.reflectivity + self.transparency > 1.0 + 1e-6 {
            return Err(invalid(format!(
                "material {i}: reflectivity + transparency must be <= 1"
            )));
        }
        Ok(())
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Sphere {
    pub name: String,
    pub center: Vec3,
    pub radius: f32,
    pub material: usize,
}

/// A finite rectangle: `origin + a*u + b*v` with `|a| <= half_extent.0`, `|b| <= half_extent.1`.
#[derive(Debug, Clone, PartialEq)]
pub struct Plane {
    pub name: String,
    pub origin: Vec3,
    pub u: Vec3,
    pub v: Vec3,
    pub half_extent: (f32, f32),
    pub material: usize,
}

impl Plane {
    pub fn normal(&self) -> Vec3 {
        self.u.cross(self.v).normalize()
    }
}

/// A static triangle mesh in world coordinates with one material.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshObject {
    pub name: String,
    pub mesh: Arc<Mesh>,
    pub material: usize,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Light {
    pub position: Vec3,
    pub color: Vec3,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    pub camera: Camera,
    pub spheres: Vec<Sphere>,
    pub planes: Vec<Plane>,
    /// Meshes share one BVH over all their triangles.
    pub meshes: Vec<MeshObject>,
    pub materials: Vec<Material>,
    pub light: Light,
    pub sky_top: Vec3,
    pub sky_horizon: Vec3,
    /// Secondary ray levels traced after the primary pass; 0 is primary rays and shadows only.
    pub max_depth: u32,
    pub shadows: bool,
    /// How the meshes' BVH is built.
    pub bvh: BuildParams,
    /// How the GPU walks it; None picks the faster for the device kind.
    pub traversal: Option<Traversal>,
}

/// What a scene needs from the pipeline; each pipeline is compiled for exactly this.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Features {
    pub max_depth: u32,
    pub num_spheres: u32,
    pub num_planes: u32,
    pub has_reflection: bool,
    pub has_refraction: bool,
    pub shadows: bool,
    /// How the meshes are traced; None without meshes.
    pub mesh: Option<MeshFeatures>,
    /// Every mesh's material lets the same fraction of light through, so a shadow ray's answer
    /// does not depend on which triangle it finds first (shadow rays take any hit).
    pub mesh_one_transparency: bool,
}

impl Features {
    /// Meshes traced through the device's acceleration structure (ray queries).
    pub fn mesh_hardware(&self) -> bool {
        self.mesh
            .is_some_and(|m| m.traversal == Traversal::Hardware)
    }
    /// Meshes traced by the subgroups' packet walk where rays are coherent (the primary pass).
    pub fn mesh_subgroup(&self) -> bool {
        self.mesh
            .is_some_and(|m| m.traversal == Traversal::Subgroup)
    }
    /// The primary pass traces its pixels' shadow rays in packets too: with the packet walk, and
    /// where the packet's order of finding hits cannot change the answer.
    pub fn shadow_packets(&self) -> bool {
        self.shadows
            && self.mesh_one_transparency
            && self.mesh.is_some_and(|m| m.traversal.in_packets())
    }
}

/// Enough for the paper's physics scene (50 bodies); mirrored in shaders/common/types.wgsl.
pub const MAX_SPHERES: usize = 64;
pub const MAX_PLANES: usize = 4;
pub const MAX_MATERIALS: usize = 16;
/// Secondary levels the control buffer has counters for (level 0 is the primary pass).
pub const MAX_DEPTH: u32 = 15;

/// What an object move touches: a sphere's centre or radius, or a plane's origin.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ObjectUpdate {
    pub center: Option<Vec3>,
    pub radius: Option<f32>,
}

impl Scene {
    pub fn features(&self) -> Features {
        let used = |f: &dyn Fn(&Material) -> bool| {
            self.spheres
                .iter()
                .map(|s| s.material)
                .chain(self.planes.iter().map(|p| p.material))
                .chain(self.meshes.iter().map(|m| m.material))
                .any(|m| f(&self.materials[m]))
        };
        let depth = self.max_depth;
        Features {
            max_depth: depth,
            num_spheres: self.spheres.len() as u32,
            num_planes: self.planes.len() as u32,
            has_reflection: depth > 0 && used(&|m| m.reflectivity > 0.0 || m.transparency > 0.0),
            has_refraction: depth > 0 && used(&|m| m.transparency > 0.0),
            shadows: self.shadows,
            mesh: (!self.meshes.is_empty()).then_some(MeshFeatures {
                traversal: self.traversal.unwrap_or(Traversal::Stack),
                bounds: self.bvh.bounds,
            }),
            mesh_one_transparency: self.meshes.windows(2).all(|w| {
                let t = |m: &MeshObject| self.materials[m.material].transparency;
                t(&w[0]) == t(&w[1])
            }),
        }
    }

    /// The features with the traversal resolved for a device kind when the scene leaves it open.
    pub fn features_for(&self, default: Traversal) -> Features {
        let mut f = self.features();
        if let Some(m) = f.mesh.as_mut() {
            m.traversal = self.traversal.unwrap_or(default);
        }
        f
    }

    /// All meshes as one (the BVH's input) and each triangle's material.
    pub fn combined_mesh(&self) -> Option<(Arc<Mesh>, Vec<u32>)> {
        match self.meshes.as_slice() {
            [] => None,
            [m] => Some((
                m.mesh.clone(),
                vec![m.material as u32; m.mesh.triangle_count()],
            )),
            ms => {
                let parts: Vec<&Mesh> = ms.iter().map(|m| m.mesh.as_ref()).collect();
                let (mesh, _) = Mesh::concat(&parts);
                let mats = ms
                    .iter()
                    .flat_map(|m| std::iter::repeat_n(m.material as u32, m.mesh.triangle_count()))
                    .collect();
                Some((Arc::new(mesh), mats))
            }
        }
    }

    pub fn validate(&self) -> Result<()> {
        self.camera.validate()?;
        if self.spheres.len() > MAX_SPHERES {
            return Err(invalid(format!("at most {MAX_SPHERES} spheres")));
        }
        if self.planes.len() > MAX_PLANES {
            return Err(invalid(format!("at most {MAX_PLANES} planes")));
        }
        if self.materials.len() > MAX_MATERIALS {
            return Err(invalid(format!("at most {MAX_MATERIALS} materials")));
        }
        if self.max_depth > MAX_DEPTH {
            return Err(invalid(format!(
                "depth must be in 0..={MAX_DEPTH}, got {}",
                self.max_depth
            )));
        }
        for (i, m) in self.materials.iter().enumerate() {
            m.validate(i)?;
        }
        let nm = self.materials.len();
        for s in &self.spheres {
            check_finite(&format!("sphere '{}' centre", s.name), &s.center.to_array())?;
            if !(s.radius.is_finite() && s.radius > 0.0) {
                return Err(invalid(format!(
                    "sphere '{}': radius must be finite and > 0, got {}",
                    s.name, s.radius
                )));
            }
            if s.material >= nm {
                return Err(invalid(format!(
                    "sphere '{}': no material {}",
                    s.name, s.material
                )));
            }
        }
        for p in &self.planes {
            check_finite(
                &format!("plane '{}'", p.name),
                &[p.origin, p.u, p.v].map(|v| v.to_array()).concat(),
            )?;
            if p.material >= nm {
                return Err(invalid(format!(
                    "plane '{}': no material {}",
                    p.name, p.material
                )));
            }
        }
        for m in &self.meshes {
            if m.material >= nm {
                return Err(invalid(format!(
                    "mesh '{}': no material {}",
                    m.name, m.material
                )));
            }
        }
        self.bvh.validate()?;
        check_finite(
            "light",
            &[self.light.position, self.light.color]
                .map(|v| v.to_array())
                .concat(),
        )?;
        // A NaN sky would reach every pixel whose ray leaves the scene.
        check_finite(
            "sky",
            &[self.sky_top, self.sky_horizon]
                .map(|v| v.to_array())
                .concat(),
        )?;
        Ok(())
    }

    /// Names of the movable objects, spheres first (meshes are static).
    pub fn object_names(&self) -> Vec<String> {
        self.spheres
            .iter()
            .map(|s| s.name.clone())
            .chain(self.planes.iter().map(|p| p.name.clone()))
            .collect()
    }

    /// Moves or resizes a named object; the scene is left unchanged if the update is invalid.
    pub fn update_object(&mut self, name: &str, up: ObjectUpdate) -> Result<()> {
        if let Some(c) = up.center {
            check_finite("center", &c.to_array())?;
        }
        if let Some(r) = up.radius {
            if !(r.is_finite() && r > 0.0) {
                return Err(invalid(format!("radius must be finite and > 0, got {r}")));
            }
        }
        if let Some(s) = self.spheres.iter_mut().find(|s| s.name == name) {
            if let Some(c) = up.center {
                s.center = c;
            }
            if let Some(r) = up.radius {
                s.radius = r;
            }
            return Ok(());
        }
        if let Some(p) = self.planes.iter_mut().find(|p| p.name == name) {
            if up.radius.is_some() {
                return Err(invalid(format!("'{name}' is a plane: it has no radius")));
            }
            if let Some(c) = up.center {
                p.origin = c;
            }
            return Ok(());
        }
        if self.meshes.iter().any(|m| m.name == name) {
            return Err(invalid(format!(
                "'{name}' is a mesh: meshes are static (their BVH is built once)"
            )));
        }
        Err(invalid(format!(
            "no object named '{name}'; the scene has {:?}",
            self.object_names()
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::icosphere;

    /// Found by tests/suite/cpu/fuzz_parsers.rs: a scene file with a NaN sky was accepted.
    #[test]
    fn a_sky_that_is_not_finite_is_refused() {
        let mut s = builtin::whitted(1);
        s.sky_top.x = f32::NAN;
        assert!(s.validate().unwrap_err().to_string().contains("sky"));
        s.sky_top.x = 0.5;
        s.sky_horizon.z = f32::INFINITY;
        assert!(s.validate().is_err());
    }

    #[test]
    fn shadow_packets_only_where_any_hit_gives_one_answer() {
        let mut s = builtin::mesh_floor(&icosphere(2));
        s.traversal = Some(Traversal::Packet);
        assert!(s.features().shadow_packets());
        // A second mesh in another material that lets as much light through: still one answer.
        let mut other = s.materials[s.meshes[0].material];
        other.albedo = Vec3::ONE;
        s.materials.push(other);
        let second = MeshObject {
            name: "second".into(),
            material: s.materials.len() - 1,
            ..s.meshes[0].clone()
        };
        s.meshes.push(second);
        assert!(s.features().shadow_packets());
        // One that lets more through: the shadow depends on which triangle a ray finds first.
        s.materials.last_mut().unwrap().transparency = 0.5;
        assert!(!s.features().shadow_packets());
        s.materials.last_mut().unwrap().transparency = other.transparency;
        s.shadows = false;
        assert!(!s.features().shadow_packets(), "no shadow rays");
        s.shadows = true;
        s.traversal = Some(Traversal::Stack);
        assert!(!s.features().shadow_packets(), "no packets");
    }
}
