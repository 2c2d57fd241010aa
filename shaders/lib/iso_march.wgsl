// Isosurfaces found by the volume march (imported by volume_functions.wgsl; uses its walk).
//
// A volume instance with isosurfaces is marched on the same step grid as DVR, but the value is
// also read at every step end: a level is crossed where the field minus the level changes sign
// between two consecutive step ends (tracked as a bit mask of "at or above level k"). The crossing
// is then refined on the exact trilinear field, interpolated here from the eight texels with f32
// weights (the texture unit's weights have only ~8 bits), to ASO_TOL voxels by Illinois regula
// falsi, and the march returns the hit to the main loop, which shades it like a triangle and
// continues the march behind it. The macrocell classification stores every cell whose value
// range holds a level as dense (ISO_CELL_SIGMA): such a cell is never skipped and always marched
// at the base step, so skipping and the adaptive step never change the surface.
// What the march can miss: two crossings of one level between consecutive step ends (a feature
// thinner than one step, `step_size` voxels, where the field dips through the level and back);
// a surface thicker than a step is always found.

// Bracket width at which a crossing counts as found, in voxels (the error of the hit point is
// at most this, along the ray).
const ISO_TOL: f32 = 5.0e-4;
// Shadow rays ignore crossings closer than this to their origin (voxels): the surface they leave.
const ISO_SHADOW_START: f32 = 0.25;


// Trilinear interpolation with f32 weights from the eight texels around unit position u, with
// the sampler's addressing (texel centres at (i + 0.5) / dims, clamped to the edge texels).
fn volume_value_exact(vi: VolumeInfo, u: vec3<f32>) -> f32 {
    let dims = vec3<f32>(vi.dims);
    let p = clamp(u * dims - 0.5, vec3<f32>(0.0), dims - 1.0);
    let top = vec3<i32>(vi.dims) - vec3<i32>(1);
    let i0 = min(vec3<i32>(floor(p)), top);
    let f = p - vec3<f32>(i0);
    let i1 = min(i0 + vec3<i32>(1), top);
    var base = vec3<i32>(0);
    if HAS_BRICKS && (vi.atlas16 & ATLAS_BRICKED) != 0u {
        // The brick holding i0; its slot also holds i0 + 1 (the apron).
        let bs = i32(vi.brick_size);
        let b = min(i0 / bs, vec3<i32>(vi.brick_dims) - vec3<i32>(1));
        let page = brick_page(vi, vec3<u32>(b));
        if (page & PAGE_CONSTANT) != 0u {
            return page_constant(page);
        }
        base = vec3<i32>(pool_origin(vi, page)) - b * bs;
    } else {
        base = vec3<i32>(round(vi.atlas_offset * vec3<f32>(atlas_dims(vi.atlas16))));
    }
    let a = base + i0;
    let b = base + i1;
    let c000 = atlas_load(vi.atlas16, vec3<i32>(a.x, a.y, a.z));
    let c100 = atlas_load(vi.atlas16, vec3<i32>(b.x, a.y, a.z));
    let c010 = atlas_load(vi.atlas16, vec3<i32>(a.x, b.y, a.z));
    let c110 = atlas_load(vi.atlas16, vec3<i32>(b.x, b.y, a.z));
    let c001 = atlas_load(vi.atlas16, vec3<i32>(a.x, a.y, b.z));
    let c101 = atlas_load(vi.atlas16, vec3<i32>(b.x, a.y, b.z));
    let c011 = atlas_load(vi.atlas16, vec3<i32>(a.x, b.y, b.z));
    let c111 = atlas_load(vi.atlas16, vec3<i32>(b.x, b.y, b.z));
    let x00 = mix(c000, c100, f.x);
    let x10 = mix(c010, c110, f.x);
    let x01 = mix(c001, c101, f.x);
    let x11 = mix(c011, c111, f.x);
    return mix(mix(x00, x10, f.y), mix(x01, x11, f.y), f.z);
}

// Bit k set when texel value v is at or above the instance's level k.
fn iso_above(vi: VolumeInfo, v: f32) -> u32 {
    var m = 0u;
    for (var k = 0u; k < vi.iso_count; k++) {
        if v >= isos[vi.iso_first + k].texel {
            m |= 1u << k;
        }
    }
    return m;
}

