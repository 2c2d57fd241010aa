// Streamed volumes (crates/vrt-gpu/src/stream): the page of a level-0 brick that is not resident
// (PAGE_FALLBACK | the next coarser level's descriptor in `pages`) is followed down the levels
// to the finest resident (or constant) brick, and the ray's need of the level-0 brick is
// recorded in stream_feedback. Kept out of brick_texel so that its common path stays as small
// as before.
#import "lib/scene_bindings.wgsl"

// The brick a streamed sample reads: its page (a pool slot or PAGE_CONSTANT) and the sample's
// texel position inside that brick.
struct StreamHit {
    page: u32,
    local: vec3<f32>,
}

// Unit position u of streamed volume vi, whose level-0 brick b0 has the fallback page `page0`.
fn stream_fallback(vi: VolumeInfo, u: vec3<f32>, b0: vec3<u32>, page0: u32) -> StreamHit {
    atomicStore(&stream_feedback[vi.page_first + b0.x + vi.brick_dims.x * (b0.y + vi.brick_dims.y * b0.z)], 1u);
    let bs = f32(vi.brick_size);
    var hit = StreamHit(page0, vec3<f32>(0.0));
    for (var level = 0u; level < 16u && (hit.page & (PAGE_CONSTANT | PAGE_FALLBACK)) == PAGE_FALLBACK; level++) {
        let d = hit.page & ~PAGE_FALLBACK;
        let dims = vec3<f32>(f32(page_at(d)), f32(page_at(d + 1u)), f32(page_at(d + 2u)));
        let bricks = vec3<u32>(page_at(d + 3u), page_at(d + 4u), page_at(d + 5u));
        let x = clamp(u * dims - 0.5, vec3<f32>(0.0), dims - 1.0);
        let b = min(vec3<u32>(x / bs), bricks - vec3<u32>(1u));
        hit = StreamHit(page_at(page_at(d + 6u) + b.x + bricks.x * (b.y + bricks.y * b.z)), x - vec3<f32>(b) * bs);
    }
    return hit;
}
