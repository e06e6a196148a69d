// Ray/primitive tests. No infinities or NaNs are ever produced: WGSL lets the compiler assume none.

const NO_HIT: f32 = -1.0;

// Nearest t > 0 on a sphere, or NO_HIT. Haines et al., Ray Tracing Gems ch. 7: the discriminant
// from the closest-approach vector keeps precision for small or far spheres. d is unit length.
fn intersect_sphere(o: vec3<f32>, d: vec3<f32>, s: Sphere) -> f32 {
    let c = s.center_radius.xyz;
    let r = s.center_radius.w;
    let f = o - c;
    let b = -dot(f, d);
    let l = f + b * d;
    let disc = r * r - dot(l, l);
    if (disc < 0.0) {
        return NO_HIT;
    }
    let q = b + select(-1.0, 1.0, b >= 0.0) * sqrt(disc);
    if (q == 0.0) {
        return NO_HIT; // origin on the surface with a tangent ray: a graze, not a hit
    }
    let t0 = (dot(f, f) - r * r) / q;
    let t1 = q;
    let tn = min(t0, t1);
    let tf = max(t0, t1);
    if (tn > 0.0) {
        return tn;
    }
    if (tf > 0.0) {
        return tf;
    }
    return NO_HIT;
}

fn intersect_plane(o: vec3<f32>, d: vec3<f32>, pl: Plane) -> f32 {
    let denom = dot(d, pl.normal.xyz);
    if (abs(denom) < 1e-8) {
        return NO_HIT;
    }
    let t = dot(pl.origin.xyz - o, pl.normal.xyz) / denom;
    if (t <= 0.0) {
        return NO_HIT;
    }
    let q = o + t * d - pl.origin.xyz;
    if (abs(dot(q, pl.u.xyz)) > pl.u.w || abs(dot(q, pl.v.xyz)) > pl.v.w) {
        return NO_HIT;
    }
    return t;
}

struct Hit {
    t: f32,
    normal: vec3<f32>,   // geometric normal, outward
    material: u32,
    object: u32,         // SURF_SPHERE + i, SURF_PLANE + i or SURF_STATIC (a mesh): what moves it
    hit: bool,
}

fn closest_hit(o: vec3<f32>, d: vec3<f32>) -> Hit {
    var h: Hit;
    h.hit = false;
    h.t = 0.0;
    for (var i = 0u; i < NUM_SPHERES; i++) {
        let t = intersect_sphere(o, d, scene.spheres[i]);
        if (t > 0.0 && (!h.hit || t < h.t)) {
            h.hit = true;
            h.t = t;
            h.material = scene.spheres[i].material.x;
            h.object = SURF_SPHERE + i;
            h.normal = (o + t * d - scene.spheres[i].center_radius.xyz) / scene.spheres[i].center_radius.w;
        }
    }
    for (var i = 0u; i < NUM_PLANES; i++) {
        let t = intersect_plane(o, d, scene.planes[i]);
        if (t > 0.0 && (!h.hit || t < h.t)) {
            h.hit = true;
            h.t = t;
            h.material = scene.planes[i].material.x;
            h.object = SURF_PLANE + i;
            h.normal = scene.planes[i].normal.xyz;
        }
    }
    if (HAS_MESH) {
        let lim = select(BIG, h.t, h.hit);
        var mh: MeshHit;
        if (MESH_PACKET && packet_slot != NO_PRIM) {
            // This ray's hit from its packet, traced to BIG: the closest hit nearer than lim,
            // if any, is the same one (ties go to the lower face either way).
            mh = packet_hits[packet_slot];
            packet_slot = NO_PRIM;
            if (!(mh.t < lim)) {
                mh.tri = NO_PRIM;
            }
        } else {
            mh = mesh_intersect(o, d, lim, false);
        }
        if (mh.tri != NO_PRIM) {
            let tr = bvh_tri(mh.tri);
            h.hit = true;
            h.t = mh.t;
            h.material = tr.material;
            h.object = SURF_STATIC;
            h.normal = tri_normal(tr);
        }
    }
    return h;
}

// Light that reaches a point through the occluders between it and the light: opaque ones block,
// transparent ones pass their transparency.
fn shadow_transmittance(o: vec3<f32>, d: vec3<f32>, dist: f32) -> f32 {
    var vis = 1.0;
    for (var i = 0u; i < NUM_SPHERES; i++) {
        let t = intersect_sphere(o, d, scene.spheres[i]);
        if (t > 0.0 && t < dist) {
            vis *= scene.materials[scene.spheres[i].material.x].optics.y;
        }
    }
    for (var i = 0u; i < NUM_PLANES; i++) {
        let t = intersect_plane(o, d, scene.planes[i]);
        if (t > 0.0 && t < dist) {
            vis *= scene.materials[scene.planes[i].material.x].optics.y;
        }
    }
    // A mesh shadows as one surface: any hit passes its material's transparency once.
    if (HAS_MESH && vis > 0.0) {
        var tri: u32;
        if (MESH_SHADOW_PACKET && shadow_slot != NO_PRIM) {
            // This ray's answer from its pixel's shadow packet (primary.wgsl).
            tri = shadow_hits[shadow_slot];
        } else {
            tri = mesh_intersect(o, d, dist, true).tri;
        }
        if (tri != NO_PRIM) {
            vis *= scene.materials[bvh_tri(tri).material].optics.y;
        }
    }
    return vis;
}

// Wächter and Binder, Ray Tracing Gems ch. 6: move a ray origin off the surface by a few ulps
// along the normal, scaled with the magnitude of the position, so spawned rays never re-hit it.
fn offset_ray(p: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    let of_i = vec3<i32>(256.0 * n);
    let p_i = bitcast<vec3<f32>>(bitcast<vec3<i32>>(p) + select(of_i, -of_i, p < vec3<f32>(0.0)));
    return select(p_i, p + (1.0 / 65536.0) * n, abs(p) < vec3<f32>(1.0 / 32.0));
}
