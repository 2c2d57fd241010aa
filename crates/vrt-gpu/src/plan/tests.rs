//! The scene plan on the CPU, without a GPU: slots, sharing, levels, clipping, limits and diffs.

use glam::{Mat3, Mat4, Vec3};
use vrt_core::{ClipBox, ClipPlane, ControlPoint, Isosurface, Light, Scene, SceneClipPlane, TransferFunction, Volume, VoxelData, MAX_SCENE_CLIP_PLANES};

use super::clip::INSTANCE_CLIP_CAPACITY;
use super::diff::PrepareReason;
use super::*;
use crate::bricks::BrickMode;
use crate::jobs::LUT_SIZE;

/// An n^3 u8 ramp along x (values 0..=255 across the volume).
fn ramp(name: &str, n: u32) -> Volume {
    let mut d = Vec::with_capacity((n * n * n) as usize);
    for _z in 0..n {
        for _y in 0..n {
            for x in 0..n {
                d.push((x * 255 / (n - 1)) as u8);
            }
        }
    }
    Volume::new(name, [n; 3], VoxelData::U8(d), Vec3::ZERO, Mat3::IDENTITY, "test")
}

fn tf(alpha: f32) -> TransferFunction {
    TransferFunction::new(vec![
        ControlPoint { value: 0.0, rgba: [1.0, 0.5, 0.2, 0.0], albedo: None },
        ControlPoint { value: 255.0, rgba: [1.0, 0.5, 0.2, alpha], albedo: None },
    ])
}

/// Two volumes (8^3 and 12^3), one instance each, one light.
fn two_volumes() -> Scene {
    let mut s = Scene::default();
    s.add_volume(ramp("a", 8), Mat4::IDENTITY, tf(0.5));
    s.add_volume(ramp("b", 12), Mat4::from_translation(Vec3::X), tf(0.8));
    s.lights.push(Light::default_key());
    s
}

fn plan(s: &Scene) -> ScenePlan {
    ScenePlan::new(s, &Limits::default(), &StorageOptions::default()).unwrap()
}

#[test]
fn dense_volumes_stack_in_the_atlas_and_instances_get_their_own_luts_and_cells() {
    let p = plan(&two_volumes());
    let (a, b) = (p.atlas.slots[0].unwrap(), p.atlas.slots[1].unwrap());
    assert_eq!((a.z_offset, b.z_offset), (0, 8));
    assert_eq!(p.atlas.ext[0], [12, 12, 20], "the 8-bit atlas: the largest x and y, the summed z");
    assert!(a.bricks.is_none() && b.bricks.is_none());
    assert_eq!((p.states[0].lut_first, p.states[1].lut_first), (0, LUT_SIZE as u32));
    assert_eq!(p.lut_len, 2 * LUT_SIZE as u32);
    // 8^3 voxels: 1 macrocell; 12^3: 2^3 macrocells.
    assert_eq!((p.states[0].first_macrocell, p.states[1].first_macrocell, p.macrocells.cell_count), (0, 1, 9));
    assert_eq!(p.macrocells.per_volume, vec![Some(([1; 3], 0)), Some(([2; 3], 1))]);
    assert!(!p.states.iter().any(|s| s.shared));
    assert_eq!(p.lut_contents().len(), p.lut_len as usize);
    assert_eq!(p.classify_jobs().len(), 2);
}

#[test]
fn ao_and_light_grid_slots_are_stacked_only_where_asked() {
    let mut s = two_volumes();
    s.settings.ao.enabled = true;
    s.volume_instances[1].display.shadows = true;
    let p = plan(&s);
    assert_eq!(p.states[0].ao_slot, Some(AoSlot { z_offset: 0, dims: [8; 3] }));
    assert_eq!(p.states[1].ao_slot, Some(AoSlot { z_offset: 8, dims: [12; 3] }));
    assert_eq!(p.ao.stack, [12, 12, 20]);
    assert_eq!(p.states[0].shadow_slot, None);
    assert_eq!(p.states[1].shadow_slot, Some(ShadowSlot { z_offset: 0, dims: [12; 3], factor: 1 }));
    assert_eq!(p.shadow.stack, [12, 12, 12]);
    assert!(p.features.self_shadows && !p.features.iso_levels);
    // Without AO, no AO slot and a 1-texel placeholder atlas.
    let q = plan(&two_volumes());
    assert!(q.states.iter().all(|s| s.ao_slot.is_none()) && q.ao.stack == [1, 1, 1]);
}

