//! The WGSL library (`shaders/lib/`) has no hidden circles: every library file composes and
//! validates with naga on its own, with only the imports it declares (and theirs); every name it
//! uses from another file comes from a file it imports itself (not one that happens to be
//! included earlier by an entry file); every import it declares is used; and the import graph has
//! no cycle (the composer includes each file once, so a cycle would compose without complaint).

use std::collections::{BTreeMap, BTreeSet};

use vrt_gpu::shader::{all_files, compose_from, validate, ENTRY_FILES, SHADER_FILES};
use vrt_gpu::FrameBlock;

fn library_files() -> Vec<(&'static str, &'static str)> {
    let lib: Vec<_> = SHADER_FILES.iter().copied().filter(|(p, _)| p.starts_with("lib/")).collect();
    assert!(lib.len() >= 10, "found only {} library files in SHADER_FILES", lib.len());
    assert!(lib.iter().all(|(p, _)| !ENTRY_FILES.contains(p)));
    lib
}

fn imports(text: &str) -> Vec<String> {
    text.lines().filter_map(|l| l.trim().strip_prefix("#import")).map(|r| r.trim().trim_matches('"').trim_end_matches(';').to_string()).collect()
}

/// The text without comments and import lines.
fn code(text: &str) -> String {
    text.lines().filter(|l| !l.trim().starts_with("#import")).map(|l| l.split("//").next().unwrap_or("")).collect::<Vec<_>>().join("\n")
}

/// Names declared at module scope: `fn`, `struct`, `const`, `override`, `var` (attributes first).
fn declared(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for line in code(text).lines() {
        if line.starts_with(char::is_whitespace) {
            continue;
        }
        let mut words = line.split_whitespace().skip_while(|w| w.starts_with('@'));
        let Some(kw) = words.next() else { continue };
        if !["fn", "struct", "const", "override"].contains(&kw) && !kw.starts_with("var") {
            continue;
        }
        // `var<storage, read> name` splits the address space over two words.
        let name = if kw.starts_with("var<") && !kw.ends_with('>') { words.nth(1) } else { words.next() };
        if let Some(n) = name {
            let n: String = n.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
            if !n.is_empty() {
                out.insert(n);
            }
        }
    }
    out
}

/// Identifiers the code uses (not member accesses after `.`, nor names declared as `name: type`).
fn used(text: &str) -> BTreeSet<String> {
    let c = code(text);
    let b = c.as_bytes();
    let mut out = BTreeSet::new();
    let mut i = 0;
    while i < b.len() {
        if b[i].is_ascii_alphabetic() || b[i] == b'_' {
            let s = i;
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                i += 1;
            }
            let member = s > 0 && b[s - 1] == b'.';
            // `name: type` declares a member, parameter or variable.
            let mut j = i;
            while j < b.len() && b[j] == b' ' {
                j += 1;
            }
            let declaration = j < b.len() && b[j] == b':';
            if !member && !declaration {
                out.insert(c[s..i].to_string());
            }
        } else {
            i += 1;
        }
    }
    out
}

#[test]
fn every_library_file_composes_and_validates_alone() {
    let files = all_files(FrameBlock::UniformBuffer);
    for (path, _) in library_files() {
        let c = compose_from(path, &files).unwrap_or_else(|e| panic!("shaders/{path} alone: {e}"));
        if let Err(e) = validate(&c) {
            panic!("shaders/{path} composed alone (with only its own imports) fails naga validation:\n{e}");
        }
    }
}

