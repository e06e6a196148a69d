// What a pixel shows, for reprojection (frame.reproject 1): the primary hit in the coordinates of
// the object that carries it, so the point follows that object when it moves. surface[i].w holds
// the id (SURF_* from the Rust prelude) as bits, xyz:
//   SURF_SKY         the ray's unit direction (a point at infinity: only the camera's turn moves it)
//   SURF_STATIC      the world point (meshes are static)
//   SURF_SPHERE + k  (p - centre) / radius of sphere k, so it follows a move and a resize
//   SURF_PLANE + k   p - origin of plane k
//   SURF_NONE        nothing recorded: the pixel was never traced with reprojection on

// The surface record of a primary ray from o along unit d that hit `object` at distance t, or
// missed everything (`hit` false).
fn surface_record(o: vec3<f32>, d: vec3<f32>, hit: bool, t: f32, object: u32) -> vec4<f32> {
    if (!hit) {
        return vec4<f32>(d, bitcast<f32>(SURF_SKY));
    }
    let p = o + t * d;
    var local = p;
    if (object >= SURF_PLANE) {
        local = p - scene.planes[object - SURF_PLANE].origin.xyz;
    } else if (object >= SURF_SPHERE) {
        let s = scene.spheres[object - SURF_SPHERE].center_radius;
        local = (p - s.xyz) / s.w;
    }
    return vec4<f32>(local, bitcast<f32>(object));
}

// Where the object of surface `id` is now: a sphere's centre and radius, a plane's origin
// (w 1); the sky and static meshes do not move (0, 0, 0, 1).
fn object_now(id: u32) -> vec4<f32> {
    if (id >= SURF_PLANE) {
        return vec4<f32>(scene.planes[id - SURF_PLANE].origin.xyz, 1.0);
    }
    if (id >= SURF_SPHERE) {
        return scene.spheres[id - SURF_SPHERE].center_radius;
    }
    return vec4<f32>(0.0, 0.0, 0.0, 1.0);
}

// Where a recorded surface is now, as seen from the current eye, its object being at `o`
// (object_now): w 1 for a point (xyz relative to the eye), w 0 for a direction (the sky).
fn surface_at(r: vec4<f32>, o: vec4<f32>) -> vec4<f32> {
    if (bitcast<u32>(r.w) == SURF_SKY) {
        return vec4<f32>(r.xyz, 0.0);
    }
    return vec4<f32>(o.xyz + o.w * r.xyz - frame.eye.xyz, 1.0);
}

// Where a recorded surface is now, as seen from the current eye; false for no record.
fn surface_now(r: vec4<f32>, out_v: ptr<function, vec4<f32>>) -> bool {
    let id = bitcast<u32>(r.w);
    if (id == SURF_NONE) {
        return false;
    }
    *out_v = surface_at(r, object_now(id));
    return true;
}

// Where a vector from the eye projects through this frame's image plane: xy the image position
// (pixel i spans [i, i + 1)), z its depth (distance along the view axis in units of the
// image-plane distance; SKY_DEPTH for the sky). False behind the eye. The inverse of camera_ray:
// v = s (corner + fx du + fy dv) with du, dv orthogonal.
fn project_xy(v: vec4<f32>, out_f: ptr<function, vec3<f32>>) -> bool {
    let axis = cross(frame.du.xyz, frame.dv.xyz);
    let s = dot(v.xyz, axis) / dot(frame.corner.xyz, axis);
    // Behind the eye, or so close to its plane that the division would overflow.
    if (!(s > 1e-6 * length(v.xyz))) {
        return false;
    }
    let r = v.xyz / s - frame.corner.xyz;
    let fx = dot(r, frame.du.xyz) / dot(frame.du.xyz, frame.du.xyz);
    let fy = dot(r, frame.dv.xyz) / dot(frame.dv.xyz, frame.dv.xyz);
    *out_f = vec3<f32>(fx, fy, select(SKY_DEPTH, s, v.w > 0.0));
    return true;
}

// The pixel a vector from the eye projects to through this frame's image plane, and its depth;
// false where it leaves the image or goes behind the eye.
fn project(v: vec4<f32>, out_px: ptr<function, vec2<u32>>, out_depth: ptr<function, f32>) -> bool {
    var f: vec3<f32>;
    if (!project_xy(v, &f)) {
        return false;
    }
    if (!(f.x >= 0.0 && f.y >= 0.0 && f.x < f32(frame.size.x) && f.y < f32(frame.size.y))) {
        return false;
    }
    *out_px = min(trunc_u2(f.xy), frame.size - vec2<u32>(1u));
    *out_depth = f.z;
    return true;
}

// Whether the primary pass traces pixel p this frame anyway (RRM: the fovea and this frame's
// block of every cycle group), so nothing needs to move there.
fn traced_now(p: vec2<u32>) -> bool {
    let b = vec2<u32>(div_u(p.x, frame.block.x), div_u(p.y, frame.block.y));
    if (in_fovea_block(vec2<i32>(b))) {
        return true;
    }
    if (frame.listed != 0u) {
        let k = b.y * frame.blocks.x + b.x;
        return ((schedule_list[k >> 5u] >> (k & 31u)) & 1u) != 0u;
    }
    let g = vec2<u32>(div_u(b.x, frame.group.x), div_u(b.y, frame.group.y));
    return all(b - g * frame.group == frame.cell);
}
