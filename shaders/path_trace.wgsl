// Path-tracing integrator (RenderSettings::integrator = "path"): per pixel, `params.samples`
// paths from the camera (thin lens, jittered in the pixel), each scattering in the volumes (media:
// lib/pt_media.wgsl) and off the surfaces until it leaves the scene, is absorbed, ends by Russian
// roulette or reaches max_bounces; next-event estimation towards every light at every vertex. The
// samples are averaged into this pass's running means (colour, luminance moments, guides) and the
// mean written into the target's colour buffer and image as primary.wgsl writes them.
#import "lib/scene_bindings.wgsl"
#import "lib/bvh_functions.wgsl"
#import "lib/shading_functions.wgsl"
#import "lib/pt_rng.wgsl"
#import "lib/pt_media.wgsl"
#import "lib/pt_iso.wgsl"
#import "lib/pt_bsdf.wgsl"
#import "lib/pt_lights.wgsl"
#import "lib/pt_env.wgsl"

// The running means of colour (MEAN_COLOR), first-vertex albedo (MEAN_ALBEDO) and normal-depth
// (MEAN_NORMAL_DEPTH) as three planes of one buffer (PathBuffers::means; one storage buffer of
// the pass's budget, crates/vrt-gpu/src/scene_gpu/budget.rs): index them with mean_index.
@group(1) @binding(0) var<storage, read_write> path_means: array<vec4<f32>>;
@group(1) @binding(1) var<storage, read_write> acc_moments: array<vec2<f32>>;
@group(1) @binding(4) var<storage, read_write> out_color: array<vec4<f32>>;
@group(1) @binding(5) var out_image: texture_storage_2d<rgba8unorm, write>;
@group(1) @binding(7) var<uniform> params: PathParams;
// The target's statistics, laid out as primary.wgsl's out_stats: [0] volume samples, [2]
// macrocells, [3..8) the work counters of lib/counters.wgsl (add_work); then, from
// PT_STATS_BASE, the path pass's own counters (PathCounters; one buffer for both keeps the pass
// within the storage-buffer budget).
@group(1) @binding(9) var<storage, read_write> frame_stats: array<atomic<u32>>;
const PT_STATS_BASE: u32 = 8u;

const MEAN_COLOR: u32 = 0u;
const MEAN_ALBEDO: u32 = 1u;
const MEAN_NORMAL_DEPTH: u32 = 2u;

// Index of pixel `idx` in plane `plane` of path_means (three planes of equal stride).
fn mean_index(plane: u32, idx: u32) -> u32 {
    return plane * (arrayLength(&path_means) / 3u) + idx;
}

// PathParams.mode: render paths, or the media debug output (tests).
const PT_MODE_PATHS: u32 = 0u;
const PT_MODE_MEDIA: u32 = 1u;
// PathParams.flags: jitter samples inside their pixel.
const PT_FLAG_JITTER: u32 = 1u;
// PathParams.flags: no next-event estimation (tests of the MIS weights: lights and the
// environment reached by BSDF and phase sampling alone, at full weight).
const PT_FLAG_NO_NEE: u32 = 2u;

override HAS_SURFACES: bool = true;
override HAS_VOLUMES: bool = true;

// The camera ray of image point (x, y) in pixels (x right, y down, whole-image coordinates),
// through the thin lens when params.aperture > 0 (lens point from `u`).
fn camera_ray_at(x: f32, y: f32, u: vec2<f32>) -> array<vec3<f32>, 2> {
    let sx = 2.0 * x / f32(view.window.z) - 1.0;
    let sy = 1.0 - 2.0 * y / f32(view.window.w);
    if (view.flags & FLAG_ORTHO) != 0u {
        return array<vec3<f32>, 2>(view.eye + view.cam_u * sx + view.cam_v * sy, view.cam_w);
    }
    let d = view.cam_w + view.cam_u * sx + view.cam_v * sy;
    if params.aperture <= 0.0 {
        return array<vec3<f32>, 2>(view.eye, normalize(d));
    }
    // Focus plane at distance params.focus along cam_w: d (cam_w component 1) scaled meets it.
    let focus_point = view.eye + d * params.focus;
    let r = params.aperture * sqrt(u.x);
    let phi = 6.283185307179586 * u.y;
    let o = view.eye + normalize(view.cam_u) * (r * cos(phi)) + normalize(view.cam_v) * (r * sin(phi));
    return array<vec3<f32>, 2>(o, normalize(focus_point - o));
}

