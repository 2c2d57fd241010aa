// Types shared by every pass. Each struct mirrors a #[repr(C)] Pod struct in
// crates/vrt-gpu/src/layout.rs (or vrt-core accel for Triangle/Instance); sizes are asserted there.

const NONE: u32 = 0xffffffffu;
const INF: f32 = 3.0e38;

// Frame.flags bits
const FLAG_SHADOWS: u32 = 1u;
const FLAG_TRANSPARENCY: u32 = 2u;
const FLAG_AO: u32 = 4u;
const FLAG_ESS: u32 = 8u;
const FLAG_DEBUG_HITS: u32 = 16u;
const FLAG_AO_PROGRESSIVE: u32 = 32u;
const FLAG_AO_VOLUME_TEX: u32 = 64u;
const FLAG_ORTHO: u32 = 128u;
const FLAG_VOLUME_SHADOWS: u32 = 256u;
const FLAG_DEBUG_ISO: u32 = 512u;

// 192 bytes
struct Frame {
    eye: vec4<f32>,        // xyz camera position
    cam_u: vec4<f32>,      // xyz: half-width vector of the image plane at distance 1
    cam_v: vec4<f32>,      // xyz: half-height vector
    cam_w: vec4<f32>,      // xyz: unit view direction
    background: vec4<f32>, // premultiplied RGBA
    size: vec4<u32>,       // width, height, frame index (progressive AO), flags
    roots: vec4<u32>,      // mesh TLAS root, volume TLAS root, light count, max layers
    params: vec4<f32>,     // early termination alpha, ambient, AO strength, surface AO radius (world)
    ao: vec4<u32>,         // AO directions, AO steps, AO directions per frame (progressive), seed
    params2: vec4<f32>,    // AO radius in voxels, 1/(accumulated frames), adaptive step optical depth (0 = off), unused
    counts: vec4<u32>,     // volume instance count, mesh instance count, lut size, macrocell size
    roots2: vec4<u32>,     // x: molecule TLAS root (leaves index surface_instances past the mesh instances); yzw unused
};

// 48 bytes: object-space triangle, BVH primitive order (vrt_core::accel::GpuTriangle)
struct Triangle {
    v0: vec3<f32>,
    prim: u32,
    e1: vec3<f32>,
    mesh: u32,
    e2: vec3<f32>,
    pad: u32,
};

// 112 bytes (vrt_core::accel::GpuInstance): rows of 3x4 affine maps
struct Instance {
    w2o0: vec4<f32>,
    w2o1: vec4<f32>,
    w2o2: vec4<f32>,
    o2w0: vec4<f32>,
    o2w1: vec4<f32>,
    o2w2: vec4<f32>,
    blas_root: u32,
    index: u32,      // scene instance index
    kind_data: u32,  // mesh index / volume index
    flags: u32,      // meshes: material override + 1 (0 = none); molecules: MOLECULE_INSTANCE | first material
};

// Instance.flags bit of molecule instances (vrt_core::accel::MOLECULE_INSTANCE_FLAG).
const MOLECULE_INSTANCE: u32 = 0x80000000u;
// prim_refs bit of cylinders (vrt_core::accel::PRIM_CYLINDER); the other bits index the array.
const PRIM_CYLINDER: u32 = 0x80000000u;

// 32 bytes (vrt_core::accel::GpuSphere), molecule frame
struct Sphere {
    center: vec3<f32>,
    radius: f32,
    color: u32,            // linear RGB, pack4x8unorm
    representation: u32,   // material = instance's first material + representation
    atom: u32,
    pad: u32,
};

// 48 bytes (vrt_core::accel::GpuCylinder): capped cylinder p0 -> p1, each half in its atom's colour
struct Cylinder {
    p0: vec3<f32>,
    radius: f32,
    p1: vec3<f32>,
    color0: u32,
    color1: u32,
    representation: u32,
    atom0: u32,
    atom1: u32,
};

// 48 bytes
struct Material {
    diffuse: vec4<f32>,   // rgb, opacity
    specular: vec4<f32>,  // rgb, shininess
    extra: vec4<f32>,
};

// 32 bytes
struct Light {
    pos_dir: vec4<f32>,   // w = 0: xyz = unit direction towards the light; w = 1: xyz = position
    color: vec4<f32>,     // rgb * intensity
};

// 208 bytes, indexed by scene volume instance
struct VolumeInfo {
    atlas_offset: vec4<f32>, // xyz: atlas texcoord of unit (0,0,0); w: first LUT entry (as f32)
    atlas_scale: vec4<f32>,  // xyz: atlas texcoord per unit; w: LUT coordinate scale (a)
    clamp_lo: vec4<f32>,     // xyz: lowest atlas texcoord (half a texel in); w: LUT coordinate offset (b)
    clamp_hi: vec4<f32>,     // xyz: highest atlas texcoord; w: 1 / reference length (world)
    dims: vec4<u32>,         // voxel dims; w: first macrocell of this instance
    mc_dims: vec4<u32>,      // macrocell grid dims; w: AO volume slot (NONE if none)
    step: vec4<f32>,         // x: world step, y: AO radius (unit space, per axis mean), z: unit length per world length, w: unused
    ao_offset: vec4<f32>,    // xyz: AO atlas texcoord of unit (0,0,0), w unused
    ao_scale: vec4<f32>,     // xyz: AO atlas texcoord per unit
    ao_lo: vec4<f32>,        // xyz: lowest AO atlas texcoord
    ao_hi: vec4<f32>,        // xyz: highest AO atlas texcoord
    iso_first: u32,          // first IsoLevel of this instance in `isos`
    iso_count: u32,          // number of isosurfaces (0: the plain march)
    dvr: u32,                // 1: the transfer function's volume is drawn; 0: only isosurfaces (zero LUT)
    lit: u32,                // 1: lit DVR (volume_lighting.wgsl)
    clip_first: u32,         // first clipping half-space in `clips`
    clip_count: u32,
    pad0: u32,
    pad1: u32,
};

// 16 bytes (layout::GpuIsoLevel): one isosurface of a volume instance.
struct IsoLevel {
    texel: f32,     // level in texel units (the atlas's normalised value)
    material: u32,  // index into `materials`
    pad0: u32,
    pad1: u32,
};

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
