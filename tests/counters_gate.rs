//! The counter gate (issue 31): the speed test that runs on every submission, without a GPU.
//!
//! `bench/counters.json` holds, for every configuration of `vrt bench --quick`, the work one
//! frame does as the kernel counts it (`vrt_gpu::WorkCounters`: volume samples, macrocells,
//! BVH nodes, primitives, texel and table reads, shadow steps), and for each pipeline the size of
//! its composed WGSL and of the SPIR-V naga emits. These numbers are the same on every adapter
//! for the same build, so a change that makes a frame do more work fails here on lavapipe, long
//! before a GPU run measures its time. A counter that grows by more than `margin` (relative)
//! fails the gate; one that shrinks by more is reported (refresh the baseline to bank the gain).
//!
//! To accept a change of the work on purpose, rewrite the baseline in the same commit and say
//! why in its message:
//!
//! ```sh
//! VRT_UPDATE_COUNTERS=1 cargo test --release --test counters_gate
//! ```

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use serde::{Deserialize, Serialize};

/// Relative growth of any counter that fails the gate.
const MARGIN: f64 = 0.02;

type Counts = BTreeMap<String, u64>;

#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
struct Baseline {
    /// Relative growth that fails the gate.
    margin: f64,
    /// How the rows were measured (the command; the adapter does not change them).
    command: String,
    /// Configuration name -> counter name -> count of one frame.
    rows: BTreeMap<String, Counts>,
    /// Pipeline -> wgsl_bytes, spirv_words, spirv_instructions.
    pipelines: BTreeMap<String, Counts>,
}

fn baseline_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("bench/counters.json")
}

const BENCH_ARGS: &[&str] = &["bench", "--quick", "--frames", "1", "--warmup", "0", "--json"];

/// Runs `vrt bench` with these extra arguments (and environment) and returns each row's counters.
fn bench_rows(extra: &[&str], env: &[(&str, &str)]) -> BTreeMap<String, Counts> {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_vrt"));
    cmd.args(BENCH_ARGS).args(extra);
    for (k, v) in env {
        cmd.env(k, v);
    }
    let out = cmd.output().expect("running vrt bench");
    assert!(out.status.success(), "vrt bench {extra:?} failed:\n{}", String::from_utf8_lossy(&out.stderr));
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).expect("vrt bench --json output");
    let mut rows = BTreeMap::new();
    for r in report["results"].as_array().expect("results") {
        let name = r["name"].as_str().expect("name").to_string();
        let counts: Counts = serde_json::from_value(r["counters"].clone()).expect("counters");
        rows.insert(name, counts);
    }
    assert!(!rows.is_empty(), "vrt bench {extra:?} measured no configuration");
    rows
}

/// The rows of one `vrt bench --quick` run (storage frame block), shared by the tests of this file:
/// the quick run compiles every quick pipeline once, and the tests that run more configurations
/// wait for it, so theirs come from lavapipe's shader cache instead of being compiled again in
/// parallel (the gate's cost in CI is almost all pipeline compiles).
fn quick_rows() -> &'static BTreeMap<String, Counts> {
    static ROWS: OnceLock<BTreeMap<String, Counts>> = OnceLock::new();
    ROWS.get_or_init(|| bench_rows(&[], &[("VRT_FRAME_BLOCK", "storage")]))
}

/// Instructions of a SPIR-V module (each instruction's first word holds its word count).
fn spirv_instructions(words: &[u32]) -> u64 {
    let mut i = 5; // header
    let mut n = 0;
    while i < words.len() {
        let len = (words[i] >> 16) as usize;
        assert!(len > 0, "malformed SPIR-V at word {i}");
        i += len;
        n += 1;
    }
    n
}

/// Expressions of the entry points with every call inlined: what a compiler that inlines first
/// (Mesa's NIR, behind lavapipe and most Linux drivers) starts from, so its compile time follows it.
fn inlined_expressions(m: &naga::Module) -> u64 {
    fn size(m: &naga::Module, f: &naga::Function, memo: &mut std::collections::HashMap<naga::Handle<naga::Function>, u64>) -> u64 {
        let mut calls = Vec::new();
        vrt_gpu::specialise::callees(&f.body, &mut calls);
        f.expressions.len() as u64
            + calls
                .into_iter()
                .map(|h| match memo.get(&h) {
                    Some(&n) => n,
                    None => {
                        let n = size(m, &m.functions[h], memo);
                        memo.insert(h, n);
                        n
                    }
                })
                .sum::<u64>()
    }
    let mut memo = std::collections::HashMap::new();
    m.entry_points.iter().map(|ep| size(m, &ep.function, &mut memo)).sum()
}