// The crossing of `level` (texel units) in [t0, t1] of the unit-space ray (uo, ud), refined on
// the exact trilinear field until the bracket is at most `tol` (world t): (t of the crossing,
// the bracket's far end, which lies beyond the crossing on the exact field).
fn iso_refine(vi: VolumeInfo, uo: vec3<f32>, ud: vec3<f32>, level: f32, t0: f32, t1: f32, tol: f32) -> vec2<f32> {
    var a = t0;
    var b = t1;
    var fa = volume_value_exact(vi, uo + ud * a) - level;
    var fb = volume_value_exact(vi, uo + ud * b) - level;
    if (fa >= 0.0) == (fb >= 0.0) {
        // The texture unit saw a crossing that the exact field does not have (its weights are
        // coarser): the end nearer the level.
        return vec2<f32>(select(b, a, abs(fa) < abs(fb)), b);
    }
    var last = 0u; // which end moved last: 1 = a, 2 = b (Illinois: halve the other end's value)
    for (var i = 0u; i < 40u; i++) {
        if b - a <= tol {
            break;
        }
        var m = (a * fb - b * fa) / (fb - fa);
        if !(m > a && m < b) {
            m = 0.5 * (a + b);
        }
        let fm = volume_value_exact(vi, uo + ud * m) - level;
        if (fm >= 0.0) == (fa >= 0.0) {
            a = m;
            fa = fm;
            if last == 1u {
                fb *= 0.5;
            }
            last = 1u;
        } else {
            b = m;
            fb = fm;
            if last == 2u {
                fa *= 0.5;
            }
            last = 2u;
        }
    }
    return vec2<f32>(0.5 * (a + b), b);
}

// Opacity of isosurface `k` (index into `isos`), as triangles see it (1 with transparency off).
fn iso_opacity(k: u32) -> f32 {
    return select(1.0, materials[isos[k].material].opacity, (frame.flags & FLAG_TRANSPARENCY) != 0u);
}

// march_one for an instance with isosurfaces, lit DVR, self-shadowing or colour by a second
// volume: the same walk and DVR composite, plus the crossing test at step ends, the colouring
// and the shading of samples. Stops at the first crossing with
// st.iso_* set (st.iso_t < INF).
fn march_one_iso(st_in: MarchState, iv: Interval, wo: vec3<f32>, wd: vec3<f32>, a: f32, b: f32) -> MarchState {
    var st = st_in;
    let term = frame.early_termination;
    let vi = volumes[iv.vol];
    let dvr = vi.dvr != 0u;
    // Lit DVR or self-shadowing: the samples are shaded (shade_sample).
    let shade = vi.lit != 0u || vi.shadow_slot != NONE;
    let colored = vi.color_on != 0u;
    let has_iso = HAS_ISO_LEVELS && vi.iso_count > 0u;
    let inst = volume_instances[iv.slot];
    let tol = ISO_TOL / vi.inv_reference_length;
    var w = walk_begin(vi, iv, wo, wd, a, b);
    var samples = 0u;
    var prev_end = -INF;
    var above = 0u;
    var front = StepFront(0.0, -INF);
    loop {
        if st.acc.a >= term {
            break;
        }
        w = walk_next(vi, w);
        if w.t >= w.t_end {
            break;
        }
        if has_iso && w.t != prev_end {
            // A fresh start (the segment's first step, or after skipped cells).
            above = iso_above(vi, volume_texel(vi, w.uo + w.ud * w.t));
            samples += 1u;
            if st.iso_vol == iv.vol {
                // Resuming behind a crossing of this instance: that level's side is known.
                let bit = 1u << (st.iso_level - vi.iso_first);
                above = (above & ~bit) | select(0u, bit, st.iso_side != 0u);
            }
        }
        st.iso_vol = NONE;
        var above_end = 0u;
        if has_iso {
            above_end = iso_above(vi, volume_texel(vi, w.uo + w.ud * w.end));
            samples += 1u;
        }
        let changed = above ^ above_end;
        if HAS_ISO_LEVELS && changed != 0u {
            // The earliest crossing among the levels crossed in this step.
            var best = vec2<f32>(INF, INF);
            var best_k = 0u;
            for (var k = 0u; k < vi.iso_count; k++) {
                if (changed & (1u << k)) != 0u {
                    let r = iso_refine(vi, w.uo, w.ud, isos[vi.iso_first + k].texel, w.t, w.end, tol);
                    if r.x < best.x {
                        best = r;
                        best_k = k;
                    }
                }
            }
            if dvr && best.x > w.t {
                // The volume in front of the surface, [w.t, crossing).
                let tm = 0.5 * (w.t + best.x);
                let p = w.uo + w.ud * tm;
                // (The march resumes behind the surface, so the front is not carried on.)
                let ss = step_sample(vi, w.uo, w.ud, w.t, best.x, front);
                let smp = ss.smp;
                samples += ss.reads;
                if smp.sigma > 0.0 {
                    var rgb = smp.rgb;
                    if colored {
                        rgb = color_by_volume(vi, p, rgb);
                    }
                    if shade {
                        rgb = shade_sample(vi, inst, p, rgb, wo + wd * tm, wd);
                    }
                    let ao = volume_ao(iv.vol, vi, p, pcg(st.seed + (st.samples + samples) * 7919u));
                    let alpha = 1.0 - exp(-smp.sigma * (best.x - w.t));
                    st.acc = over(st.acc, vec4<f32>(rgb * (alpha * ao), alpha));
                }
            }
            st.iso_t = best.x;
            st.iso_resume = best.y;
            st.iso_vol = iv.vol;
            st.iso_slot = iv.slot;
            st.iso_level = vi.iso_first + best_k;
            st.iso_side = (above_end >> best_k) & 1u;
            break;
        }
        if dvr {
            let tm = 0.5 * (w.t + w.end);
            let p = w.uo + w.ud * tm;
            let ss = step_sample(vi, w.uo, w.ud, w.t, w.end, front);
            let smp = ss.smp;
            front = ss.front;
            samples += ss.reads;
            if smp.sigma > 0.0 {
                var rgb = smp.rgb;
                if colored {
                    rgb = color_by_volume(vi, p, rgb);
                }
                if shade {
                    rgb = shade_sample(vi, inst, p, rgb, wo + wd * tm, wd);
                }
                let ao = volume_ao(iv.vol, vi, p, pcg(st.seed + (st.samples + samples) * 7919u));
                let alpha = 1.0 - exp(-smp.sigma * (w.end - w.t));
                st.acc = over(st.acc, vec4<f32>(rgb * (alpha * ao), alpha));
            }
        }
        above = above_end;
        prev_end = w.end;
        w.t = w.end;
    }
    st.samples += samples;
    return st;
}