// Radiance arriving along a ray that leaves the scene: the environment light's, or without
// one the background colour as a uniform environment (not sampled by next-event estimation:
// only paths that escape see it).
fn pt_miss_radiance(d: vec3<f32>) -> vec3<f32> {
    if env_present() {
        return env_radiance(d);
    }
    return view.background.rgb;
}

// Next-event estimation of the environment light, MIS-weighted against BSDF and phase sampling
// (its furnace loss, 0.87, was llvmpipe's loop limiter: see render_pixel's sample loop).
const PT_ENV_NEE: bool = true;

fn pt_nee_on() -> bool {
    return (params.flags & PT_FLAG_NO_NEE) == 0u;
}

// Power heuristic (beta = 2) weight of a sample of pdf a against a strategy of pdf b.
fn power_heuristic(a: f32, b: f32) -> f32 {
    let a2 = a * a;
    return a2 / max(a2 + b * b, 1e-30);
}

// The surface's material for the path tracer (PTAUX's pt_bsdf): the record's PBR fields, the
// base colour the hit's (a molecule primitive's own colour); opacity as the direct integrator
// honours it.
fn surface_material(sp: SurfacePoint) -> PbrMaterial {
    var m = pbr_from_material(material_at(sp.mat));
    m.base_color = sp.albedo;
    if (frame.flags & FLAG_TRANSPARENCY) == 0u && m.thin != 0u {
        m.transmission = 0.0;
    }
    return m;
}

// Next-event estimation from a vertex at p: every light (each sampled once: selection
// probability 1) and the environment, weighted against the scattering function's own sampling by
// the power heuristic. `surface`: evaluate the BSDF m at normal n (else the phase function);
// wo = -(incoming travel direction).
fn next_event(p: vec3<f32>, surface: bool, m: PbrMaterial, n: vec3<f32>, ng: vec3<f32>, wo: vec3<f32>) -> vec3<f32> {
    var l = vec3<f32>(0.0);
    if !pt_nee_on() {
        return l;
    }
    // Every light in turn, then (i == count) the environment: one sample by env_sample (by
    // luminance x sin(theta), or uniform for a constant one), weighted against the scattering
    // function's pdf of the same direction; the miss in trace_path weights the other strategy
    // with env_pdf, the same density. One pass of the loop each, so that the scattering
    // function and the shadow ray have one call site (a compiler that inlines every call would
    // otherwise copy them).
    let count = pt_light_count();
    for (var i = 0u; i <= count; i++) {
        var wi: vec3<f32>;
        var dist: f32;
        var radiance: vec3<f32>;
        var pdf: f32;
        var delta = false;
        if i < count {
            let ls = pt_sample_light(i, p, vec2<f32>(rnd(), rnd()));
            if ls.pdf <= 0.0 || all(ls.radiance == vec3<f32>(0.0)) {
                continue;
            }
            wi = ls.wi;
            dist = ls.dist * (1.0 - 1e-4);
            radiance = ls.radiance;
            pdf = ls.pdf;
            delta = ls.delta != 0u;
        } else {
            if !(PT_ENV_NEE && env_present()) {
                break;
            }
            let es = env_sample(vec2<f32>(rnd(), rnd()));
            if !(es.pdf > 0.0) {
                break;
            }
            wi = es.wi;
            dist = INF;
            radiance = es.radiance;
            pdf = es.pdf;
        }
        let f = scatter_eval(surface, m, n, wo, wi);
        if all(f.rgb == vec3<f32>(0.0)) {
            continue;
        }
        let o = select(p, offset_origin(p, ng * sign(dot(ng, wi))), surface);
        let vis = light_visibility(o, wi, dist);
        if vis <= 0.0 {
            continue;
        }
        let w = select(power_heuristic(pdf, f.a), 1.0, delta);
        l += f.rgb * radiance * (vis * w / pdf);
    }
    return l;
}

