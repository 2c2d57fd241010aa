// Surface shading: Phong with shadow rays to each light, and surface AO.
#import "lib/scene_bindings.wgsl"
#import "lib/bvh_functions.wgsl"
#import "lib/random_functions.wgsl"
#import "lib/volume_functions.wgsl"
#import "lib/volume_transmittance.wgsl"

fn oct_decode(p: u32) -> vec3<f32> {
    let e = vec2<f32>(f32(p & 0xffffu), f32(p >> 16u)) / 65535.0 * 2.0 - 1.0;
    var n = vec3<f32>(e.x, e.y, 1.0 - abs(e.x) - abs(e.y));
    if n.z < 0.0 {
        let s = vec2<f32>(select(-1.0, 1.0, n.x >= 0.0), select(-1.0, 1.0, n.y >= 0.0));
        let xy = (1.0 - abs(n.yx)) * s;
        n = vec3<f32>(xy.x, xy.y, n.z);
    }
    return normalize(n);
}

struct SurfacePoint {
    p: vec3<f32>,
    n: vec3<f32>,       // shading normal, facing the viewer
    ng: vec3<f32>,      // geometric normal, facing the viewer
    albedo: vec3<f32>,  // diffuse colour: the material's, or a molecule primitive's colour
    mat: u32,
};

// Object-space normal and colour of a molecule primitive at object point `po` (hit.u = surface code).
fn molecule_normal_color(pref: u32, po: vec3<f32>, code: u32) -> array<vec3<f32>, 2> {
    let i = pref & ~PRIM_CYLINDER;
    if (pref & PRIM_CYLINDER) != 0u {
        let c = cylinder_at(i);
        let ba = c.p1 - c.p0;
        let y = clamp(dot(po - c.p0, ba) / dot(ba, ba), 0.0, 1.0);
        var n = po - (c.p0 + ba * y);
        if code == 1u {
            n = -ba;
        } else if code == 2u {
            n = ba;
        }
        // Each half of a bond in its atom's colour.
        let col = unpack4x8unorm(select(c.color0, c.color1, y >= 0.5)).rgb;
        return array<vec3<f32>, 2>(n, col);
    }
    let s = sphere_at(i);
    return array<vec3<f32>, 2>(po - s.center, unpack4x8unorm(s.color).rgb);
}

fn surface_point(hit: Hit, wo: vec3<f32>, wd: vec3<f32>) -> SurfacePoint {
    let inst = surface_instance_at(hit.inst);
    var sp: SurfacePoint;
    sp.p = wo + wd * hit.t;
    var n_obj: vec3<f32>;
    var ng_obj: vec3<f32>;
    if !HAS_MESHES || (HAS_MOLECULES && (inst.flags & MOLECULE_INSTANCE) != 0u) {
        let po = xform_point(inst.world_to_object, sp.p);
        let nc = molecule_normal_color(prim_ref_at(hit.tri), po, u32(hit.u));
        n_obj = nc[0];
        ng_obj = nc[0];
        sp.albedo = nc[1];
        sp.mat = hit_material(hit.inst, hit.tri);
    } else {
        let tri = triangle_at(hit.tri);
        let at = tri_attr_at(hit.tri);
        let w = 1.0 - hit.u - hit.v;
        n_obj = oct_decode(at.x) * w + oct_decode(at.y) * hit.u + oct_decode(at.z) * hit.v;
        ng_obj = cross(tri.e1, tri.e2);
        sp.mat = select(at.w, inst.flags - 1u, inst.flags != 0u);
        sp.albedo = material_at(sp.mat).diffuse;
    }
    // Normals transform by the inverse transpose: n_world = transpose(W2O) * n_obj.
    let n = normalize(inst.world_to_object[0].xyz * n_obj.x + inst.world_to_object[1].xyz * n_obj.y + inst.world_to_object[2].xyz * n_obj.z);
    let ng = normalize(inst.world_to_object[0].xyz * ng_obj.x + inst.world_to_object[1].xyz * ng_obj.y + inst.world_to_object[2].xyz * ng_obj.z);
    let flip = select(1.0, -1.0, dot(ng, wd) > 0.0);
    sp.ng = ng * flip;
    sp.n = n * flip;
    if dot(sp.n, sp.ng) < 0.0 {
        sp.n = sp.ng;
    }
    return sp;
}

