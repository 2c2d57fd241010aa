//! No import circle among the modules of any crate of the workspace (vrt-core, vrt-gpu,
//! vrt-viewer, vrt-py and the root `vrt`): every `crate::` and `super::` path in a source file
//! (comments left out) is resolved to the module file it names (the longest prefix that is one),
//! and the graph of files must have no cycle. Fails if it finds no source files.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Module path (`plan::atlas`; the crate root is empty) of every `.rs` file under `dir`.
fn modules(dir: &Path, prefix: &[String], out: &mut BTreeMap<String, String>) {
    for e in std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()) {
        let name = e.file_stem().unwrap().to_string_lossy().to_string();
        if e.is_dir() {
            let mut p = prefix.to_vec();
            p.push(e.file_name().unwrap().to_string_lossy().to_string());
            modules(&e, &p, out);
        } else if e.extension().is_some_and(|x| x == "rs") {
            let mut p = prefix.to_vec();
            if !matches!(name.as_str(), "mod" | "lib") {
                p.push(name);
            }
            out.insert(p.join("::"), std::fs::read_to_string(&e).unwrap());
        }
    }
}

/// The paths after each occurrence of `head` (`crate::a::b`), as `a::b`.
fn paths_after(src: &str, head: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = src;
    while let Some(i) = rest.find(head) {
        let before = rest[..i].chars().last();
        rest = &rest[i + head.len()..];
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
            continue;
        }
        let path: String = rest.chars().take_while(|c| c.is_alphanumeric() || *c == '_' || *c == ':').collect();
        let mut path = path.trim_end_matches(':').to_string();
        // `use crate::{a, b::c}`: each item of the group.
        if path.is_empty() && rest.starts_with('{') {
            let group: String = rest[1..].chars().take_while(|&c| c != '}').collect();
            out.extend(group.split(',').map(|g| g.trim().split(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':')).next().unwrap_or("").to_string()));
            continue;
        }
        if !path.is_empty() {
            out.push(std::mem::take(&mut path));
        }
    }
    out
}

#[test]
fn no_module_imports_itself_through_others() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for dir in ["crates/vrt-core/src", "crates/vrt-gpu/src", "crates/vrt-viewer/src", "crates/vrt-py/src", "src"] {
        check_crate(&root.join(dir));
    }
}

/// The import graph of the crate whose sources are under `src`: panics naming a cycle.
fn check_crate(src: &Path) {
    let mut files = BTreeMap::new();
    modules(src, &[], &mut files);
    assert!(files.len() > 4, "found only {} source files under {}", files.len(), src.display());
    let resolve = |p: &str| -> Option<String> {
        let mut parts: Vec<&str> = p.split("::").collect();
        while !parts.is_empty() {
            let m = parts.join("::");
            if files.contains_key(&m) {
                return Some(m);
            }
            parts.pop();
        }
        None
    };
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (m, text) in &files {
        // Unit-test modules (`#[cfg(test)]`, at the end of a file) are left out: their `super::`
        // is the file itself.
        let text = text.split("#[cfg(test)]").next().unwrap_or("");
        let code: String = text.lines().map(|l| l.split("//").next().unwrap_or("")).collect::<Vec<_>>().join("\n");
        let parent: Vec<&str> = m.split("::").filter(|s| !s.is_empty()).collect();
        let parent = parent[..parent.len().saturating_sub(1)].join("::");
        let mut deps: Vec<String> = paths_after(&code, "crate::");
        deps.extend(paths_after(&code, "super::").into_iter().map(|p| if parent.is_empty() { p } else { format!("{parent}::{p}") }));
        let set = deps.iter().filter_map(|d| resolve(d)).filter(|d| d != m && !d.is_empty()).collect();
        graph.insert(m.clone(), set);
    }
    // Depth-first search for a back edge; report the cycle.
    fn visit(m: &str, g: &BTreeMap<String, BTreeSet<String>>, stack: &mut Vec<String>, done: &mut BTreeSet<String>) -> Option<Vec<String>> {
        if let Some(i) = stack.iter().position(|s| s == m) {
            let mut c = stack[i..].to_vec();
            c.push(m.to_string());
            return Some(c);
        }
        if done.contains(m) {
            return None;
        }
        stack.push(m.to_string());
        for d in g.get(m).into_iter().flatten() {
            if let Some(c) = visit(d, g, stack, done) {
                return Some(c);
            }
        }
        stack.pop();
        done.insert(m.to_string());
        None
    }
    let mut done = BTreeSet::new();
    for m in graph.keys() {
        if let Some(c) = visit(m, &graph, &mut Vec::new(), &mut done) {
            panic!("import circle in {}: {}", src.display(), c.join(" -> "));
        }
    }
    let edges: usize = graph.values().map(|s| s.len()).sum();
    assert!(edges > 5, "only {edges} imports found under {}: the parser is broken", src.display());
}
