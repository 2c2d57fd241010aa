// Scene bindings shared by every pass: @group(0), declared from SCENE_BINDINGS in
// crates/vrt-gpu/src/scene_gpu/bindings.rs (the generated gen/scene_bindings.wgsl).
// A pass adds only its own @group(1).
#import "lib/scene_types.wgsl"
#import "gen/scene_bindings.wgsl"
