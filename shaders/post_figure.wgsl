// Figure post pass over the primary pass's outputs of one target (a whole image or a tile with a
// margin): depth cue, then silhouette outlines. Reads the colour (premultiplied, background
// composited) and the first surface's normal and view depth per pixel (primary.wgsl's out_gbuf),
// writes the finished colour. Everything a pixel reads is its own and its neighbours' values and
// the job's constants, so a tile with a margin of outline width + 1 pixels computes what the
// same pixels of a one-target render compute, bit for bit.
#import "gen/shared.wgsl"

@group(0) @binding(0) var<uniform> job: FigureJob;
@group(0) @binding(1) var<storage, read> color: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> gbuf: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> out_color: array<vec4<f32>>;

// The normal and depth at pixel p of the target; depth -1 (no surface) outside it.
fn g_at(p: vec2<i32>) -> vec4<f32> {
    if p.x < 0 || p.y < 0 || p.x >= i32(job.size.x) || p.y >= i32(job.size.y) {
        return vec4<f32>(0.0, 0.0, 0.0, -1.0);
    }
    return gbuf[u32(p.x) + u32(p.y) * job.size.x];
}

// The view depth the tangent plane of the surface at g (normal, depth) predicts for the pixel
// `o` pixels away (x right, y down); a huge value where the plane is seen edge-on.
fn tangent_depth(g: vec4<f32>, o: vec2<f32>) -> f32 {
    // World size of a pixel at this depth (perspective) or everywhere (orthographic).
    let scale = select(g.w, 1.0, job.ortho != 0u);
    let d = job.cam_right * (o.x * job.pixel_x * scale) - job.cam_up * (o.y * job.pixel_y * scale);
    let nw = dot(g.xyz, job.cam_w);
    if abs(nw) < 1e-4 {
        return 3.0e38;
    }
    return g.w - dot(g.xyz, d) / nw;
}

// A silhouette or crease pixel: a surface pixel next to (4-neighbourhood) no surface, a surface
// farther than its tangent plane predicts by more than the depth jump, or (creases on) a normal
// turned by more than the crease angle.
fn is_edge(p: vec2<i32>) -> bool {
    let g = g_at(p);
    if g.w < 0.0 {
        return false;
    }
    let offsets = array<vec2<i32>, 4>(vec2<i32>(1, 0), vec2<i32>(-1, 0), vec2<i32>(0, 1), vec2<i32>(0, -1));
    for (var k = 0u; k < 4u; k++) {
        let q = g_at(p + offsets[k]);
        if q.w < 0.0 {
            return true;
        }
        if q.w - tangent_depth(g, vec2<f32>(offsets[k])) > job.depth_jump {
            return true;
        }
        if job.creases != 0u && dot(g.xyz, q.xyz) < job.crease_cos {
            return true;
        }
    }
    return false;
}

// An outline pixel: a surface pixel within (outline width - 1) pixels of an edge pixel and not
// behind it by more than the depth jump. The outline is the band of the stated width just
// inside each silhouette.
fn is_outline(p: vec2<i32>, g: vec4<f32>) -> bool {
    let r = i32(job.outline_width) - 1;
    for (var dy = -r; dy <= r; dy++) {
        for (var dx = -r; dx <= r; dx++) {
            if dx * dx + dy * dy > r * r {
                continue;
            }
            let e = p + vec2<i32>(dx, dy);
            if is_edge(e) && g.w <= g_at(e).w + job.depth_jump {
                return true;
            }
        }
    }
    return false;
}

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    if gid.x >= job.size.x || gid.y >= job.size.y {
        return;
    }
    let i = gid.x + gid.y * job.size.x;
    var c = color[i];
    let g = gbuf[i];
    if g.w >= 0.0 {
        if job.depth_cue != 0u {
            // vrt_core::figure::depth_cue_weight
            let f = (g.w - job.near) / (job.far - job.near);
            let wcue = clamp((f - job.cue_start) / (job.cue_end - job.cue_start), 0.0, 1.0);
            c = mix(c, job.cue_color, wcue);
        }
        if job.outline_width > 0u && is_outline(vec2<i32>(gid.xy), g) {
            c = job.outline_color;
        }
    }
    out_color[i] = c;
}
