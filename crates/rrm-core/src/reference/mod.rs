//! CPU reference renderer: the test oracle for the GPU, never the product path. It follows the
//! WGSL in shaders/ step by step in f32, recursing where the GPU queues rays.

use crate::bvh::traverse::{brute_force, BIG};
use crate::render::shaders::{FIXED_MAX, FIXED_SCALE, MIN_WEIGHT};
use crate::scene::{Material, Scene};
use glam::Vec3;

pub struct Reference {
    /// RGBA8 rows, as `Renderer::render_full` returns them.
    pub rgba: Vec<u8>,
    /// Secondary rays queued per level 1..=depth.
    pub rays: Vec<u64>,
}

struct Hit {
    t: f32,
    normal: Vec3,
    material: usize,
}

fn intersect_sphere(o: Vec3, d: Vec3, c: Vec3, r: f32) -> Option<f32> {
    let f = o - c;
    let b = -f.dot(d);
    let l = f + b * d;
    let disc = r * r - l.dot(l);
    if disc < 0.0 {
        return None;
    }
    let q = b + if b >= 0.0 { 1.0 } else { -1.0 } * disc.sqrt();
    if q == 0.0 {
        return None;
    }
    let t0 = (f.dot(f) - r * r) / q;
    let (tn, tf) = (t0.min(q), t0.max(q));
    if tn > 0.0 {
        Some(tn)
    } else if tf > 0.0 {
        Some(tf)
    } else {
        None
    }
}

fn intersect_plane(o: Vec3, d: Vec3, p: &crate::scene::Plane) -> Option<f32> {
    let n = p.normal();
    let denom = d.dot(n);
    if denom.abs() < 1e-8 {
        return None;
    }
    let t = (p.origin - o).dot(n) / denom;
    if t <= 0.0 {
        return None;
    }
    let q = o + t * d - p.origin;
    if q.dot(p.u.normalize()).abs() > p.half_extent.0
        || q.dot(p.v.normalize()).abs() > p.half_extent.1
    {
        return None;
    }
    Some(t)
}

/// Wächter and Binder's offset, as in shaders/common/intersect.wgsl.
pub fn offset_ray(p: Vec3, n: Vec3) -> Vec3 {
    let f = |p: f32, n: f32| {
        let of = (256.0 * n) as i32;
        let pi = f32::from_bits(
            (p.to_bits() as i32).wrapping_add(if p < 0.0 { -of } else { of }) as u32,
        );
        if p.abs() < 1.0 / 32.0 {
            p + n / 65536.0
        } else {
            pi
        }
    };
    Vec3::new(f(p.x, n.x), f(p.y, n.y), f(p.z, n.z))
}

pub fn encode_channel(c: f32) -> u8 {
    let x = c.clamp(0.0, 1.0);
    let e = if x <= 0.003_130_8 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    };
    (0.5 + 255.0 * e.clamp(0.0, 1.0)).floor() as u8
}

fn to_fixed(c: f32) -> u32 {
    (c.clamp(0.0, FIXED_MAX) * FIXED_SCALE + 0.5) as u32
}

struct Tracer<'a> {
    s: &'a Scene,
    features: crate::scene::Features,
    rays: Vec<u64>,
    /// All meshes as one, tested triangle by triangle (no BVH: this is the BVH's oracle).
    mesh: Option<(std::sync::Arc<crate::mesh::Mesh>, Vec<u32>)>,
}

fn tri_normal(t: [Vec3; 3]) -> Vec3 {
    (t[1] - t[0]).cross(t[2] - t[0]).normalize()
}