// interval_optical_depth for an instance with isosurfaces: each crossing of a level adds the
// optical depth of its opacity (-ln(1 - opacity)), beyond ISO_SHADOW_START voxels of the origin.
fn interval_optical_depth_iso(iv: Interval, wo: vec3<f32>, wd: vec3<f32>, a: f32, b: f32) -> f32 {
    let vi = volumes[iv.vol];
    let dvr = vi.dvr != 0u;
    // Measured from the shadow ray's origin (t = 0), also in a later list window (a > 0).
    let t_min = ISO_SHADOW_START / vi.inv_reference_length;
    var w = walk_begin(vi, iv, wo, wd, a, b);
    var tau = 0.0;
    var prev_end = -INF;
    var above = 0u;
    loop {
        if tau > SHADOW_OPAQUE_DEPTH {
            break;
        }
        w = walk_next(vi, w);
        if w.t >= w.t_end {
            break;
        }
        if w.t != prev_end || w.t < t_min {
            above = iso_above(vi, volume_texel(vi, w.uo + w.ud * max(w.t, min(t_min, w.t_end))));
        }
        let above_end = iso_above(vi, volume_texel(vi, w.uo + w.ud * w.end));
        let changed = above ^ above_end;
        if changed != 0u && w.end > t_min {
            for (var k = 0u; k < vi.iso_count; k++) {
                if (changed & (1u << k)) != 0u {
                    tau += 0.0 - log(max(1.0 - iso_opacity(vi.iso_first + k), 1e-6));
                }
            }
        }
        if dvr {
            // (Both ends read every step, as the front is not carried here.)
            tau += step_depth(vi, w.uo, w.ud, w.t, w.end, StepFront(0.0, -INF)).tau;
        }
        above = above_end;
        prev_end = w.end;
        w.t = w.end;
    }
    return tau;
}

// World-space gradient direction of the field (towards higher values) at unit position u of a
// volume instance, by central differences one voxel apart (the per-cell interpolation error
// cancels to first order at that spacing). Zero where the field is flat.
fn iso_gradient(vi: VolumeInfo, inst: Instance, u: vec3<f32>) -> vec3<f32> {
    let dims = vec3<f32>(vi.dims);
    let d = 1.0 / dims;
    let gx = volume_texel(vi, u + vec3<f32>(d.x, 0.0, 0.0)) - volume_texel(vi, u - vec3<f32>(d.x, 0.0, 0.0));
    let gy = volume_texel(vi, u + vec3<f32>(0.0, d.y, 0.0)) - volume_texel(vi, u - vec3<f32>(0.0, d.y, 0.0));
    let gz = volume_texel(vi, u + vec3<f32>(0.0, 0.0, d.z)) - volume_texel(vi, u - vec3<f32>(0.0, 0.0, d.z));
    let g = vec3<f32>(gx, gy, gz) * (0.5 * dims);
    // Unit-space gradient to world: transpose(W2O) * g.
    return inst.world_to_object[0].xyz * g.x + inst.world_to_object[1].xyz * g.y + inst.world_to_object[2].xyz * g.z;
}
