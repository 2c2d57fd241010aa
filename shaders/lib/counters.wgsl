// Work counters of one invocation: adapter-independent measures of what a frame costs (`vrt
// bench --counters`, the counter gate `tests/counters_gate.rs`). Private variables start at zero
// in every invocation; primary.wgsl sums them in workgroup memory and adds them to the target's
// statistics once per workgroup. Other passes (AO volume, light atlas) count too but never read
// them.
//
// bvh_nodes:     BVH nodes whose children were tested (both top levels, every BLAS, the
//                volume-box tree), by primary, shadow and AO rays alike.
// prims_tested:  surface primitives (triangles, spheres, cylinders) intersected.
// texel_reads:   trilinear volume reads (every volume_texel: march steps, shadow-ray steps,
//                gradients, AO marched per sample; not the refinement's texel loads).
// table_reads:   lookups of precomputed tables: transfer-function LUT entries (a pair each),
//                pre-integration sums and table fetches, AO-volume and light-atlas fetches.
// shadow_steps:  optical-depth steps of shadow rays through volumes (step_depth: surface shadow
//                rays and self-shadowing rays).
var<private> bvh_nodes: u32;
var<private> prims_tested: u32;
var<private> texel_reads: u32;
var<private> table_reads: u32;
var<private> shadow_steps: u32;