#[test]
fn the_npot_limit_moves_grid_sizes_off_the_powers_of_two() {
    let mut s = two_volumes();
    s.settings.ao.enabled = true;
    let p = ScenePlan::new(&s, &Limits { npot_textures: true, ..Default::default() }, &StorageOptions::default()).unwrap();
    assert_eq!(p.ao.stack, [12, 12, 20]);
    assert!(p.ao.size.iter().all(|d| !d.is_power_of_two()), "{:?}", p.ao.size);
    assert!(p.atlas.ext[0].iter().all(|d| !d.is_power_of_two()), "{:?}", p.atlas.ext[0]);
}

#[test]
fn instances_share_a_lut_by_key_only_when_one_each_would_not_fit() {
    let mut s = Scene::default();
    let v = s.add_volume(ramp("a", 8), Mat4::IDENTITY, tf(0.5));
    for k in 1..4 {
        let mut vi = s.volume_instances[v].clone();
        vi.transform = Mat4::from_translation(Vec3::X * k as f32);
        vi.transfer = tf(if k == 3 { 0.9 } else { 0.5 });
        s.volume_instances.push(vi);
    }
    assert!(plan(&s).states.iter().all(|st| !st.shared), "room for four LUTs: none shared");
    // Room for three LUTs but not four: 0, 1 and 2 share one; 3 has its own.
    let limits = Limits { max_storage_buffer_binding_size: 3 * LUT_SIZE as u64 * 16, ..Default::default() };
    let p = ScenePlan::new(&s, &limits, &StorageOptions::default()).unwrap();
    let firsts: Vec<u32> = p.states.iter().map(|st| st.lut_first).collect();
    assert_eq!(firsts, vec![0, 0, 0, LUT_SIZE as u32]);
    assert_eq!(p.states.iter().map(|st| st.shared).collect::<Vec<_>>(), vec![true, true, true, false]);
    assert_eq!(p.classify_jobs().len(), 2, "each shared classification once");
    assert_eq!(LutKey::of(&s.volume_instances[0]), LutKey::of(&s.volume_instances[1]));
    assert_ne!(LutKey::of(&s.volume_instances[0]), LutKey::of(&s.volume_instances[3]));
    let mut iso = s.volume_instances[0].clone();
    iso.display.isosurfaces.push(Isosurface::new(100.0));
    assert_ne!(LutKey::of(&s.volume_instances[0]), LutKey::of(&iso), "levels are part of the key");
}

#[test]
fn isosurface_levels_are_in_texel_units_with_a_material_each() {
    let mut s = two_volumes();
    s.volume_instances[1].display.isosurfaces = vec![Isosurface::new(51.0), Isosurface::new(204.0)];
    let p = plan(&s);
    let st = &p.states[1];
    assert_eq!((p.states[0].iso_count, st.iso_first, st.iso_count), (0, 0, 2));
    let slot = st.slot.unwrap();
    for (l, want) in p.isos.iter().zip([51.0, 204.0]) {
        assert!((l.texel - (want - slot.value_min) / slot.value_range).abs() < 1e-6);
        assert!(l.texel > 0.0 && l.texel < 1.0, "{}", l.texel);
    }
    // No surface materials: the two isosurface materials only.
    assert_eq!((p.isos[0].material, p.isos[1].material, p.materials.len()), (0, 1, 2));
    assert!(p.features.iso && p.features.iso_levels);
}

