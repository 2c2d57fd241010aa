//! Every struct the shaders share with the CPU has one definition (Rust, through
//! `vrt_core::gpu_struct!`) and a generated WGSL declaration. This test compiles the shaders with
//! naga and checks every member's offset and size against the Rust layout, and shows that the
//! check catches a moved Rust field and a renamed WGSL member.

use vrt_core::gpu_layout::GpuStruct;
use vrt_gpu::layout::{check_against_wgsl, shared_structs};
use vrt_gpu::shader::{compose, validate, ENTRY_FILES};

#[test]
fn every_shared_struct_has_the_rust_layout_in_every_shader() {
    for entry in ENTRY_FILES.iter().filter(|e| **e != "trivial.wgsl") {
        let module = validate(&compose(entry).unwrap()).unwrap_or_else(|e| panic!("{entry}: {e}"));
        // Each entry declares every shared struct (gen/shared.wgsl is imported by all of them).
        if let Err(errors) = check_against_wgsl(&module, &shared_structs()) {
            panic!("{entry}:\n{}", errors.join("\n"));
        }
    }
}

#[test]
fn the_scene_bindings_are_declared_once_each_in_binding_order() {
    let module = validate(&compose("primary.wgsl").unwrap()).unwrap();
    for (i, b) in vrt_gpu::scene_gpu::bindings::SCENE_BINDINGS.iter().enumerate() {
        let var = module.global_variables.iter().find(|(_, g)| g.name.as_deref() == Some(b.name)).unwrap_or_else(|| panic!("{} not declared", b.name)).1;
        let rb = var.binding.as_ref().expect("a binding");
        assert_eq!((rb.group, rb.binding), (0, i as u32), "{}", b.name);
    }
}

vrt_core::gpu_struct! {
    /// A struct whose second field was moved behind a vec3 (Rust packs it at 12, WGSL aligns it to 16).
    struct Moved as "Moved" {
        a: [f32; 3],
        b: [f32; 3],
        c: f32,
        d: f32,
    }
}

fn module_of(wgsl: &str) -> naga::Module {
    naga::front::wgsl::parse_str(wgsl).unwrap()
}

#[test]
fn a_moved_rust_field_is_caught() {
    let wgsl = format!("{}\n@group(0) @binding(0) var<storage, read> m: array<Moved>;\n", Moved::wgsl());
    let errors = check_against_wgsl(&module_of(&wgsl), &[(Moved::WGSL_NAME, Moved::members(), std::mem::size_of::<Moved>())]).unwrap_err();
    assert!(errors.iter().any(|e| e.contains("member b at offset 16") && e.contains("Rust field b at offset 12")), "{errors:?}");
}

#[test]
fn a_renamed_wgsl_member_is_caught() {
    use vrt_gpu::layout::GpuLight;
    let renamed = GpuLight::wgsl().replace("position:", "pos_dir:");
    let errors = check_against_wgsl(&module_of(&renamed), &[(GpuLight::WGSL_NAME, GpuLight::members(), std::mem::size_of::<GpuLight>())]).unwrap_err();
    assert!(errors.iter().any(|e| e.contains("WGSL member pos_dir") && e.contains("Rust field position")), "{errors:?}");
    // And the unmodified declaration passes.
    check_against_wgsl(&module_of(&GpuLight::wgsl()), &[(GpuLight::WGSL_NAME, GpuLight::members(), std::mem::size_of::<GpuLight>())]).unwrap();
}