/// SPIR-V and inlined sizes of `module` for these override `constants`, as a pipeline gets it:
/// the overrides resolved and the module compacted to the entry points, as wgpu does.
fn module_sizes(module: &naga::Module, constants: &[(&str, f64)]) -> Counts {
    let info = naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all()).validate(module).unwrap();
    let values: naga::back::PipelineConstants = constants.iter().map(|(k, v)| (k.to_string(), *v)).collect();
    let (m, i) = naga::back::pipeline_constants::process_overrides(
        module,
        &info,
        Some((naga::ShaderStage::Compute, "main")).filter(|_| module.entry_points.len() == 1),
        &values,
    )
    .unwrap();
    let words = naga::back::spv::write_vec(&m, &i, &naga::back::spv::Options::default(), None).unwrap();
    let mut counts = Counts::new();
    counts.insert("spirv_words".into(), words.len() as u64);
    counts.insert("spirv_instructions".into(), spirv_instructions(&words));
    counts.insert("inlined_expressions".into(), inlined_expressions(&m));
    counts
}

/// The primary pass's specialisations the gate follows, by their override constants set
/// (`HAS_SURFACES` follows from meshes or molecules): the default scene's (meshes and volumes),
/// meshes alone, molecules alone, volumes alone, isosurfaces, lit volumes without levels,
/// bricks, bricked isosurfaces, pre-integration, and every one (the ones the tests make most,
/// as `VRT_LOG_PIPELINES` lists them: docs/testing.md).
const PRIMARY_SPECS: &[&[&str]] = &[
    &["HAS_MESHES", "HAS_VOLUMES"],
    &["HAS_MESHES"],
    &["HAS_MOLECULES"],
    &["HAS_VOLUMES"],
    &["HAS_VOLUMES", "HAS_ISO", "HAS_ISO_LEVELS"],
    &["HAS_VOLUMES", "HAS_ISO"],
    &["HAS_VOLUMES", "HAS_BRICKS"],
    &["HAS_VOLUMES", "HAS_ISO", "HAS_ISO_LEVELS", "HAS_BRICKS"],
    &["HAS_VOLUMES", "PREINT"],
    &[
        "HAS_MESHES",
        "HAS_MOLECULES",
        "HAS_VOLUMES",
        "HAS_OVERLAP",
        "HAS_ISO",
        "SHADOW_RAYS",
        "HAS_ISO_LEVELS",
        "PREINT",
        "HAS_BRICKS",
        "AO_RAYS",
        "COUNT_WORK",
        "HAS_SURFACE_CLIP",
    ],
];

fn pipeline_sizes() -> BTreeMap<String, Counts> {
    let mut out = BTreeMap::new();
    for entry in vrt_gpu::shader::ENTRY_FILES {
        let c = vrt_gpu::shader::compose(entry).unwrap();
        let module = vrt_gpu::shader::validate(&c).unwrap();
        // Override constants at their defaults, nothing pruned (every feature compiled in): what
        // a driver would be given without vrt_gpu::specialise.
        let mut counts = module_sizes(&module, &[]);
        counts.insert("wgsl_bytes".into(), c.source.len() as u64);
        let name = entry.trim_end_matches(".wgsl");
        out.insert(name.to_string(), counts);
        if *entry == "primary.wgsl" {
            // What each specialisation's pipeline is made from: the module pruned for its constants.
            for on in PRIMARY_SPECS {
                let constants = vrt_gpu::passes::primary::Specialisation::from_names(on).constants();
                let pruned = vrt_gpu::specialise::prune(&module, &constants);
                out.insert(format!("{name}[{}]", on.join(",")), module_sizes(&pruned.module, &constants));
            }
        }
    }
    out
}

/// What the gate says of `current` against `base`: (failures: counters grown past the margin or
/// configurations missing from the baseline, notes: counters shrunk past it).
fn check(base: &BTreeMap<String, Counts>, current: &BTreeMap<String, Counts>, margin: f64, what: &str) -> (Vec<String>, Vec<String>) {
    let (mut fail, mut note) = (Vec::new(), Vec::new());
    for (row, counts) in current {
        let Some(b) = base.get(row) else {
            fail.push(format!("{what} {row}: not in the baseline"));
            continue;
        };
        for (k, &v) in counts {
            let bv = b.get(k).copied().unwrap_or(0);
            let grown = if bv == 0 { v > 0 } else { v as f64 > bv as f64 * (1.0 + margin) };
            if grown {
                let pct = if bv == 0 { f64::INFINITY } else { 100.0 * (v as f64 / bv as f64 - 1.0) };
                fail.push(format!("{what} {row}: {k} grew from {bv} to {v} (+{pct:.1}%, margin {:.0}%)", 100.0 * margin));
            } else if (v as f64) < bv as f64 * (1.0 - margin) {
                note.push(format!("{what} {row}: {k} fell from {bv} to {v}"));
            }
        }
    }
    for row in base.keys().filter(|r| !current.contains_key(*r)) {
        note.push(format!("{what} {row}: in the baseline but not measured"));
    }
    (fail, note)
}

