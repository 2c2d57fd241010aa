// Scene bindings shared by every pass: @group(0). A pass adds only its own @group(1).
#import "lib/scene_types.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> nodes: array<vec4<u32>>;        // CwBvhNode, 5 x vec4<u32> each
@group(0) @binding(2) var<storage, read> triangles: array<Triangle>;
@group(0) @binding(3) var<storage, read> tri_attrs: array<vec4<u32>>;    // oct normals n0, n1, n2; material
@group(0) @binding(4) var<storage, read> surface_instances: array<Instance>; // mesh instances, then molecule instances
@group(0) @binding(5) var<storage, read> volume_instances: array<Instance>;
@group(0) @binding(6) var<storage, read> materials: array<Material>;
@group(0) @binding(7) var<storage, read> lights: array<Light>;
@group(0) @binding(8) var<storage, read> volumes: array<VolumeInfo>;
@group(0) @binding(9) var<storage, read> luts: array<vec4<f32>>;         // rgb, extinction per reference length
@group(0) @binding(10) var atlas: texture_3d<f32>;
@group(0) @binding(11) var linear_clamp: sampler;
@group(0) @binding(12) var<storage, read> macrocells: array<u32>;        // 1 = occupied for that instance's TF
@group(0) @binding(13) var ao_atlas: texture_3d<f32>;                    // precomputed volume AO (1 = unoccluded)
@group(0) @binding(14) var<storage, read> spheres: array<Sphere>;
@group(0) @binding(15) var<storage, read> cylinders: array<Cylinder>;
@group(0) @binding(16) var<storage, read> prim_refs: array<u32>;         // molecule BLAS leaves: PRIM_CYLINDER | index, or a sphere index
@group(0) @binding(17) var<storage, read> isos: array<IsoLevel>;                  // isosurfaces of every volume instance (VolumeInfo.iso_first)
@group(0) @binding(18) var<storage, read> clips: array<vec4<f32>>;               // clipping half-spaces n.x + d >= 0 (world), VolumeInfo.clip_first