// The current vertex, as next-event estimation and its shadow rays need it beyond their
// arguments (set by trace_path before each next_event): the Henyey-Greenstein g of the medium it
// scatters in, and the isosurface level it lies on with the field's gradient there (level NONE:
// not on one), from which a shadow ray knows the side it leaves into.
var<private> pt_vertex_g: f32;
var<private> pt_vertex_level: u32 = NONE;
var<private> pt_vertex_up: vec3<f32>;

// f * |cos| (surfaces) or the phase function (media) towards wi, and (a) the solid-angle pdf
// with which the path's own sampling would pick wi.
fn scatter_eval(surface: bool, m: PbrMaterial, n: vec3<f32>, wo: vec3<f32>, wi: vec3<f32>) -> vec4<f32> {
    if surface {
        return bsdf_eval(m, n, wo, wi);
    }
    let ph = hg_phase(dot(-wo, wi), pt_vertex_g);
    return vec4<f32>(vec3<f32>(ph), ph);
}

fn luminance(c: vec3<f32>) -> f32 {
    return dot(c, vec3<f32>(0.2126, 0.7152, 0.0722));
}

// Visibility of light i from p (offset already applied): surfaces and isosurfaces (opaque stop
// it, translucent pass 1 - opacity per crossing) times the media's ratio-tracking transmittance.
fn light_visibility(p: vec3<f32>, ldir: vec3<f32>, ldist: f32) -> f32 {
    var vis = 1.0;
    if HAS_SURFACES {
        vis = surface_transmittance(p, ldir, ldist);
    }
    if HAS_VOLUMES && HAS_ISO_LEVELS && vis > 0.0 {
        var start = iso_start_none();
        if pt_vertex_level != NONE {
            start = iso_start_leaving(pt_vertex_level, pt_vertex_up, ldir);
        }
        vis *= iso_transmittance(p, ldir, ldist, start);
    }
    if HAS_VOLUMES && vis > 0.0 {
        vis *= media_transmittance(p, ldir, ldist);
    }
    return vis;
}

// One path's result: radiance, alpha (1: the camera ray met something) and its first vertex's
// guides (albedo; normal and view depth, w < 0: none).
struct PathResult {
    l: vec3<f32>,
    alpha: f32,
    albedo: vec3<f32>,
    normal_depth: vec4<f32>,
    bounces: u32,
};