fn read_baseline() -> Baseline {
    let p = baseline_path();
    let text = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e} (create it with VRT_UPDATE_COUNTERS=1)", p.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The gate itself: every quick configuration and every pipeline against the committed baseline.
#[test]
fn work_counters_stay_within_the_baseline() {
    let rows = quick_rows().clone();
    let pipelines = pipeline_sizes();
    if std::env::var("VRT_UPDATE_COUNTERS").is_ok() {
        let b = Baseline { margin: MARGIN, command: format!("vrt {}", BENCH_ARGS.join(" ")), rows, pipelines };
        std::fs::write(baseline_path(), serde_json::to_string_pretty(&b).unwrap() + "\n").unwrap();
        eprintln!("wrote {}", baseline_path().display());
        return;
    }
    let base = read_baseline();
    let (mut fail, mut note) = check(&base.rows, &rows, base.margin, "row");
    let (f2, n2) = check(&base.pipelines, &pipelines, base.margin, "pipeline");
    fail.extend(f2);
    note.extend(n2);
    for n in &note {
        eprintln!("note: {n} (refresh the baseline to bank it: VRT_UPDATE_COUNTERS=1)");
    }
    assert!(
        fail.is_empty(),
        "the work of a frame grew past the committed baseline bench/counters.json:\n  {}\nIf this is intended, rewrite it with VRT_UPDATE_COUNTERS=1 cargo test --release --test counters_gate and say why in the commit message.",
        fail.join("\n  ")
    );
}

/// The gate can fail: twice the samples in one row (a halved step) is caught, in the pure check
/// and in a real render of the quick volume row at step 0.25 against its step-0.5 baseline.
#[test]
fn a_doubled_sample_count_is_caught() {
    let base = read_baseline();
    let mut doubled = base.rows.clone();
    let (row, counts) = doubled.iter_mut().find(|(_, c)| c.get("samples").copied().unwrap_or(0) > 0).expect("a row with samples");
    let row = row.clone();
    *counts.get_mut("samples").unwrap() *= 2;
    let (fail, _) = check(&base.rows, &doubled, base.margin, "row");
    assert_eq!(fail.len(), 1, "{fail:?}");
    assert!(fail[0].contains(&row) && fail[0].contains("samples"), "{fail:?}");

    quick_rows();
    let measured = bench_rows(&["--scene", "big32_volume_64x48", "--step", "0.25"], &[("VRT_FRAME_BLOCK", "storage")]);
    let (fail, _) = check(&base.rows, &measured, base.margin, "row");
    assert!(fail.iter().any(|f| f.contains("big32_volume_64x48: samples")), "a halved step was not caught: {fail:?}");
}

/// The counters are a property of the scene, not of the run or of how the frame block is bound.
#[test]
fn counters_repeat_and_do_not_depend_on_the_frame_block() {
    let scene = ["--scene", "thesis_small_all_64x48"];
    let name = scene[1];
    let a: BTreeMap<String, Counts> = quick_rows().iter().filter(|(k, _)| *k == name).map(|(k, v)| (k.clone(), v.clone())).collect();
    assert_eq!(a.len(), 1, "the quick run has no row {name}");
    let b = bench_rows(&scene, &[("VRT_FRAME_BLOCK", "storage")]);
    assert_eq!(a, b, "two runs of the same configuration (the quick run's and its own) counted differently");
    let c = bench_rows(&scene, &[("VRT_FRAME_BLOCK", "uniform")]);
    assert_eq!(a, c, "the uniform frame block counted differently from the storage one");
    let counts = &a[name];
    for k in ["samples", "bvh_nodes", "prims_tested", "texel_reads", "table_reads", "shadow_steps"] {
        assert!(counts[k] > 0, "{k} is 0 in a scene with volumes, triangles, shadows and AO: {counts:?}");
    }
}

#[test]
fn spirv_instruction_count_reads_the_word_counts() {
    // Header of 5 words, then OpCapability Shader (2 words) and OpMemoryModel (3 words).
    let words = [0x0723_0203, 0x0001_0000, 0, 1, 0, (2 << 16) | 17, 1, (3 << 16) | 14, 0, 1];
    assert_eq!(spirv_instructions(&words), 2);
}