#[test]
fn clipping_has_a_fixed_layout_of_scene_planes_then_instance_blocks() {
    let mut s = two_volumes();
    s.clip_planes = vec![
        SceneClipPlane { point: [0.0; 3], normal: [1.0, 0.0, 0.0], surfaces: false },
        SceneClipPlane { point: [0.0; 3], normal: [0.0, 1.0, 0.0], surfaces: true },
    ];
    s.volume_instances[1].display.clip_planes = vec![ClipPlane { point: [0.5; 3], normal: [0.0, 0.0, 1.0] }];
    s.volume_instances[1].display.clip_box = Some(ClipBox { min: [1.0; 3], max: [6.0; 3] });
    let p = plan(&s);
    assert_eq!((p.clips.scene_count, p.clips.surface_count), (2, 1));
    assert_eq!(p.clips.half_spaces[0], [0.0, 1.0, 0.0, 0.0], "planes that clip surfaces come first");
    assert_eq!(p.clips.half_spaces.len(), MAX_SCENE_CLIP_PLANES + 2 * INSTANCE_CLIP_CAPACITY);
    assert_eq!((p.states[0].clip_first, p.states[0].clip_count), (MAX_SCENE_CLIP_PLANES as u32, 0));
    assert_eq!((p.states[1].clip_first, p.states[1].clip_count), ((MAX_SCENE_CLIP_PLANES + INSTANCE_CLIP_CAPACITY) as u32, 7), "a plane and a box's six faces");
}

#[test]
fn limits_are_checked_with_errors_that_say_what_to_do() {
    let s = two_volumes();
    let small = Limits { max_texture_3d: 10, ..Default::default() };
    let never = StorageOptions { mode: BrickMode::Never, ..Default::default() };
    let e = ScenePlan::new(&s, &small, &never).unwrap_err().to_string();
    assert!(e.contains("12x12x12") && e.contains("largest 3D texture is 10") && e.contains("--bricks never"), "{e}");
    // Bricked on request: page tables instead of atlas slices.
    let p = ScenePlan::new(&s, &Limits::default(), &StorageOptions { mode: BrickMode::Always, ..Default::default() }).unwrap();
    assert!(p.atlas.slots.iter().all(|s| s.unwrap().bricks.is_some()) && p.features.bricks && p.atlas.brick_counts().1 == 2);
    // The AO volumes stack past the texture limit (the volumes in two atlases, 8-bit and 16-bit,
    // each within it).
    let mut ao = s.clone();
    let VoxelData::U8(d) = &ao.volumes[1].data else { unreachable!() };
    ao.volumes[1] = Volume::new("b16", [12; 3], VoxelData::U16(d.iter().map(|&x| x as u16 * 200).collect()), Vec3::ZERO, Mat3::IDENTITY, "test");
    ao.settings.ao.enabled = true;
    let e = ScenePlan::new(&ao, &Limits { max_texture_3d: 19, ..Default::default() }, &StorageOptions::default()).unwrap_err().to_string();
    assert!(e.contains("AO volumes stack to 20 slices"), "{e}");
    // LUTs over the binding limit (with sharing not helping: different transfer functions).
    let e = ScenePlan::new(&s, &Limits { max_storage_buffer_binding_size: LUT_SIZE as u64 * 16, ..Default::default() }, &StorageOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("transfer-function LUTs"), "{e}");
    // f32 precision without filterable 32-bit textures.
    let f32s = StorageOptions { precision: vrt_core::precision::Precision::F32, ..Default::default() };
    // (a 16-bit volume: u8 ones stay 8-bit, exactly)
    let e = ScenePlan::new(&ao, &Limits::default(), &f32s).unwrap_err().to_string();
    assert!(e.contains("FLOAT32_FILTERABLE"), "{e}");
}

#[test]
fn pre_integration_tables_fit_the_array_layers_or_say_why_not() {
    let mut s = two_volumes();
    s.settings.preintegrate = true;
    assert_eq!(plan(&s).preint.layers, 2);
    let p = ScenePlan::new(&s, &Limits { max_texture_array_layers: 1, ..Default::default() }, &StorageOptions::default()).unwrap();
    assert_eq!(p.preint.layers, 0);
    assert!(p.preint.unavailable.as_deref().is_some_and(|w| w.contains("2 transfer-function LUTs")), "{:?}", p.preint.unavailable);
    assert!(p.preint_allocated(), "asking again would not help");
}