fn trace_path(o_in: vec3<f32>, d_in: vec3<f32>) -> PathResult {
    var res: PathResult;
    res.l = vec3<f32>(0.0);
    res.alpha = view.background.a;
    res.albedo = vec3<f32>(0.0);
    res.normal_depth = vec4<f32>(0.0, 0.0, 0.0, -1.0);
    res.bounces = 0u;
    var o = o_in;
    var d = d_in;
    var beta = vec3<f32>(1.0);
    var vertex = 0u; // scattering vertices so far
    // The solid-angle pdf of the direction d was sampled with (0: camera ray or a delta lobe:
    // lights it reaches count in full, next-event estimation did not sample them).
    var prev_pdf = 0.0;
    // The isosurface the segment leaves (a path off an isosurface hit: the side it goes into).
    var seg_start = iso_start_none();
    for (var guard = 0u; guard < 4096u; guard++) {
        var hit: Hit;
        hit.inst = NONE;
        if HAS_SURFACES {
            hit = trace_surfaces(o, d, 0.0, INF, TRACE_CLOSEST);
        }
        // Surfaces: triangles and molecule primitives, then the isosurfaces in front of them.
        var t_surf = select(INF, hit.t, hit.inst != NONE);
        var ih = no_iso_hit();
        if HAS_VOLUMES && HAS_ISO_LEVELS {
            ih = iso_first_hit(o, d, t_surf, seg_start);
            t_surf = min(t_surf, ih.t);
        }
        var col = no_collision();
        if HAS_VOLUMES {
            col = media_collision(o, d, t_surf);
        }
        let t_next = min(t_surf, col.t);
        // An area light in front of everything else along the ray: its emission (MIS-weighted
        // against next-event estimation, which sampled it from the last vertex).
        let al = pt_area_light_hit(o, d, t_next);
        if al.a > 0.0 {
            var w = 1.0;
            if prev_pdf > 0.0 && pt_nee_on() {
                w = power_heuristic(prev_pdf, pt_area_light_pdf(o, d, al.a));
            }
            res.l += beta * al.rgb * w;
            if vertex == 0u {
                res.alpha = 1.0;
            }
            break;
        }
        if col.t == INF && t_surf == INF {
            if vertex == 0u {
                res.l += beta * view.background.rgb;
            } else {
                var w = 1.0;
                if PT_ENV_NEE && env_present() && prev_pdf > 0.0 && pt_nee_on() {
                    w = power_heuristic(prev_pdf, env_pdf(d));
                }
                res.l += beta * pt_miss_radiance(d) * w;
            }
            break;
        }
        // The scattering vertex: a medium collision or a surface (triangle, molecule or
        // isosurface) hit.
        var nee_p: vec3<f32>;
        var on_surface = false;
        var m: PbrMaterial; // a surface's material (unused at a medium vertex)
        var n = vec3<f32>(0.0, 0.0, 1.0);
        var ng = vec3<f32>(0.0, 0.0, 1.0);
        var g = 0.0;
        var on_iso = false;
        var iso_up = vec3<f32>(0.0);
        if col.t < INF {
            // A real collision: scattering (weight albedo * TF colour), absorption the rest.
            let p = o + d * col.t;
            // The albedo at the collision (its transfer function's, else the collided volume's
            // own, else the frame's) and the volume's g (else the frame's). The scatter weight,
            // next-event estimation and the phase sampling below all use these.
            let a = medium_albedo(col, params.albedo) * col.rgb;
            g = medium_g(col.vol, params.g);
            if vertex == 0u {
                res.alpha = 1.0;
                res.albedo = a;
                res.normal_depth = vec4<f32>(-d, col.t * dot(d, view.cam_w));
            }
            if vertex >= params.max_bounces {
                break;
            }
            vertex += 1u;
            beta *= a;
            pt_vertex_g = g;
            pt_vertex_level = NONE;
            nee_p = p;
        } else {
            var sp: SurfacePoint;
            if ih.t <= t_surf && ih.t < INF {
                let ip = iso_point(ih, o, d);
                sp = ip.sp;
                iso_up = ip.up;
                on_iso = true;
            } else {
                sp = surface_point(hit, o, d);
            }
            m = surface_material(sp);
            if vertex == 0u {
                res.alpha = 1.0;
                res.albedo = m.base_color;
                res.normal_depth = vec4<f32>(sp.n, t_surf * dot(d, view.cam_w));
            }
            if vertex >= params.max_bounces {
                break;
            }
            vertex += 1u;
            pt_vertex_level = select(NONE, ih.level, on_iso);
            pt_vertex_up = iso_up;
            nee_p = sp.p;
            n = sp.n;
            ng = sp.ng;
            on_surface = true;
        }
        // Next-event estimation from the vertex (one call site for both kinds: a compiler that
        // inlines every call would otherwise copy it with its shadow rays), then the scattering
        // function's own sample of the next direction.
        let wo = -d;
        res.l += beta * next_event(nee_p, on_surface, m, n, ng, wo);
        if !on_surface {
            let nd = hg_sample(d, g, vec2<f32>(rnd(), rnd()));
            prev_pdf = hg_phase(dot(d, nd), g);
            d = nd;
            o = nee_p;
            seg_start = iso_start_none();
        } else {
            let bs = bsdf_sample(m, n, wo, vec3<f32>(rnd(), rnd(), rnd()));
            if all(bs.weight == vec3<f32>(0.0)) {
                break;
            }
            beta *= bs.weight;
            prev_pdf = select(bs.pdf, 0.0, (bs.flags & BSDF_DELTA) != 0u);
            d = bs.wi;
            // Leave on the side the new direction goes to.
            o = offset_origin(nee_p, ng * sign(dot(ng, d)));
            seg_start = iso_start_none();
            if on_iso {
                seg_start = iso_start_leaving(ih.level, iso_up, d);
            }
        }
        // Russian roulette from rr_start scattering vertices on: survival by the throughput.
        if vertex >= params.rr_start {
            let q = clamp(max(beta.x, max(beta.y, beta.z)), 0.05, 1.0);
            if rnd() >= q {
                break;
            }
            beta /= q;
        }
        if all(beta == vec3<f32>(0.0)) {
            break;
        }
    }
    res.bounces = vertex;
    return res;
}

