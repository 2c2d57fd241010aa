// The scene's lights for the path tracer (the scene bindings' `lights`, frame.light_count):
// sampling each kind and hitting the area lights (the record-level functions are in
// pt_light_functions.wgsl).
#import "lib/scene_bindings.wgsl"
#import "lib/pt_light_functions.wgsl"

// The nearest area light along a ray.
struct AreaLightHit {
    radiance: vec3<f32>,
    t: f32,
    light: u32,
}

fn pt_light_count() -> u32 {
    return frame.light_count;
}

fn pt_sample_light(i: u32, p: vec3<f32>, u: vec2<f32>) -> LightSample {
    return pt_sample_light_record(light_at(i), p, u);
}

fn pt_area_light_nearest(o: vec3<f32>, d: vec3<f32>, tmax: f32) -> AreaLightHit {
    var best = AreaLightHit(vec3<f32>(0.0), -1.0, NONE);
    var tm = tmax;
    for (var i = 0u; i < frame.light_count; i++) {
        let l = light_at(i);
        if !pt_light_is_area(l) {
            continue;
        }
        let h = pt_light_intersect(l, o, d, tm);
        if h.a > 0.0 {
            best = AreaLightHit(h.rgb, h.a, i);
            tm = h.a;
        }
    }
    return best;
}

// rgb: emitted radiance of the nearest area light along the ray (0 from a side that does not
// emit); a: its t (< 0: none before tmax).
fn pt_area_light_hit(o: vec3<f32>, d: vec3<f32>, tmax: f32) -> vec4<f32> {
    let h = pt_area_light_nearest(o, d, tmax);
    return vec4<f32>(h.radiance, h.t);
}

// The solid-angle pdf pt_sample_light of the area light hit at t along the ray would give d
// (0 if none is there).
fn pt_area_light_pdf(o: vec3<f32>, d: vec3<f32>, t: f32) -> f32 {
    let h = pt_area_light_nearest(o, d, t * 1.0001 + 1e-6);
    if h.light == NONE {
        return 0.0;
    }
    return pt_light_pdf_record(light_at(h.light), o, d, h.t);
}