#[test]
fn diff_yields_typed_changes_and_apply_makes_them_none() {
    let base = {
        let mut s = two_volumes();
        s.volume_instances[0].display.isosurfaces = vec![Isosurface::new(100.0)];
        s
    };
    // Data arrays are compared by identity: a clone is a new structure.
    assert_eq!(plan(&base).diff(&base.clone()).unwrap(), vec![Change::Prepare(PrepareReason::Structure)]);
    type Edit = Box<dyn Fn(&mut Scene)>;
    let cases: Vec<(&str, Edit, Vec<Change>)> = vec![
        ("transfer", Box::new(|s| s.volume_instances[1].transfer = tf(0.1)), vec![Change::Transfer(1)]),
        ("dvr off", Box::new(|s| s.volume_instances[1].display.dvr = false), vec![Change::Transfer(1)]),
        ("lit", Box::new(|s| s.volume_instances[1].display.lit = true), vec![Change::Display(1)]),
        ("level", Box::new(|s| s.volume_instances[0].display.isosurfaces[0].level = 150.0), vec![Change::Isosurfaces { reclassify: vec![0] }]),
        ("iso colour", Box::new(|s| s.volume_instances[0].display.isosurfaces[0].color = [1.0, 0.0, 0.0]), vec![Change::Isosurfaces { reclassify: vec![] }]),
        (
            "instance plane",
            Box::new(|s| s.volume_instances[1].display.clip_planes.push(ClipPlane { point: [0.0; 3], normal: [1.0, 0.0, 0.0] })),
            vec![Change::Clips { records: vec![1] }],
        ),
        (
            "scene plane",
            Box::new(|s| s.clip_planes.push(SceneClipPlane { point: [0.0; 3], normal: [1.0, 0.0, 0.0], surfaces: false })),
            vec![Change::Clips { records: vec![] }],
        ),
        ("light", Box::new(|s| s.lights[0] = Light::Point { position: Vec3::ONE, color: [1.0; 3], intensity: 2.0 }), vec![Change::Lights]),
        ("fewer lights", Box::new(|s| s.lights.clear()), vec![Change::Lights]),
        ("more lights", Box::new(|s| s.lights.push(Light::default_key())), vec![Change::Prepare(PrepareReason::Structure)]),
        (
            "a second level",
            Box::new(|s| s.volume_instances[0].display.isosurfaces.push(Isosurface::new(50.0))),
            vec![Change::Prepare(PrepareReason::Structure)],
        ),
        ("moved", Box::new(|s| s.volume_instances[0].transform = Mat4::from_translation(Vec3::Y)), vec![Change::Prepare(PrepareReason::Structure)]),
        ("self-shadowing on", Box::new(|s| s.volume_instances[0].display.shadows = true), vec![Change::Prepare(PrepareReason::Structure)]),
        ("AO on", Box::new(|s| s.settings.ao.enabled = true), vec![Change::Prepare(PrepareReason::Structure)]),
        (
            "two at once",
            Box::new(|s| {
                s.volume_instances[0].transfer = tf(0.2);
                s.volume_instances[1].display.lit = true;
            }),
            vec![Change::Transfer(0), Change::Display(1)],
        ),
    ];
    for (what, edit, want) in cases {
        let mut s = base.clone();
        let p = plan(&s);
        assert_eq!(p.diff(&s).unwrap(), vec![], "{what}: unchanged");
        edit(&mut s);
        let changes = p.diff(&s).unwrap();
        assert_eq!(changes, want, "{what}");
        if matches!(changes.first(), Some(Change::Prepare(_))) {
            continue;
        }
        let mut q = p.clone();
        for c in &changes {
            q.apply(&s, c);
        }
        assert_eq!(q.diff(&s).unwrap(), vec![], "{what}: applied, nothing is left");
        // What apply derived equals a fresh plan of the edited scene.
        let fresh = plan(&s);
        assert_eq!(q.isos, fresh.isos, "{what}");
        assert_eq!(q.clips, fresh.clips, "{what}");
        assert_eq!(q.lights, fresh.lights, "{what}");
        assert_eq!(q.features, fresh.features, "{what}");
        let infos = |p: &ScenePlan| p.infos.iter().map(|i| bytemuck::bytes_of(i).to_vec()).collect::<Vec<_>>();
        assert_eq!(infos(&q), infos(&fresh), "{what}: records");
    }
}