fn material_opacity(m: u32) -> f32 {
    return select(1.0, material_at(m).opacity, (frame.flags & FLAG_TRANSPARENCY) != 0u);
}

// Offset along the geometric normal, scaled to the magnitude of the position (float spacing).
fn offset_origin(p: vec3<f32>, ng: vec3<f32>) -> vec3<f32> {
    let s = max(1.0, max(abs(p.x), max(abs(p.y), abs(p.z))));
    return p + ng * (2e-4 * s);
}

// Fraction of light passing along (o, dir) up to tmax through the surfaces (triangles and
// molecule primitives): an opaque one stops it, each crossing of a translucent one passes
// 1 - opacity. Shadow and AO rays, one traversal each, through one call site of trace_surfaces
// (a compiler that inlines every call would otherwise copy the traversal for each mode).
fn surface_transmittance(o: vec3<f32>, dir: vec3<f32>, tmax: f32) -> f32 {
    let opaque = (frame.flags & FLAG_TRANSPARENCY) == 0u;
    let h = trace_surfaces(o, dir, 0.0, tmax, select(TRACE_TRANSMIT, TRACE_ANY, opaque));
    if opaque {
        return select(1.0, 0.0, h.inst != NONE);
    }
    return h.u;
}

// Unit direction from world point p towards light i (xyz) and its distance (w; INF for a
// directional light).
fn light_toward(i: u32, p: vec3<f32>) -> vec4<f32> {
    let l = light_at(i);
    if l.kind == LIGHT_DIRECTIONAL {
        return vec4<f32>(l.position, INF);
    }
    let dl = l.position - p;
    let d = length(dl);
    return vec4<f32>(dl / max(d, 1e-20), d);
}

// Transmittance from world point p towards light i, for volume self-shadowing: through every
// volume (always) and, with shadows on, the surfaces.
fn light_transmittance(p: vec3<f32>, i: u32) -> f32 {
    let lt = light_toward(i, p);
    let ldir = lt.xyz;
    let ldist = lt.w;
    var vis = 1.0;
    if (frame.flags & FLAG_SHADOWS) != 0u {
        vis = surface_transmittance(p, ldir, ldist);
    }
    if vis > 0.0 {
        vis *= volume_transmittance(p, ldir, ldist);
    }
    return vis;
}

// Lights whose shadow rays one pass of shade_surface's ray loop traces (the rest in further
// passes, LIGHT_BATCH at a time).
const LIGHT_BATCH: u32 = 4u;