impl Tracer<'_> {
    fn closest(&self, o: Vec3, d: Vec3) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        for sp in &self.s.spheres {
            if let Some(t) = intersect_sphere(o, d, sp.center, sp.radius) {
                if best.as_ref().is_none_or(|b| t < b.t) {
                    best = Some(Hit {
                        t,
                        normal: (o + t * d - sp.center) / sp.radius,
                        material: sp.material,
                    });
                }
            }
        }
        for p in &self.s.planes {
            if let Some(t) = intersect_plane(o, d, p) {
                if best.as_ref().is_none_or(|b| t < b.t) {
                    best = Some(Hit {
                        t,
                        normal: p.normal(),
                        material: p.material,
                    });
                }
            }
        }
        if let Some((m, mats)) = &self.mesh {
            let limit = best.as_ref().map_or(BIG, |b| b.t);
            if let Some(h) = brute_force(m, o, d, limit) {
                best = Some(Hit {
                    t: h.t,
                    normal: tri_normal(m.triangle(h.prim as usize)),
                    material: mats[h.prim as usize] as usize,
                });
            }
        }
        best
    }

    fn transmittance(&self, o: Vec3, d: Vec3, dist: f32) -> f32 {
        let mut vis = 1.0;
        for sp in &self.s.spheres {
            if intersect_sphere(o, d, sp.center, sp.radius).is_some_and(|t| t < dist) {
                vis *= self.s.materials[sp.material].transparency;
            }
        }
        for p in &self.s.planes {
            if intersect_plane(o, d, p).is_some_and(|t| t < dist) {
                vis *= self.s.materials[p.material].transparency;
            }
        }
        // A mesh shadows as one surface (as on the GPU, where this is an any-hit query: the
        // two agree for opaque meshes).
        if let Some((m, mats)) = &self.mesh {
            if vis > 0.0 {
                if let Some(h) = brute_force(m, o, d, dist) {
                    vis *= self.s.materials[mats[h.prim as usize] as usize].transparency;
                }
            }
        }
        vis
    }

    fn albedo(m: &Material, p: Vec3) -> Vec3 {
        if let Some((c2, size)) = m.checker {
            let c = (p.x / size).floor() + (p.z / size).floor();
            if c - 2.0 * (c * 0.5).floor() > 0.5 {
                return c2;
            }
        }
        m.albedo
    }

    fn local(&self, p: Vec3, n: Vec3, d: Vec3, m: &Material) -> Vec3 {
        let a = Self::albedo(m, p);
        let mut c = m.ambient * a;
        let to_light = self.s.light.position - p;
        let dist = to_light.length();
        let l = to_light / dist;
        let ndl = n.dot(l);
        if ndl > 0.0 {
            let vis = if self.s.shadows {
                self.transmittance(offset_ray(p, n), l, dist)
            } else {
                1.0
            };
            let r = 2.0 * ndl * n - l;
            let x = r.dot(-d);
            let spec = m.specular * if x <= 0.0 { 0.0 } else { x.powf(m.shininess) };
            c += vis * self.s.light.color * (m.diffuse * ndl * a + Vec3::splat(spec));
        }
        c
    }

    /// Colour of this ray weighted by `w`; its descendants' fixed-point colour is added to `acc`.
    fn trace(&mut self, o: Vec3, d: Vec3, w: Vec3, level: u32, acc: &mut [u32; 3]) -> Vec3 {
        let Some(h) = self.closest(o, d) else {
            let k = d.y.clamp(0.0, 1.0);
            return w * self.s.sky_horizon.lerp(self.s.sky_top, k);
        };
        let p = o + h.t * d;
        let inside = h.normal.dot(d) > 0.0;
        let n = if inside { -h.normal } else { h.normal };
        let m = self.s.materials[h.material];
        let c = self.local(p, n, d, &m);
        let f = self.features;
        if level < self.s.max_depth {
            let mut kr = m.reflectivity;
            let mut children = Vec::new();
            if f.has_refraction && m.transparency > 0.0 {
                let eta = if inside { m.ior } else { 1.0 / m.ior };
                let cosi = -d.dot(n);
                let k = 1.0 - eta * eta * (1.0 - cosi * cosi);
                if k < 0.0 {
                    kr += m.transparency;
                } else {
                    let cost = k.sqrt();
                    let r0 = (1.0 - m.ior) / (1.0 + m.ior);
                    let x = 1.0 - if inside { cost } else { cosi };
                    let fresnel = r0 * r0 + (1.0 - r0 * r0) * x * x * x * x * x;
                    kr += m.transparency * fresnel;
                    let wt = w * (m.transparency * (1.0 - fresnel));
                    if wt.max_element() > MIN_WEIGHT {
                        let t = eta * d + (eta * cosi - cost) * n;
                        children.push((offset_ray(p, -n), t.normalize(), wt));
                    }
                }
            }
            let wr = w * kr;
            if f.has_reflection && wr.max_element() > MIN_WEIGHT {
                children.push((offset_ray(p, n), d - 2.0 * d.dot(n) * n, wr));
            }
            for (co, cd, cw) in children {
                self.rays[level as usize] += 1;
                let cc = self.trace(co, cd, cw, level + 1, acc);
                for (a, v) in acc.iter_mut().zip(cc.to_array()) {
                    *a = a.wrapping_add(to_fixed(v));
                }
            }
        }
        w * c
    }
}

/// Full-refresh image of `scene` and the secondary ray counts the GPU should report.
pub fn render(scene: &Scene, width: u32, height: u32) -> Reference {
    let ip = scene.camera.image_plane(width, height);
    let mut t = Tracer {
        s: scene,
        features: scene.features(),
        rays: vec![0; scene.max_depth as usize],
        mesh: scene.combined_mesh(),
    };
    let mut rgba = Vec::with_capacity((width * height * 4) as usize);
    for y in 0..height {
        for x in 0..width {
            let d = (ip.corner + (x as f32 + 0.5) * ip.du + (y as f32 + 0.5) * ip.dv).normalize();
            let mut acc = [0u32; 3];
            let c = t.trace(scene.camera.eye, d, Vec3::ONE, 0, &mut acc);
            let rgb = if scene.max_depth == 0 {
                c.to_array().map(encode_channel)
            } else {
                let mut out = [0u8; 3];
                for i in 0..3 {
                    let total = acc[i].wrapping_add(to_fixed(c.to_array()[i]));
                    out[i] = encode_channel(total as f32 / FIXED_SCALE);
                }
                out
            };
            rgba.extend_from_slice(&[rgb[0], rgb[1], rgb[2], 255]);
        }
    }
    Reference { rgba, rays: t.rays }
}
