//! The job uniforms of the GPU passes and the constants both the scene plan and the passes use,
//! defined once here (the passes and [`crate::layout`]'s WGSL prelude import them; this module
//! imports nothing of the crate, so neither side depends on the other through it).

/// Entries per transfer-function LUT.
pub const LUT_SIZE: usize = 1024;
/// Macrocell edge in voxels.
pub const MACROCELL: u32 = 8;

/// Most lights whose shadows the light atlas holds (one 8-bit channel each); further lights
/// light the volume samples unshadowed.
pub const SHADOW_LIGHTS: usize = 4;
/// Most texels of one instance's light grid (128^3).
pub const LIGHT_GRID_TEXELS: u64 = 1 << 21;

/// Texels per side of a pre-integration table (`PREINT_TABLE_SIZE` in the shaders): one
/// texel per 4 of the 1024 LUT entries. It bounds only the colour's resolution (the opacity
/// comes from the prefix sums at the LUT's own resolution); 512 KiB a table.
pub const TABLE_SIZE: u32 = 256;
/// Pieces each table entry's segment is integrated in (exact optical depth per piece).
pub const SUBSTEPS: u32 = 64;
/// Most tables (LUTs) a scene holds (64 MiB); above it, or above the adapter's array-layer
/// limit, pre-integration is unavailable and the march keeps the midpoint rule.
pub const MAX_TABLES: u32 = 128;

vrt_core::gpu_struct! {
    /// One run of a macrocell pass over one volume (`minmax_main`) or one volume instance
    /// (`classify_main`).
    pub struct MacrocellJob as "MacrocellJob" {
        /// Volume dims in voxels.
        pub dims: [u32; 3],
        /// z offset of the volume in the atlas.
        pub atlas_z: u32,
        /// Macrocell grid dims.
        pub mc_dims: [u32; 3],
        /// First cell of this instance in `cells` (classification).
        pub first_cell: u32,
        /// Texel value to LUT coordinate: `lc = texel * lut_scale + lut_offset`.
        pub lut_scale: f32,
        pub lut_offset: f32,
        /// First entry of the instance's LUT in `luts`.
        pub lut_first: u32,
        /// Entries per LUT.
        pub lut_size: u32,
        /// Macrocell edge in voxels.
        pub macrocell_size: u32,
        /// First cell of this volume in `minmax`.
        pub first_minmax: u32,
        /// Isosurface levels in `iso_levels`.
        pub iso_count: u32,
        pub pad: u32,
        /// Isosurface levels in texel units (the first `iso_count`): a cell whose range holds
        /// one is classified dense, so it is never skipped and is marched at the base step.
        pub iso_levels: [[f32; 4]; 2],
    }
}

vrt_core::gpu_struct! {
    /// One volume instance's AO grid.
    pub struct AoJob as "AoJob" {
        /// AO grid dims.
        pub dims: [u32; 3],
        /// The volume instance.
        pub instance: u32,
        /// Row pitch of `ao_out` in u32 words.
        pub pitch_words: u32,
        pub pad0: u32,
        pub pad1: u32,
        pub pad2: u32,
    }
}

vrt_core::gpu_struct! {
    /// One volume instance's light grid.
    pub struct ShadowJob as "ShadowJob" {
        /// Light grid dims.
        pub dims: [u32; 3],
        /// The volume instance (index into `volumes`).
        pub instance: u32,
        /// Its box in `volume_instances` (TLAS order): the unit-to-world map.
        pub slot: u32,
        /// Row pitch of `shadow_out` in u32 words.
        pub pitch_words: u32,
        pub pad0: u32,
        pub pad1: u32,
    }
}

vrt_core::gpu_struct! {
    /// One ceiling frame: the camera rays and the volume's box.
    pub struct CeilingJob as "CeilingJob" {
        /// Camera position (world).
        pub eye: [f32; 3],
        pub width: u32,
        /// Half-width vector of the image plane at distance 1.
        pub cam_u: [f32; 3],
        pub height: u32,
        /// Half-height vector of the image plane at distance 1.
        pub cam_v: [f32; 3],
        /// 1: orthographic camera.
        pub orthographic: u32,
        /// Unit view direction.
        pub cam_w: [f32; 3],
        /// March step (world).
        pub dt: f32,
        /// Rows of the affine map from world to the volume's unit box.
        pub world_to_unit: [[f32; 4]; 3],
        /// Lowest texcoord sampled (half a texel in).
        pub clamp_lo: [f32; 3],
        /// Most samples per ray (a guard).
        pub max_steps: u32,
        /// Highest texcoord sampled (half a texel in).
        pub clamp_hi: [f32; 3],
        pub pad: u32,
    }
}

