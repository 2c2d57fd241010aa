// The path tracer's lights, one `Light` record at a time (no bindings; pt_lights.wgsl loops over
// the scene's). Units: a directional light's `color` is the irradiance it gives a surface facing
// it, a point light's its intensity (radiance from it falls off as 1 / d^2, unlike the direct
// integrator's, which has no falloff), an area light's `radiance` its emitted radiance.
//   sphere: seen from outside, sampled uniformly in the cone it subtends (pdf 1 / (2 pi (1 -
//           cos theta_max))); it emits outward only, so a point inside receives nothing;
//   rect:   sampled uniformly by area, converted to solid angle (pdf d^2 / (cos_l A)); it emits
//           on the side of edge_u x edge_v only.
#import "gen/shared.wgsl"

const PT_LIGHT_PI: f32 = 3.141592653589793;
const PT_LIGHT_FAR: f32 = 1e30;

struct LightSample {
    wi: vec3<f32>,
    dist: f32,
    radiance: vec3<f32>,
    pdf: f32,
    delta: u32,
}

fn pt_light_is_area(l: Light) -> bool {
    return l.shape != LIGHT_SHAPE_NONE;
}

// Distance along unit d from o to the sphere's outside surface (< 0: missed, or o inside).
fn pt_sphere_hit(c: vec3<f32>, r: f32, o: vec3<f32>, d: vec3<f32>) -> f32 {
    let oc = o - c;
    let b = dot(oc, d);
    let cc = dot(oc, oc) - r * r;
    if cc <= 0.0 {
        return -1.0;
    }
    let disc = b * b - cc;
    if disc < 0.0 {
        return -1.0;
    }
    // The nearer root, computed without cancellation (cc > 0: both roots have the sign of -b).
    let q = -b - sqrt(disc);
    return select(-1.0, q, q > 0.0 && b < 0.0);
}

// 1 - cos(theta_max) of the cone a sphere subtends from a point at distance2 from its centre.
fn pt_sphere_cone(r: f32, dist2: f32) -> f32 {
    let sin2 = min(r * r / dist2, 1.0);
    let cos_max = sqrt(max(0.0, 1.0 - sin2));
    return sin2 / (1.0 + cos_max);
}

fn pt_rect_corner(l: Light) -> vec3<f32> {
    return l.position - 0.5 * (l.edge_u + l.edge_v);
}

// Distance along unit d to the rectangle (either side; < 0: missed).
fn pt_rect_hit(l: Light, o: vec3<f32>, d: vec3<f32>) -> f32 {
    let nrm = cross(l.edge_u, l.edge_v);
    let dn = dot(d, nrm);
    if dn == 0.0 {
        return -1.0;
    }
    let corner = pt_rect_corner(l);
    let t = dot(corner - o, nrm) / dn;
    if t <= 0.0 {
        return -1.0;
    }
    let q = o + t * d - corner;
    let a = dot(q, l.edge_u) / dot(l.edge_u, l.edge_u);
    let b = dot(q, l.edge_v) / dot(l.edge_v, l.edge_v);
    return select(-1.0, t, a >= 0.0 && a <= 1.0 && b >= 0.0 && b <= 1.0);
}

