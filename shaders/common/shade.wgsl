// Whitted shading: local Phong term with a hard shadow, plus reflection and refraction rays that
// are queued for the next secondary pass instead of recursed into.

fn sky(d: vec3<f32>) -> vec3<f32> {
    let k = clamp(d.y, 0.0, 1.0);
    return mix(scene.sky_horizon.rgb, scene.sky_top.rgb, k);
}

fn albedo_at(m: Material, p: vec3<f32>) -> vec3<f32> {
    if (m.albedo.w > 0.0) {
        let c = floor(p.x / m.albedo.w) + floor(p.z / m.albedo.w);
        if (c - 2.0 * floor(c * 0.5) > 0.5) {
            return m.albedo2.rgb;
        }
    }
    return m.albedo.rgb;
}

fn safe_pow(x: f32, e: f32) -> f32 {
    if (x <= 0.0) {
        return 0.0;
    }
    return pow(x, e);
}

// The shadow ray from hit point p with unit normal n (facing the incoming ray) to the light:
// origin o, unit direction l, the light's distance, and n . l (lit where positive). One place
// for it: the primary pass's shadow packets must trace exactly the rays shade_local would.
struct LightRay {
    o: vec3<f32>,
    l: vec3<f32>,
    dist: f32,
    ndl: f32,
}

fn light_ray(p: vec3<f32>, n: vec3<f32>) -> LightRay {
    let to_light = scene.light_pos.xyz - p;
    let dist = length(to_light);
    let l = to_light / dist;
    return LightRay(offset_ray(p, n), l, dist, dot(n, l));
}

// p: hit point, n: unit normal facing the incoming ray, d: unit ray direction.
fn shade_local(p: vec3<f32>, n: vec3<f32>, d: vec3<f32>, m: Material) -> vec3<f32> {
    let a = albedo_at(m, p);
    var c = m.coef.x * a;
    let lr = light_ray(p, n);
    if (lr.ndl > 0.0) {
        var vis = 1.0;
        if (SHADOWS) {
            vis = shadow_transmittance(lr.o, lr.l, lr.dist);
        }
        let r = 2.0 * lr.ndl * n - lr.l;
        let spec = m.coef.z * safe_pow(dot(r, -d), m.coef.w);
        c += vis * scene.light_color.rgb * (m.coef.y * lr.ndl * a + vec3<f32>(spec));
    }
    return c;
}

// Where a ray from o along d meets its hit h, and the normal there facing the ray.
fn hit_point(o: vec3<f32>, d: vec3<f32>, h: Hit) -> vec3<f32> {
    return o + h.t * d;
}

fn facing_normal(d: vec3<f32>, h: Hit) -> vec3<f32> {
    return select(h.normal, -h.normal, dot(h.normal, d) > 0.0);
}

// Whether this invocation queued a ray for its current pixel (primary.wgsl resets it).
var<private> queued_ray: bool;

// What the current pixel's primary ray hit (surface.wgsl), with reprojection on.
var<private> primary_surface: vec4<f32>;

fn push_ray(level: u32, o: vec3<f32>, d: vec3<f32>, w: vec3<f32>, pixel: u32) {
    let i = atomicAdd(&control.count[level], 1u);
    if (i >= frame.queue_capacity) {
        atomicAdd(&control.dropped, 1u);
        return;
    }
    queued_ray = true;
    ray_out[i] = Ray(o.x, o.y, o.z, d.x, d.y, d.z, w.x, w.y, w.z, pixel);
    // The producer counts the consumer's workgroups itself: one more every WG rays, so the
    // indirect arguments are ready without a separate one-thread pass.
    if (i % WG == 0u) {
        atomicAdd(&next_args.args[3u * level], 1u);
    }
}

fn max3(v: vec3<f32>) -> f32 {
    return max(v.x, max(v.y, v.z));
}

// Colour seen along one ray, already weighted by its throughput w; queues the ray's children
// (level + 1) while the depth allows.
fn trace(o: vec3<f32>, d: vec3<f32>, w: vec3<f32>, level: u32, pixel: u32) -> vec3<f32> {
    return trace_hit(o, d, closest_hit(o, d), w, level, pixel);
}

// The same for a ray whose closest hit h is known.
fn trace_hit(o: vec3<f32>, d: vec3<f32>, h: Hit, w: vec3<f32>, level: u32, pixel: u32) -> vec3<f32> {
    if (level == 0u && frame.reproject != 0u) {
        primary_surface = surface_record(o, d, h.hit, h.t, h.object);
    }
    if (!h.hit) {
        return w * sky(d);
    }
    let p = hit_point(o, d, h);
    let inside = dot(h.normal, d) > 0.0;
    let n = facing_normal(d, h);
    let m = scene.materials[h.material];
    let c = shade_local(p, n, d, m);
    if (MAX_DEPTH > 0u && level < MAX_DEPTH) {
        var kr = m.optics.x;
        if (HAS_REFRACTION && m.optics.y > 0.0) {
            let eta = select(1.0 / m.optics.z, m.optics.z, inside);
            let cosi = -dot(d, n);
            let k = 1.0 - eta * eta * (1.0 - cosi * cosi);
            if (k < 0.0) {
                kr += m.optics.y; // total internal reflection
            } else {
                let cost = sqrt(k);
                let r0 = (1.0 - m.optics.z) / (1.0 + m.optics.z);
                let x = 1.0 - select(cosi, cost, inside);
                let fresnel = r0 * r0 + (1.0 - r0 * r0) * x * x * x * x * x; // Schlick
                kr += m.optics.y * fresnel;
                let wt = w * (m.optics.y * (1.0 - fresnel));
                if (max3(wt) > MIN_WEIGHT) {
                    let t = eta * d + (eta * cosi - cost) * n;
                    push_ray(level + 1u, offset_ray(p, -n), normalize(t), wt, pixel);
                }
            }
        }
        let wr = w * kr;
        if (HAS_REFLECTION && max3(wr) > MIN_WEIGHT) {
            push_ray(level + 1u, offset_ray(p, n), reflect(d, n), wr, pixel);
        }
    }
    return w * c;
}

// sRGB encoding to the persistent buffer's RGBA8 (or BGRA8).
fn encode_channel(c: f32) -> f32 {
    let x = clamp(c, 0.0, 1.0);
    if (x <= 0.0031308) {
        return 12.92 * x;
    }
    return 1.055 * pow(x, 1.0 / 2.4) - 0.055;
}

fn encode(c: vec3<f32>) -> u32 {
    let e = vec3<f32>(encode_channel(c.r), encode_channel(c.g), encode_channel(c.b));
    // BGRA (a window's surface order): a plain copy of the buffer is then the image on screen.
    return pack4x8unorm(vec4<f32>(select(e, e.bgr, BGRA), 1.0));
}