vrt_core::gpu_struct! {
    /// One table build: the LUT at `lut_first`.
    pub struct PreintJob as "PreintJob" {
        /// Table texels per side.
        pub size: u32,
        /// First entry of the LUT in `luts` (and `preint_sums`).
        pub lut_first: u32,
        /// Entries per LUT.
        pub lut_size: u32,
        /// Pieces per segment.
        pub substeps: u32,
        /// The segment length in reference lengths (the frame's step size).
        pub base_length: f32,
        /// Row pitch of `table_out` in u32 words.
        pub pitch_words: u32,
        pub pad0: u32,
        pub pad1: u32,
    }
}

vrt_core::gpu_struct! {
    /// The figure post pass over one target (`shaders/post_figure.wgsl`, `passes::figure`).
    pub struct FigureJob as "FigureJob" {
        /// Target size in pixels.
        pub size: [u32; 2],
        /// Outline width in rendered pixels (0: none).
        pub outline_width: u32,
        /// 1: orthographic camera (a pixel's world size does not grow with depth).
        pub ortho: u32,
        /// Outline colour, premultiplied (alpha 1).
        pub outline_color: [f32; 4],
        /// What the depth cue blends toward, premultiplied.
        pub cue_color: [f32; 4],
        /// Unit camera axes: right, up, view direction.
        pub cam_right: [f32; 3],
        /// World width of a pixel at view depth 1 (perspective) or everywhere (orthographic).
        pub pixel_x: f32,
        pub cam_up: [f32; 3],
        pub pixel_y: f32,
        pub cam_w: [f32; 3],
        /// Depth jump of a silhouette, world units.
        pub depth_jump: f32,
        /// The scene's view-depth range.
        pub near: f32,
        pub far: f32,
        /// Depth cue start and end, fractions of the scene depth.
        pub cue_start: f32,
        pub cue_end: f32,
        /// 1: depth cue on.
        pub depth_cue: u32,
        /// 1: creases outlined too, where neighbouring normals' dot product is below `crease_cos`.
        pub creases: u32,
        pub crease_cos: f32,
        pub pad0: u32,
    }
}

vrt_core::gpu_struct! {
    /// One denoiser dispatch (`job` in shaders/denoise.wgsl).
    pub struct DenoiseJob as "DenoiseJob" {
        pub width: u32,
        pub height: u32,
        /// Tap spacing of this a-trous pass (2^i).
        pub step: u32,
        /// Samples averaged into each pixel's mean.
        pub samples: u32,
        pub sigma_color: f32,
        pub sigma_normal: f32,
        pub sigma_depth: f32,
        pub pad: u32,
    }
}

vrt_core::gpu_struct! {
    /// The path-tracing pass's parameters for one dispatch (`params` in `shaders/path_trace.wgsl`).
    pub struct PathParams as "PathParams" {
        /// Samples per pixel accumulated before this dispatch (the first sample index).
        pub sample_base: u32,
        /// Samples per pixel this dispatch adds.
        pub samples: u32,
        pub seed: u32,
        /// Most scattering vertices of a path.
        pub max_bounces: u32,
        /// Vertices after which Russian roulette may end a path.
        pub rr_start: u32,
        /// `PT_MODE_PATHS` or `PT_MODE_MEDIA`.
        pub mode: u32,
        /// `PT_FLAG_*` bits.
        pub flags: u32,
        /// Factor on every macrocell majorant (1; > 1 makes the majorants loose, for tests:
        /// delta and ratio tracking stay unbiased with any majorant at least the extinction).
        pub majorant_scale: f32,
        /// Single-scattering albedo of the media (times the transfer function's colour).
        pub albedo: f32,
        /// Henyey-Greenstein asymmetry of the media.
        pub g: f32,
        /// Thin-lens radius (world; 0: pinhole).
        pub aperture: f32,
        /// Distance of the plane in focus along the view direction.
        pub focus: f32,
    }
}

/// `EnvParams::kind`: no environment (black).
pub const ENV_KIND_NONE: u32 = 0;
/// `EnvParams::kind`: constant radiance `constant`.
pub const ENV_KIND_CONSTANT: u32 = 1;
/// `EnvParams::kind`: an equirectangular map.
pub const ENV_KIND_MAP: u32 = 2;

vrt_core::gpu_struct! {
    /// The environment uniform (`env_params` in shaders/lib/pt_env.wgsl).
    pub struct EnvParams as "EnvParams" {
        /// `ENV_KIND_CONSTANT`: the radiance (colour times intensity).
        pub constant: [f32; 3],
        /// `ENV_KIND_*`.
        pub kind: u32,
        /// Map: scale of its texels.
        pub intensity: f32,
        /// Map: radians about +Y (added to the image's azimuth).
        pub rotation: f32,
        /// Map size in texels (1 x 1 without a map).
        pub width: u32,
        pub height: u32,
    }
}