#[test]
fn library_imports_are_what_each_file_uses_and_have_no_cycle() {
    let files = all_files(FrameBlock::UniformBuffer);
    let text = |p: &str| files.iter().find(|(q, _)| *q == p).map(|(_, t)| *t).unwrap_or_else(|| panic!("no shader file {p}"));
    // Who declares each name; the generated files' names count as declared by the library file
    // that imports them (lib/scene_types.wgsl, lib/scene_bindings.wgsl, which also passes on
    // scene_types: it is the scene's one umbrella).
    let mut provides: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (path, t) in library_files() {
        let mut names = declared(t);
        for g in imports(t).iter().filter(|i| i.starts_with("gen/")) {
            names.extend(declared(text(g)));
        }
        if path == "lib/scene_bindings.wgsl" {
            names.extend(declared(text("gen/shared.wgsl")));
            names.extend(declared(text("lib/scene_types.wgsl")));
        }
        provides.insert(path.to_string(), names);
    }
    assert!(provides["lib/volume_functions.wgsl"].contains("walk_next"), "the declaration parser finds functions");
    assert!(provides["lib/scene_bindings.wgsl"].contains("frame"), "the declaration parser finds bindings");
    assert!(provides["lib/march_types.wgsl"].contains("MarchState"), "the march types have their own file");

    let mut errors = Vec::new();
    for (path, t) in library_files() {
        let own = &provides[path];
        // What the generated files it imports use counts as its own use (lib/scene_bindings.wgsl
        // imports lib/scene_types.wgsl for the types of gen/scene_bindings.wgsl).
        let mut uses = used(t);
        for g in imports(t).iter().filter(|i| i.starts_with("gen/")) {
            uses.extend(used(text(g)));
        }
        let imps: Vec<String> = imports(t).into_iter().filter(|i| i.starts_with("lib/")).collect();
        for name in uses.difference(own) {
            let from: Vec<&String> = provides.iter().filter(|(p, n)| p.as_str() != path && n.contains(name)).map(|(p, _)| p).collect();
            if !from.is_empty() && !from.iter().any(|p| imps.contains(p)) {
                errors.push(format!(
                    "shaders/{path} uses `{name}` (declared in {}) without importing it",
                    from.iter().map(|p| format!("shaders/{p}")).collect::<Vec<_>>().join(", ")
                ));
            }
        }
        for imp in &imps {
            if provides.get(imp).is_none_or(|n| n.is_disjoint(&uses)) {
                errors.push(format!("shaders/{path} imports shaders/{imp} but uses nothing it declares"));
            }
        }
    }
    // No cycle: depth-first over the library's imports.
    fn visit(p: &str, graph: &BTreeMap<String, Vec<String>>, stack: &mut Vec<String>, done: &mut BTreeSet<String>, errors: &mut Vec<String>) {
        if done.contains(p) {
            return;
        }
        if let Some(k) = stack.iter().position(|s| s == p) {
            errors.push(format!("import cycle: {} -> {p}", stack[k..].join(" -> ")));
            return;
        }
        stack.push(p.to_string());
        for q in graph.get(p).into_iter().flatten() {
            visit(q, graph, stack, done, errors);
        }
        stack.pop();
        done.insert(p.to_string());
    }
    let graph: BTreeMap<String, Vec<String>> =
        library_files().iter().map(|(p, t)| (p.to_string(), imports(t).into_iter().filter(|i| i.starts_with("lib/")).collect())).collect();
    let mut done = BTreeSet::new();
    for p in graph.keys() {
        visit(p, &graph, &mut Vec::new(), &mut done, &mut errors);
    }
    assert!(errors.is_empty(), "{} problems in the WGSL library's imports:\n{}", errors.len(), errors.join("\n"));
}

#[test]
fn the_checks_find_a_hidden_circle_and_an_undeclared_use() {
    // What the two tests above reject, shown on a small library: a.wgsl uses b's function through
    // an entry file that included b first (composes inside the entry, not alone).
    let files: &[(&str, &str)] = &[
        ("main.wgsl", "#import \"lib/b.wgsl\"\n#import \"lib/a.wgsl\"\n@compute @workgroup_size(1) fn main() { _ = f_a(); }\n"),
        ("lib/a.wgsl", "fn f_a() -> u32 { return f_b(); }\n"),
        ("lib/b.wgsl", "fn f_b() -> u32 { return 1u; }\n"),
    ];
    let whole = compose_from("main.wgsl", files).unwrap();
    validate(&whole).expect("inside the entry file it validates");
    let alone = compose_from("lib/a.wgsl", files).unwrap();
    assert!(validate(&alone).is_err(), "lib/a.wgsl alone must fail: it uses f_b without importing lib/b.wgsl");
    assert!(used(files[1].1).contains("f_b") && declared(files[2].1).contains("f_b"));
    assert!(!used("let x = v.f_b;").contains("f_b"), "member accesses are not uses");
    assert!(!used("struct S { f_b: u32 }").contains("f_b") && used("let y: f32 = f_b;").contains("f_b"), "declarations are not uses");
    assert_eq!(declared("@group(0) @binding(1) var<storage, read> xs: array<u32>;\noverride K: bool = true;\n"), ["K".to_string(), "xs".to_string()].into());
}
