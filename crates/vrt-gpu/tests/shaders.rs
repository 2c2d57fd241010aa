//! Every WGSL entry file composes and validates with naga; the shader folder is really there
//! (a missing folder or an empty list fails instead of passing silently).

use vrt_gpu::shader::{compose, compose_from, validate, ENTRY_FILES, SHADER_FILES};

#[test]
fn shader_folder_matches_the_embedded_list() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../shaders");
    let mut on_disk = Vec::new();
    for sub in ["", "lib/"] {
        for e in std::fs::read_dir(format!("{dir}/{sub}")).expect("shaders/ folder exists") {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "wgsl") {
                on_disk.push(format!("{sub}{}", p.file_name().unwrap().to_string_lossy()));
            }
        }
    }
    assert!(on_disk.len() >= 5, "found only {} shader files in {dir}", on_disk.len());
    for f in &on_disk {
        assert!(SHADER_FILES.iter().any(|(p, _)| p == f), "shaders/{f} is not embedded in SHADER_FILES");
    }
    assert!(!ENTRY_FILES.is_empty());
}

#[test]
fn every_entry_point_validates() {
    for entry in ENTRY_FILES {
        let c = compose(entry).unwrap_or_else(|e| panic!("{entry}: {e}"));
        if let Err(e) = validate(&c) {
            panic!("{entry} failed naga validation:\n{e}");
        }
    }
}

#[test]
fn errors_name_the_original_file_and_line() {
    let files: &[(&str, &str)] = &[("main.wgsl", "#import \"lib/a.wgsl\"\nfn main() {}\n"), ("lib/a.wgsl", "fn ok() {}\nfn bad() -> u32 { return 1.5; }\n")];
    let c = compose_from("main.wgsl", files).unwrap();
    let e = validate(&c).expect_err("the type error must be reported").to_string();
    assert!(e.contains("shaders/lib/a.wgsl:2"), "error should point at shaders/lib/a.wgsl:2, got: {e}");
}

#[test]
fn imports_are_included_once_and_missing_ones_are_errors() {
    let files: &[(&str, &str)] = &[("m.wgsl", "#import \"a.wgsl\"\n#import \"a.wgsl\"\nfn main() {}\n"), ("a.wgsl", "const A: u32 = 1u;\n")];
    let c = compose_from("m.wgsl", files).unwrap();
    assert_eq!(c.source.matches("const A").count(), 1);
    validate(&c).unwrap();
    let missing: &[(&str, &str)] = &[("m.wgsl", "#import \"nope.wgsl\"\n")];
    assert!(compose_from("m.wgsl", missing).is_err());
    let cyc: &[(&str, &str)] = &[("a.wgsl", "#import \"b.wgsl\"\n"), ("b.wgsl", "#import \"a.wgsl\"\n")];
    assert!(compose_from("a.wgsl", cyc).is_err());
}

/// naga's SPIR-V writer (what wgpu uses on Vulkan) must accept every entry point: it has
/// internal panics that validation does not catch, so they are caught here without a GPU.
#[test]
fn every_entry_point_compiles_to_spirv() {
    for entry in ENTRY_FILES {
        let c = compose(entry).unwrap();
        let module = validate(&c).unwrap();
        let info = naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all()).validate(&module).unwrap();
        let opts = naga::back::spv::Options::default();
        // Every specialisation the renderer may create (override constants, as wgpu resolves
        // them at pipeline creation); shaders without overrides have the one.
        let variants: Vec<Vec<(&str, f64)>> = if *entry == "primary.wgsl" {
            use vrt_gpu::passes::primary::Specialisation;
            (0..Specialisation::COUNT).map(|k| Specialisation::from_index(k).constants()).collect()
        } else {
            vec![vec![]]
        };
        for constants in variants {
            let pc: naga::back::PipelineConstants = constants.iter().map(|(k, v)| (k.to_string(), *v)).collect();
            let (m, i) = naga::back::pipeline_constants::process_overrides(&module, &info, None, &pc).unwrap_or_else(|e| panic!("{entry} {constants:?}: {e}"));
            let r = std::panic::catch_unwind(|| naga::back::spv::write_vec(&m, &i, &opts, None));
            check_spirv(entry, &c, &module, r);
        }
    }
}

fn check_spirv(entry: &str, c: &vrt_gpu::shader::Composed, module: &naga::Module, r: std::thread::Result<Result<Vec<u32>, naga::back::spv::Error>>) {
    match r {
        Ok(Ok(words)) => assert!(words.len() > 100, "{entry}: SPIR-V too short"),
        Ok(Err(e)) => panic!("{entry}: SPIR-V error {e}"),
        Err(_) => {
            // Find the function whose expression the writer choked on, to name it.
            for (_, f) in module.functions.iter() {
                eprintln!("function {:?}: {} expressions", f.name, f.expressions.len());
                if let Some((h, e)) = f.expressions.iter().nth(256) {
                    eprintln!("   expression {h:?} = {e:?}; span {:?}", f.expressions.get_span(h).location(&c.source));
                }
            }
            panic!("{entry}: naga's SPIR-V writer panicked");
        }
    }
}
