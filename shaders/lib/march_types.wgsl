// The structs the volume march functions pass around (by value: naga 30's SPIR-V writer
// panics on pointers to struct members, gfx-rs/wgpu#6875): a sample, the pre-integration front
// carried between steps, a march's state, one volume's segment walk and one step of it.

struct Sample {
    rgb: vec3<f32>,
    sigma: f32,   // extinction per world length
};

// PREINT: the value at a step's front, carried over from the last step's back (taken at t).
struct StepFront {
    value: f32,
    t: f32,
};

struct StepSample {
    smp: Sample,
    // The front of a step that begins where this one ends.
    front: StepFront,
    // Volume reads taken.
    reads: u32,
};

struct StepDepth {
    tau: f32,
    front: StepFront,
};

struct MarchState {
    acc: vec4<f32>,
    seed: u32,
    samples: u32,
    // An isosurface crossing that stopped the march (iso_march.wgsl): its t (INF: none), where
    // the march continues behind it, its volume instance (VolumeInfo index; NONE: none) and
    // slot in volume_instances, its level (index into `isos`), and 1 when the ray leaves it
    // above the level (the march resuming there takes that side as known).
    iso_t: f32,
    iso_resume: f32,
    iso_vol: u32,
    iso_slot: u32,
    iso_level: u32,
    iso_side: u32,
};

// One volume's ray segment walked step by step on its grid (anchored at the segment's entry),
// skipping empty macrocells and, with the adaptive step, spanning several grid steps in a cell
// of low extinction, clipped to the grid point at or after the cell's exit so step ends stay on
// the grid. Shared by the primary march and shadow rays. (Passed by value: naga 30's SPIR-V
// writer panics on pointers to struct members, gfx-rs/wgpu#6875.)
struct SegmentWalk {
    uo: vec3<f32>,      // unit-space ray of the volume instance
    ud: vec3<f32>,
    anchor: f32,        // grid origin (world t)
    dt: f32,            // grid step (world)
    t_end: f32,         // end of the segment
    t: f32,             // the current step is [t, end)
    end: f32,
    cell_until: f32,    // t up to which the current macrocell is known to be occupied
    mult: f32,          // grid steps per step in the current cell
    cell_grid_end: f32, // first grid point at or after the current cell's exit
};

// One step of a segment walk as iso_step (lib/iso_march.wgsl) takes it: what to composite over
// [w.t, end), and the crossing that ends it, if any.
struct IsoStep {
    rgb: vec3<f32>,     // the sample's colour, coloured and shaded (before AO)
    ao: f32,            // its AO factor
    sigma: f32,         // its extinction per world length (0: nothing to composite)
    end: f32,           // the composited part is [w.t, end): the step, or up to the crossing
    above: u32,         // the level mask at the step's end
    front: StepFront,   // PREINT: the front of the next step
    reads: u32,         // volume reads taken
    hit: f32,           // the crossing's t (INF: none), where the march resumes behind it, its
    resume: f32,        // level (index into `isos`) and 1 when the ray leaves it above the level
    level: u32,
    side: u32,
};