// Debug (tests: PathParams.mode = PT_MODE_MEDIA): the camera ray's ratio-tracking transmittance
// to infinity (x) and its first delta-tracking collision (y: t, -1 for none), through the very
// functions the paths use.
fn debug_media(idx: u32, o: vec3<f32>, d: vec3<f32>) {
    let tr = media_transmittance(o, d, INF);
    let c = media_collision(o, d, INF);
    out_color[idx] = vec4<f32>(tr, select(-1.0, c.t, c.t < INF), 0.0, 1.0);
}

// Work counters (frame_stats from PT_STATS_BASE): [0] paths, [1] scattering vertices, [2] majorant cells walked,
// [3] tentative collisions (real and null), summed per workgroup, added once per workgroup.
var<workgroup> wg_stats: array<atomic<u32>, 4>;

// The gate's work counters (`vrt bench --counters`, tests/counters_gate.rs) of this
// invocation's paths, in frame_stats order: volume samples = tentative collisions of delta and
// ratio tracking (each reads the volume once) plus the isosurface search's step-end reads
// counted as texel reads below; macrocells = majorant cells walked plus the isosurface search's
// walk; then BVH nodes, primitives, texel reads, table reads, shadow steps (lib/counters.wgsl).
var<workgroup> wg_work: array<atomic<u32>, 7>;

fn add_work() {
    let w = array<u32, 7>(pt_collisions, pt_cells + cells_visited, bvh_nodes, prims_tested, texel_reads, table_reads, shadow_steps);
    for (var i = 0u; i < 7u; i++) {
        if w[i] > 0u {
            atomicAdd(&wg_work[i], w[i]);
        }
    }
}

override WG_X: u32 = 8u;
override WG_Y: u32 = 8u;
@compute @workgroup_size(WG_X, WG_Y, 1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    if lid < 4u {
        atomicStore(&wg_stats[lid], 0u);
    }
    if lid < 7u {
        atomicStore(&wg_work[lid], 0u);
    }
    pt_majorant_scale = max(params.majorant_scale, 1.0);
    workgroupBarrier();
    if gid.x < view.width && gid.y < view.height {
        render_pixel(gid.xy);
        add_work();
    }
    workgroupBarrier();
    if lid < 4u {
        let v = atomicLoad(&wg_stats[lid]);
        if v > 0u {
            atomicAdd(&frame_stats[PT_STATS_BASE + lid], v);
        }
    }
    if lid < 7u {
        let v = atomicLoad(&wg_work[lid]);
        if v > 0u {
            // [0] samples, [1] cells -> frame_stats[2], [2..7) -> frame_stats[3..8).
            atomicAdd(&frame_stats[select(lid + 1u, 0u, lid == 0u)], v);
        }
    }
}

