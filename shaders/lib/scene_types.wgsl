// Types shared by every pass. The structs and constants the CPU also writes or reads are
// generated from their Rust definitions (crates/vrt-gpu/src/layout.rs, vrt_core::accel) into
// gen/shared.wgsl; `vrt info --wgsl` prints it. Only shader-private types are written here.
#import "gen/shared.wgsl"

const INF: f32 = 3.0e38;

// Closest surface hit: a triangle, or a molecule sphere / cylinder.
struct Hit {
    t: f32,
    u: f32,      // triangles: barycentric u; molecules: surface code (0 side, 1 cap at p0, 2 cap at p1)
    v: f32,      // triangles: barycentric v
    inst: u32,   // slot in surface_instances (TLAS order), NONE for a miss
    tri: u32,    // index into triangles, or into prim_refs for a molecule instance
};

// A volume box crossed by the ray.
struct Interval {
    t0: f32,
    t1: f32,
    vol: u32,    // scene volume instance index (VolumeInfo index)
    slot: u32,   // slot in volume_instances
};
