// Small hash-based random numbers (PCG, O'Neill 2014) and direction sets.

fn pcg(v: u32) -> u32 {
    let state = v * 747796405u + 2891336453u;
    let word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

fn rand01(seed: ptr<function, u32>) -> f32 {
    *seed = pcg(*seed);
    return f32(*seed >> 8u) * (1.0 / 16777216.0);
}

// Direction i of n on the unit sphere (spherical Fibonacci), rotated by `rot` in [0, 1).
fn fibonacci_sphere(i: u32, n: u32, rot: f32) -> vec3<f32> {
    let z = 1.0 - (2.0 * f32(i) + 1.0) / f32(n);
    let r = sqrt(max(0.0, 1.0 - z * z));
    // Golden angle as a fraction of a turn (1 - 1/phi), reduced before cos/sin: GPU sin/cos
    // lose accuracy on large arguments (lavapipe's do at i * 2.4 rad for i in the hundreds).
    let phi = fract(f32(i) * 0.3819660112501051 + rot) * 6.283185307179586;
    return vec3<f32>(r * cos(phi), r * sin(phi), z);
}

// Cosine-weighted direction about +Z from two uniforms.
fn cosine_hemisphere(u1: f32, u2: f32) -> vec3<f32> {
    let r = sqrt(u1);
    let phi = 6.283185307179586 * u2;
    return vec3<f32>(r * cos(phi), r * sin(phi), sqrt(max(0.0, 1.0 - u1)));
}

// Orthonormal basis around unit n (Duff et al. 2017).
fn onb(n: vec3<f32>) -> mat3x3<f32> {
    let s = select(-1.0, 1.0, n.z >= 0.0);
    let a = -1.0 / (s + n.z);
    let b = n.x * n.y * a;
    let t = vec3<f32>(1.0 + s * n.x * n.x * a, s * b, -s * n.x);
    let bt = vec3<f32>(b, s + n.y * n.y * a, -n.y);
    return mat3x3<f32>(t, bt, n);
}