fn render_pixel(px: vec2<u32>) {
    let idx = px.x + px.y * view.width;
    let gx = px.x + view.window.x;
    let gy = px.y + view.window.y;
    let image_idx = gx + gy * view.window.z;
    if params.mode == PT_MODE_MEDIA {
        pt_rng_begin(image_idx, params.sample_base, params.seed);
        let cr = camera_ray_at(f32(gx) + 0.5, f32(gy) + 0.5, vec2<f32>(0.0));
        debug_media(idx, cr[0], cr[1]);
        atomicAdd(&wg_stats[2], pt_cells);
        atomicAdd(&wg_stats[3], pt_collisions);
        return;
    }
    var sum = vec4<f32>(0.0);
    var m = vec2<f32>(0.0);
    var alb = vec3<f32>(0.0);
    var nd = vec4<f32>(0.0, 0.0, 0.0, -1.0);
    var bounces = 0u;
    let n = params.samples;
    // On llvmpipe every loop of an invocation ends after 65535 loop iterations in all (Mesa's
    // LP_MAX_TGSI_LOOP_ITERATIONS): too many samples of long paths per dispatch come out cut
    // short, silently (vrt-core MAX_SAMPLES_PER_FRAME). The running mean is exact for any split.
    for (var s = 0u; s < n; s++) {
        let sample = params.sample_base + s;
        pt_rng_begin(image_idx, sample, params.seed);
        var jx = 0.5;
        var jy = 0.5;
        if (params.flags & PT_FLAG_JITTER) != 0u {
            jx = rnd();
            jy = rnd();
        }
        let lens = vec2<f32>(rnd(), rnd());
        let cr = camera_ray_at(f32(gx) + jx, f32(gy) + jy, lens);
        let r = trace_path(cr[0], cr[1]);
        // A sample's colour, premultiplied by its alpha as the background is.
        let c = vec4<f32>(r.l, r.alpha);
        sum += c;
        let lum = luminance(c.rgb);
        m += vec2<f32>(lum, lum * lum);
        alb += r.albedo;
        if s == 0u {
            nd = r.normal_depth;
        }
        bounces += r.bounces;
    }
    // Running means: the old mean of sample_base samples and this dispatch's n.
    let k = f32(n) / f32(params.sample_base + n);
    var mean = sum / f32(n);
    var mom = m / f32(n);
    var ga = vec4<f32>(alb / f32(n), 1.0);
    if params.sample_base > 0u {
        mean = mix(path_means[mean_index(MEAN_COLOR, idx)], mean, k);
        mom = mix(acc_moments[idx], mom, k);
        ga = mix(path_means[mean_index(MEAN_ALBEDO, idx)], ga, k);
        nd = path_means[mean_index(MEAN_NORMAL_DEPTH, idx)];
    }
    path_means[mean_index(MEAN_COLOR, idx)] = mean;
    acc_moments[idx] = mom;
    path_means[mean_index(MEAN_ALBEDO, idx)] = ga;
    path_means[mean_index(MEAN_NORMAL_DEPTH, idx)] = nd;
    out_color[idx] = mean;
    textureStore(out_image, px, clamp(mean, vec4<f32>(0.0), vec4<f32>(1.0)));
    atomicAdd(&wg_stats[0], n);
    atomicAdd(&wg_stats[1], bounces);
    atomicAdd(&wg_stats[2], pt_cells);
    atomicAdd(&wg_stats[3], pt_collisions);
}

// Copies a colour buffer (the denoiser's output) into the target's colour buffer and image.
@group(1) @binding(8) var<storage, read> resolve_src: array<vec4<f32>>;

@compute @workgroup_size(8, 8, 1)
fn resolve(@builtin(global_invocation_id) gid: vec3<u32>) {
    if gid.x >= view.width || gid.y >= view.height {
        return;
    }
    let idx = gid.x + gid.y * view.width;
    let c = resolve_src[idx];
    out_color[idx] = c;
    textureStore(out_image, gid.xy, clamp(c, vec4<f32>(0.0), vec4<f32>(1.0)));
}
