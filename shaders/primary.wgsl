// Primary-ray megakernel: per pixel, march every volume along the ray up to the closest triangle,
// composite that triangle (Phong, shadow rays, surface AO), and continue behind it while it is
// translucent, front to back with premultiplied alpha, for up to max_layers triangles. Volumes in
// front of, around and behind triangles all composite in depth order with no recursion.
#import "lib/volume_march.wgsl"
#import "lib/iso_shading.wgsl"
#import "lib/iso_mesh.wgsl"
#import "lib/plane_shading.wgsl"

@group(1) @binding(0) var<storage, read_write> out_color: array<vec4<f32>>;
@group(1) @binding(1) var out_image: texture_storage_2d<rgba8unorm, write>;
@group(1) @binding(2) var<storage, read_write> out_stats: array<atomic<u32>>;
// Per pixel, the first composited surface's world normal (xyz) and view depth (w; -1 where the
// ray hit no surface or isosurface): what the figure post pass (post_figure.wgsl) reads.
@group(1) @binding(3) var<storage, read_write> out_gbuf: array<vec4<f32>>;

fn camera_ray(px: vec2<u32>) -> array<vec3<f32>, 2> {
    let w = f32(view.window.z);
    let h = f32(view.window.w);
    let sx = 2.0 * (f32(px.x + view.window.x) + 0.5) / w - 1.0;
    let sy = 1.0 - 2.0 * (f32(px.y + view.window.y) + 0.5) / h;
    if (view.flags & FLAG_ORTHO) != 0u {
        return array<vec3<f32>, 2>(view.eye + view.cam_u * sx + view.cam_v * sy, view.cam_w);
    }
    return array<vec3<f32>, 2>(view.eye, normalize(view.cam_w + view.cam_u * sx + view.cam_v * sy));
}

// Pipeline-overridable: a scene with no surfaces (triangles or molecule primitives), or no
// volumes, runs a pipeline with that code compiled out, so the volume march does not pay for the
// surface traversal's registers.
override HAS_SURFACES: bool = true;
override HAS_VOLUMES: bool = true;

var<workgroup> wg_samples: atomic<u32>;
var<workgroup> wg_cells: atomic<u32>;
var<workgroup> wg_work: array<atomic<u32>, WORK_COUNTERS>;

// The work counters of lib/counters.wgsl, in the order of out_stats[3..].
const WORK_COUNTERS: u32 = 5u;
fn work_counter(i: u32) -> u32 {
    switch i {
        case 0u: { return bvh_nodes; }
        case 1u: { return prims_tested; }
        case 2u: { return texel_reads; }
        case 3u: { return table_reads; }
        default: { return shadow_steps; }
    }
}

// Pipeline-overridable (Specialisation::COUNTERS, Renderer::work_counters): count the work of
// the frame into out_stats. Off, the kernel has no workgroup memory, atomics or barriers: a
// kernel with barriers runs on SwiftShader as one coroutine per four invocations, switched at
// each barrier, and costs every adapter the reduction. The lost-box count is kept either way.
override COUNT_WORK: bool = true;

// Statistics (out_stats): [0] volume samples, [1] pixels that lost volume boxes, [2] macrocells
// examined by the skipping walks (cells_visited), [3..8] the work counters (work_counter), each
// summed in workgroup memory and added once per workgroup (COUNT_WORK; [1] always).
// Workgroup shape (pixels): 8 x 8 unless VRT_WORKGROUP=WxH says otherwise (PrimaryPass).
override WG_X: u32 = 8u;
override WG_Y: u32 = 8u;
@compute @workgroup_size(WG_X, WG_Y, 1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    if COUNT_WORK {
        if lid == 0u {
            atomicStore(&wg_samples, 0u);
            atomicStore(&wg_cells, 0u);
            for (var i = 0u; i < WORK_COUNTERS; i++) {
                atomicStore(&wg_work[i], 0u);
            }
        }
        workgroupBarrier();
    }
    if gid.x < view.width && gid.y < view.height {
        let n = render_pixel(gid.xy);
        if COUNT_WORK {
            if n > 0u {
                atomicAdd(&wg_samples, n);
            }
            if cells_visited > 0u {
                atomicAdd(&wg_cells, cells_visited);
            }
            for (var i = 0u; i < WORK_COUNTERS; i++) {
                let w = work_counter(i);
                if w > 0u {
                    atomicAdd(&wg_work[i], w);
                }
            }
        }
    }
    if COUNT_WORK {
        workgroupBarrier();
        if lid == 0u {
            let total = atomicLoad(&wg_samples);
            if total > 0u {
                atomicAdd(&out_stats[0], total);
            }
            let cells = atomicLoad(&wg_cells);
            if cells > 0u {
                atomicAdd(&out_stats[2], cells);
            }
            for (var i = 0u; i < WORK_COUNTERS; i++) {
                let w = atomicLoad(&wg_work[i]);
                if w > 0u {
                    atomicAdd(&out_stats[3u + i], w);
                }
            }
        }
    }
}