#[test]
fn invalid_edits_are_errors_not_changes() {
    let mut s = two_volumes();
    let p = plan(&s);
    s.volume_instances[0].display.isosurfaces = vec![Isosurface::new(1.0); vrt_core::display::MAX_ISO_LEVELS + 1];
    // More levels than before is a new structure (prepared again, which validates).
    assert_eq!(p.diff(&s).unwrap(), vec![Change::Prepare(PrepareReason::Structure)]);
    s.volume_instances[0].display.isosurfaces.clear();
    s.clip_planes.push(SceneClipPlane { point: [0.0; 3], normal: [0.0; 3], surfaces: false });
    let e = p.diff(&s).unwrap_err().to_string();
    assert!(e.contains("normal"), "{e}");
}

/// The path tracer's albedo LUTs: after every other LUT, one per transfer function whose points
/// give albedos (instances sharing a LUT share it too), its entries the albedo mix (own albedo,
/// weight of the volume's); the other LUTs and records stay as they were. Gaining albedos
/// prepares again (the buffer's layout moves); changing one is a transfer edit.
#[test]
fn albedo_luts_follow_every_other_lut() {
    use crate::layout::NONE;
    let mut s = two_volumes();
    let before = plan(&s);
    s.volume_instances[1].transfer.points[0].albedo = Some(0.25);
    assert_eq!(before.diff(&s).unwrap(), vec![Change::Prepare(PrepareReason::Structure)]);
    let p = plan(&s);
    let first = before.lut_len;
    assert_eq!(p.lut_len, first + LUT_SIZE as u32);
    assert_eq!((p.states[0].albedo_first, p.infos[0].pt_albedo_first, p.infos[1].pt_albedo_first), (NONE, NONE, first));
    let luts = p.lut_contents();
    assert_eq!(luts.len(), p.lut_len as usize);
    assert_eq!(&luts[..first as usize], &before.lut_contents()[..], "the other LUTs do not move");
    let albedo = &luts[first as usize..];
    // Point 0 (value 0) gives 0.25; point 1 (value 255) none: the volume's there.
    assert_eq!((albedo[0], albedo[LUT_SIZE - 1]), ([0.25, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]));
    let t = 512.0 / (LUT_SIZE - 1) as f32;
    assert!((albedo[512][0] - 0.25 * (1.0 - t)).abs() < 1e-6 && (albedo[512][1] - t).abs() < 1e-6, "{:?}", albedo[512]);
    let mut without = before.infos[1];
    without.pt_albedo_first = first;
    assert_eq!(bytemuck::bytes_of(&p.infos[1]), bytemuck::bytes_of(&without), "only the albedo LUT's index is new");
    // Another albedo value: a transfer edit, applied as a fresh plan would have it.
    s.volume_instances[1].transfer.points[0].albedo = Some(0.75);
    assert_eq!(p.diff(&s).unwrap(), vec![Change::Transfer(1)]);
    let mut q = p.clone();
    q.apply(&s, &Change::Transfer(1));
    assert_eq!(q.lut_contents(), plan(&s).lut_contents());
    // Two instances with albedos need four LUTs; with room for three they share theirs, the
    // albedo LUT too.
    let mut shared = Scene::default();
    let v = shared.add_volume(ramp("a", 8), Mat4::IDENTITY, s.volume_instances[1].transfer.clone());
    let mut vi = shared.volume_instances[v].clone();
    vi.transform = Mat4::from_translation(Vec3::X);
    shared.volume_instances.push(vi);
    assert!(plan(&shared).states.iter().all(|st| !st.shared), "room for four LUTs: none shared");
    let limits = Limits { max_storage_buffer_binding_size: 3 * LUT_SIZE as u64 * 16, ..Default::default() };
    let p = ScenePlan::new(&shared, &limits, &StorageOptions::default()).unwrap();
    assert!(p.states.iter().all(|st| st.shared && st.albedo_first == LUT_SIZE as u32), "{:?}", p.states.iter().map(|st| st.albedo_first).collect::<Vec<_>>());
    assert_eq!(p.lut_len, 2 * LUT_SIZE as u32);
}