fn pt_sample_light_record(l: Light, p: vec3<f32>, u: vec2<f32>) -> LightSample {
    var s: LightSample;
    if l.kind == LIGHT_DIRECTIONAL {
        s.wi = l.position;
        s.dist = PT_LIGHT_FAR;
        s.radiance = l.color;
        s.pdf = 1.0;
        s.delta = 1u;
        return s;
    }
    if l.shape == LIGHT_SHAPE_SPHERE {
        let dc = l.position - p;
        let dist2 = dot(dc, dc);
        if dist2 <= l.radius * l.radius {
            return s;
        }
        let one_minus_cos = pt_sphere_cone(l.radius, dist2);
        let cos_t = 1.0 - u.x * one_minus_cos;
        let sin_t = sqrt(max(0.0, 1.0 - cos_t * cos_t));
        let phi = 2.0 * PT_LIGHT_PI * u.y;
        let w = dc / sqrt(dist2);
        let sgn = select(-1.0, 1.0, w.z >= 0.0);
        let a = -1.0 / (sgn + w.z);
        let b = w.x * w.y * a;
        let t1 = vec3<f32>(1.0 + sgn * w.x * w.x * a, sgn * b, -sgn * w.x);
        let t2 = vec3<f32>(b, sgn + w.y * w.y * a, -w.y);
        s.wi = normalize(sin_t * cos(phi) * t1 + sin_t * sin(phi) * t2 + cos_t * w);
        let t = pt_sphere_hit(l.position, l.radius, p, s.wi);
        // Grazing the silhouette the hit test can round to a miss: take the tangent distance.
        s.dist = select(sqrt(max(0.0, dist2 - l.radius * l.radius)), t, t > 0.0);
        s.radiance = l.radiance;
        s.pdf = 1.0 / (2.0 * PT_LIGHT_PI * one_minus_cos);
        return s;
    }
    if l.shape == LIGHT_SHAPE_RECT {
        let q = pt_rect_corner(l) + u.x * l.edge_u + u.y * l.edge_v;
        let dq = q - p;
        let dist2 = dot(dq, dq);
        let dist = sqrt(dist2);
        let nrm = cross(l.edge_u, l.edge_v);
        let area = length(nrm);
        s.wi = dq / dist;
        s.dist = dist;
        let cos_l = -dot(nrm, s.wi) / area;
        if cos_l <= 0.0 {
            return s;
        }
        s.radiance = l.radiance;
        s.pdf = dist2 / (cos_l * area);
        return s;
    }
    // A point light.
    let dl = l.position - p;
    let dist2 = max(dot(dl, dl), 1e-30);
    s.dist = sqrt(dist2);
    s.wi = dl / s.dist;
    s.radiance = l.color / dist2;
    s.pdf = 1.0;
    s.delta = 1u;
    return s;
}

// Where the ray o + t d (unit d, t < tmax) meets area light l: rgb its radiance toward o (0 on
// a side that does not emit), a = t (< 0: no hit).
fn pt_light_intersect(l: Light, o: vec3<f32>, d: vec3<f32>, tmax: f32) -> vec4<f32> {
    var t = -1.0;
    var front = false;
    if l.shape == LIGHT_SHAPE_SPHERE {
        t = pt_sphere_hit(l.position, l.radius, o, d);
        front = true;
    } else if l.shape == LIGHT_SHAPE_RECT {
        t = pt_rect_hit(l, o, d);
        front = dot(d, cross(l.edge_u, l.edge_v)) < 0.0;
    }
    if t <= 0.0 || t >= tmax {
        return vec4<f32>(0.0, 0.0, 0.0, -1.0);
    }
    return vec4<f32>(select(vec3<f32>(0.0), l.radiance, front), t);
}

// The solid-angle pdf with which pt_sample_light_record(l, o, .) returns direction d whose
// light point is at distance t.
fn pt_light_pdf_record(l: Light, o: vec3<f32>, d: vec3<f32>, t: f32) -> f32 {
    if l.shape == LIGHT_SHAPE_SPHERE {
        let dc = l.position - o;
        let dist2 = dot(dc, dc);
        if dist2 <= l.radius * l.radius {
            return 0.0;
        }
        return 1.0 / (2.0 * PT_LIGHT_PI * pt_sphere_cone(l.radius, dist2));
    }
    if l.shape == LIGHT_SHAPE_RECT {
        let nrm = cross(l.edge_u, l.edge_v);
        let area = length(nrm);
        let cos_l = -dot(nrm, d) / area;
        if cos_l <= 0.0 {
            return 0.0;
        }
        return t * t / (cos_l * area);
    }
    return 0.0;
}