// Renders one pixel; returns the number of volume samples taken.
fn render_pixel(gid: vec2<u32>) -> u32 {
    let idx = gid.x + gid.y * view.width;
    let cr = camera_ray(gid);
    let wo = cr[0];
    let wd = cr[1];

    var st: MarchState;
    st.acc = vec4<f32>(0.0);
    // Seeded by the pixel's index in the whole image, so that a tile draws what the same pixel
    // of a one-target render draws.
    let image_idx = gid.x + view.window.x + (gid.y + view.window.y) * view.window.z;
    st.seed = pcg(image_idx ^ pcg(view.frame_index * 9781u + view.ao_seed));
    st.samples = 0u;
    st.iso_t = INF;
    st.iso_vol = NONE;
    // The volume boxes along the ray, queried where the march first needs them (and again past
    // t_trunc when the ray crosses more than one list holds).
    var ivs = no_intervals();
    var lost = 0u;
    // Debug output (tests): the first isosurface hit's world normal (facing the viewer) and t,
    // or t = -1 where the ray crosses none; surfaces are not traced. The main loop's own march
    // and isosurface point serve it (a second copy of the march would double the pipeline).
    let debug_iso = HAS_ISO && HAS_ISO_LEVELS && (view.flags & FLAG_DEBUG_ISO) != 0u;
    let term = frame.early_termination;
    var t = 0.0;
    var layers = 0u;
    var hit: Hit;
    var first = vec4<f32>(0.0, 0.0, 0.0, -1.0); // out_gbuf
    var traced = false; // `hit` is still the closest surface beyond t
    // Debug output (tests against the CPU traversal): the primary ray's closest-hit ids and t,
    // from the main loop's first trace (t = 0; a second call site would copy the traversal).
    let debug_hits = (view.flags & FLAG_DEBUG_HITS) != 0u;
    loop {
        if !traced {
            hit.inst = NONE;
            if HAS_SURFACES && (!debug_iso || debug_hits) {
                hit = trace_surfaces(wo, wd, t, INF, TRACE_CLOSEST);
            }
        }
        if debug_hits {
            // (scene instance, triangle's index in its mesh or the prim_refs entry, t, 1 for a molecule hit)
            var id = NONE;
            var tri = NONE;
            var kind = 0.0;
            if hit.inst != NONE {
                let inst = surface_instance_at(hit.inst);
                id = inst.index;
                if !HAS_MESHES || (HAS_MOLECULES && (inst.flags & MOLECULE_INSTANCE) != 0u) {
                    tri = prim_ref_at(hit.tri);
                    kind = 1.0;
                } else {
                    tri = triangle_at(hit.tri).prim;
                }
            }
            out_color[idx] = vec4<f32>(bitcast<f32>(id), bitcast<f32>(tri), select(-1.0, hit.t, hit.inst != NONE), kind);
            return 0u;
        }
        traced = false;
        let t_end = select(INF, hit.t, hit.inst != NONE);
        var iso_hit = false;
        if HAS_VOLUMES {
            st.iso_t = INF;
            var a = t;
            for (var guard = 0u; guard < 100000u; guard++) {
                if ivs.t_trunc <= a {
                    ivs = volume_intervals(wo, wd, 0.0, INF, a);
                    lost |= ivs.lost;
                }
                let b = min(t_end, ivs.t_trunc);
                st = march_volumes(st, ivs, wo, wd, a, b);
                if st.iso_t < INF || st.acc.a >= term || b >= t_end {
                    break;
                }
                a = b;
            }
            if HAS_ISO && HAS_ISO_LEVELS && st.iso_t < INF && (st.acc.a < term || debug_iso) {
                // An isosurface in front of the surface: shaded and composited below like a
                // triangle, then the march goes on behind it up to the same surface (mesh
                // style: only on its grid lines).
                if !debug_iso && iso_mesh_hides(st, wo, wd) {
                    t = st.iso_resume;
                    traced = true;
                    continue;
                }
                iso_hit = true;
            }
        }
        if !iso_hit && (st.acc.a >= term || hit.inst == NONE || !HAS_SURFACES) {
            break;
        }
        // The isosurface or triangle hit, shaded through one call site of shade_surface (a
        // compiler that inlines every call would otherwise compile the shading twice).
        var sp: SurfacePoint;
        var t_hit: f32;
        if HAS_ISO && HAS_ISO_LEVELS && iso_hit {
            sp = iso_surface_point(st, wo, wd);
            t_hit = st.iso_t;
            if debug_iso {
                out_color[idx] = vec4<f32>(sp.n, st.iso_t);
                return st.samples;
            }
        } else {
            sp = surface_point(hit, wo, wd);
            t_hit = hit.t;
        }
        if layers == 0u {
            first = vec4<f32>(sp.n, t_hit * dot(wd, view.cam_w));
        }
        let alpha = material_opacity(sp.mat);
        var c: vec3<f32>;
        if HAS_VOLUMES && !iso_hit && is_plane_material(sp.mat) {
            c = plane_color(hit, sp);
        } else {
            c = shade_surface(sp, wd, pcg(st.seed + layers * 104729u), t_hit, ivs, 1.0 - st.acc.a);
        }
        st.acc = over(st.acc, vec4<f32>(c * alpha, alpha));
        layers += 1u;
        if st.acc.a >= term || layers >= view.max_layers {
            break;
        }
        if HAS_ISO && HAS_ISO_LEVELS && iso_hit {
            t = st.iso_resume;
            traced = true;
        } else {
            t = hit.t;
        }
    }
    if debug_iso {
        out_color[idx] = vec4<f32>(0.0, 0.0, 0.0, -1.0);
        return st.samples;
    }
    var c = over(st.acc, view.background);
    // Progressive refinement: running mean over frames since the last reset.
    let blend = view.ao_blend;
    if blend < 1.0 {
        c = mix(out_color[idx], c, blend);
    }
    out_color[idx] = c;
    out_gbuf[idx] = first;
    textureStore(out_image, gid, clamp(c, vec4<f32>(0.0), vec4<f32>(1.0)));
    if lost != 0u {
        atomicAdd(&out_stats[1], 1u);
    }
    return st.samples;
}