// Phong shading of a surface point, straight (not premultiplied) colour, with surface AO and
// shadow rays. Surface AO: cosine-weighted rays of length R; a translucent occluder occludes by
// its opacity. `weight` is the share of the pixel this surface can still contribute (the
// transmittance in front of it): a layer seen through translucent layers gets directions in
// proportion, at least min(N, 4), so its share of the pixel's AO noise stays about that of the
// first layer. The AO rays and the shadow rays are traced in one loop, through one call site of
// surface_transmittance (so one copy of the traversal, and one loop a pass of the layer runs:
// SwiftShader runs every loop's whole body at least once, docs/performance.md); the lights are
// then shaded in a second loop, which holds the volume shadow ray.
fn shade_surface(sp: SurfacePoint, wd: vec3<f32>, seed_in: u32, t: f32, ivs: Intervals, weight: f32) -> vec3<f32> {
    let m = material_at(sp.mat);
    let o = offset_origin(sp.p, sp.ng);
    let ao_on = (frame.flags & FLAG_AO) != 0u;
    let shadows = (frame.flags & FLAG_SHADOWS) != 0u;
    // The AO directions: a Fibonacci spiral over the disk, jittered by rot; progressive: each
    // stratum jittered per frame and pixel (unbiased), else its centre.
    var seed = seed_in;
    let progressive = (view.flags & FLAG_AO_PROGRESSIVE) != 0u;
    let n_full = frame.ao_directions;
    let n_layer = max(min(n_full, 4u), u32(ceil(f32(n_full) * clamp(weight, 0.0, 1.0))));
    let ndir = select(0u, select(n_layer, view.ao_directions_per_frame, progressive), ao_on);
    let radius = frame.surface_ao_radius;
    let basis = onb(sp.ng);
    var rot = 0.5;
    if ao_on && progressive {
        rot = rand01(&seed);
    }
    var c = vec3<f32>(0.0);
    var base = 0u;
    loop {
        // Rays k < nao: AO directions (first pass only); then the shadow rays of lights
        // base + j, j < nl, for those facing the point (vis: their surface transmittance).
        let nao = select(0u, ndir, base == 0u);
        let nl = min(LIGHT_BATCH, frame.light_count - min(base, frame.light_count));
        var vis = array<f32, LIGHT_BATCH>(1.0, 1.0, 1.0, 1.0);
        var occ = 0.0;
        for (var k = 0u; k < nao + nl; k++) {
            var d: vec3<f32>;
            var tmax: f32;
            var traced = true;
            if k < nao {
                let u1 = (f32(k) + select(0.5, rand01(&seed), progressive)) / f32(ndir);
                let u2 = fract(f32(k) * 0.6180339887 + rot);
                d = basis * cosine_hemisphere(u1, u2);
                tmax = radius;
            } else {
                let lt = light_toward(base + k - nao, sp.p);
                d = lt.xyz;
                tmax = lt.w;
                // The lights the shading loop below skips (facing away) get no ray.
                traced = shadows && !(dot(sp.n, d) <= 0.0 || dot(sp.ng, d) <= 0.0);
            }
            var trans = 1.0;
            if traced {
                trans = surface_transmittance(o, d, tmax);
            }
            if k < nao {
                occ += 1.0 - trans;
            } else {
                vis[k - nao] = trans;
            }
        }
        if base == 0u {
            var ao = 1.0;
            if ao_on {
                ao = 1.0 - frame.ao_strength * occ / f32(ndir);
                // Volumes occlude surfaces inside them too: the volume AO at the surface point.
                for (var i = 0u; i < ivs.n; i++) {
                    let iv = ivs.iv[i];
                    if iv.t0 <= t && t <= iv.t1 {
                        let inst = volume_instance_at(iv.slot);
                        let u = xform_point(inst.world_to_object, sp.p);
                        ao *= volume_ao(iv.vol, volume_at(iv.vol), clamp(u, vec3<f32>(0.0), vec3<f32>(1.0)), pcg(seed_in + i));
                    }
                }
            }
            c = sp.albedo * frame.ambient * ao;
        }
        for (var j = 0u; j < nl; j++) {
            let i = base + j;
            let l = light_at(i);
            let lt = light_toward(i, sp.p);
            let ldir = lt.xyz;
            let ldist = lt.w;
            let ndl = dot(sp.n, ldir);
            if ndl <= 0.0 || dot(sp.ng, ldir) <= 0.0 {
                continue;
            }
            var lvis = 1.0;
            if shadows {
                lvis = vis[j];
                if lvis > 0.0 && (frame.flags & FLAG_VOLUME_SHADOWS) != 0u {
                    // Volumes between the surface and the light absorb its light too.
                    lvis *= volume_transmittance(o, ldir, ldist);
                }
                if lvis <= 0.0 {
                    continue;
                }
            }
            let r = reflect(-ldir, sp.n);
            let spec = pow(max(dot(r, -wd), 0.0), max(m.shininess, 1.0));
            c += lvis * l.color * (sp.albedo * ndl + m.specular * spec);
        }
        base += LIGHT_BATCH;
        if base >= frame.light_count {
            break;
        }
    }
    return c;
}
