// Counter-based random numbers of the path tracer: every number is a hash of (pixel, sample,
// dimension, seed), with no state carried between invocations or frames, so the same scene,
// sample count and seed give the same image bit for bit on one adapter, whatever the number of
// samples per frame. Hash: PCG's output permutation (lib/random_functions.wgsl `pcg`, O'Neill
// 2014) applied to the key and the dimension in turn.
#import "lib/random_functions.wgsl"

// The key of the current path (pt_rng_begin) and the next dimension to draw.
var<private> rng_key: u32;
var<private> rng_dim: u32;

// Starts the numbers of sample `sample` of pixel `pixel` (its index in the whole image).
fn pt_rng_begin(pixel: u32, sample: u32, seed: u32) {
    rng_key = pcg(pixel ^ pcg(sample ^ pcg(seed ^ 0x2545f491u)));
    rng_dim = 0u;
}

// The next uniform number in [0, 1) (24 bits).
fn rnd() -> f32 {
    rng_dim += 1u;
    return f32(pcg(rng_key ^ pcg(rng_dim * 0x9e3779b9u)) >> 8u) * (1.0 / 16777216.0);
}
