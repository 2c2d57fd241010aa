//! Cartoons: proteins as ribbons (helices), arrows (strands) and tubes (coils), nucleic acids as
//! a tube through their phosphates, built as triangle meshes (so that they take shadows, AO,
//! translucency and clipping like every other mesh).
//!
//! The curve is a smooth spline through the trace atoms ([`spline`]); the ribbon's width
//! follows the carbonyl direction (C -> O) of each residue, turned to point the same way as its
//! neighbour's (strand carbonyls alternate), and made perpendicular to the curve. A cross
//! section (an ellipse of `sides` vertices) is swept along the curve: semi-axes blend smoothly
//! between the kinds of neighbouring residues, and the last two residues of a strand carry the
//! arrow head, which starts wider than the strand (a step) and narrows to the coil's tube.
//! Nucleotides add a flat slab per base, from C1' across the base ring ([`bases`]).

pub mod bases;
pub mod scene;
pub mod spline;

use std::collections::HashMap;

use glam::Vec3;
use rayon::prelude::*;

use super::backbone::{self, Polymer, Residue};
use super::secondary::{self, SecondaryKind, SecondarySource};
use super::{repr, Molecule, Representation};
use crate::{Material, Mesh};

/// Shape of the cartoon (all lengths in Å).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CartoonParams {
    /// Curve samples per residue.
    pub subdivisions: u32,
    /// Vertices around the cross section.
    pub sides: u32,
    pub coil_radius: f32,
    /// Half-width and half-thickness of a helix ribbon.
    pub helix: [f32; 2],
    /// Half-width and half-thickness of a strand.
    pub strand: [f32; 2],
    /// Half-width of the arrow head at its base.
    pub arrow_half_width: f32,
    /// Radius of the nucleic-acid backbone tube.
    pub nucleic_radius: f32,
    /// A flat slab per nucleotide base ([`bases`]).
    pub base_slabs: bool,
    pub secondary: SecondarySource,
}

impl Default for CartoonParams {
    fn default() -> Self {
        CartoonParams {
            subdivisions: 6,
            sides: 12,
            coil_radius: 0.3,
            helix: [1.2, 0.25],
            strand: [1.0, 0.3],
            arrow_half_width: 1.7,
            nucleic_radius: 0.8,
            base_slabs: true,
            secondary: SecondarySource::Auto,
        }
    }
}

/// Cross-section semi-axes (along the width direction, along the face normal).
type Profile = [f32; 2];

/// One sample of the swept curve.
struct Ring {
    center: Vec3,
    tangent: Vec3,
    width: Vec3,
    profile: Profile,
    /// The residue whose colour the strip after this ring takes.
    residue: u32,
    /// This ring is the arrow base: it sits where the previous ring is, and a step face
    /// joins them.
    step: bool,
}

/// Triangles of one segment before they are joined into a mesh.
#[derive(Default)]
struct Part {
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
    indices: Vec<[u32; 3]>,
    /// Residue (index into the residue list) of each triangle.
    residue: Vec<u32>,
}

/// Per-residue secondary structure as the cartoon draws it: strands shorter than two residues
/// are coil (an arrow needs two), non-protein residues coil.
fn drawn_kinds(res: &[Residue], ss: &[SecondaryKind]) -> Vec<SecondaryKind> {
    let mut k: Vec<SecondaryKind> = res.iter().zip(ss).map(|(r, &s)| if r.kind == Polymer::Protein { s } else { SecondaryKind::Coil }).collect();
    let n = k.len();
    for i in 0..n {
        if k[i] == SecondaryKind::Strand && (i == 0 || k[i - 1] != SecondaryKind::Strand) && (i + 1 >= n || k[i + 1] != SecondaryKind::Strand) {
            k[i] = SecondaryKind::Coil;
        }
    }
    k
}

/// The cartoon of the residues of `m` that `rep` selects (by their trace atom), restricted to
/// `chains` when it is not empty, as one mesh in the molecule's frame. `None` when no residue
/// of a polymer is selected.
pub fn build_cartoon(m: &Molecule, rep: &Representation, chains: &[String], params: &CartoonParams) -> Option<Mesh> {
    let res = backbone::residues(m);
    let ss = secondary::assign(m, &res, params.secondary);
    build_cartoon_with(m, &res, &ss, rep, chains, params)
}

/// [`build_cartoon`] with the residues and their secondary structure given.
pub fn build_cartoon_with(
    m: &Molecule,
    res: &[Residue],
    ss: &[SecondaryKind],
    rep: &Representation,
    chains: &[String],
    params: &CartoonParams,
) -> Option<Mesh> {
    let kinds = drawn_kinds(res, ss);
    let colors = repr::atom_colors(m, &rep.color);
    let mask = rep.selection.mask(m);
    let keep = |r: &Residue| {
        r.trace_atom().is_some_and(|a| {
            let atom = &m.atoms[a as usize];
            mask[a as usize] && (chains.is_empty() || chains.contains(&atom.chain))
        })
    };
    // Segments split where a residue is not selected.
    let mut segs: Vec<std::ops::Range<usize>> = Vec::new();
    for s in backbone::segments(m, res) {
        let mut i = s.start;
        while i < s.end {
            while i < s.end && !keep(&res[i]) {
                i += 1;
            }
            let j0 = i;
            while i < s.end && keep(&res[i]) {
                i += 1;
            }
            if i - j0 >= 2 {
                segs.push(j0..i);
            }
        }
    }
    if segs.is_empty() {
        return None;
    }
    let mut parts: Vec<Part> = segs.par_iter().map(|s| sweep(&rings(m, res, &kinds, s.clone(), params), params.sides as usize)).collect();
    if params.base_slabs {
        let mut p = Part::default();
        for s in &segs {
            for k in s.clone().filter(|&k| res[k].kind == Polymer::Nucleic) {
                if let Some(slab) = bases::slab(m, res, k) {
                    bases::push_box(&slab, &mut p.positions, &mut p.normals, &mut p.indices, &mut p.residue);
                }
            }
        }
        parts.push(p);
    }
    // Join, with one material per distinct colour.
    let (nv, nt) = parts.iter().fold((0, 0), |(v, t), p| (v + p.positions.len(), t + p.indices.len()));
    let mut mesh = Mesh { name: format!("{} cartoon", m.name), ..Default::default() };
    mesh.positions.reserve(nv);
    mesh.normals.reserve(nv);
    mesh.indices.reserve(nt);
    mesh.material_ids.reserve(nt);
    let mut material_of: HashMap<[u32; 3], u32> = HashMap::new();
    for p in parts {
        let base = mesh.positions.len() as u32;
        mesh.positions.extend(p.positions);
        mesh.normals.extend(p.normals);
        mesh.indices.extend(p.indices.iter().map(|t| t.map(|i| i + base)));
        let mut last: Option<(u32, u32)> = None;
        for r in p.residue {
            let id = match last {
                Some((lr, id)) if lr == r => id,
                _ => {
                    let c = res[r as usize].trace_atom().map(|a| colors[a as usize]).unwrap_or([0.7; 3]);
                    let key = c.map(|x| (x.clamp(0.0, 1.0) * 255.0).round() as u32);
                    let n = mesh.materials.len() as u32;
                    let id = *material_of.entry(key).or_insert(n);
                    if id == n {
                        mesh.materials.push(Material { diffuse: key.map(|x| x as f32 / 255.0), ..rep.material });
                    }
                    last = Some((r, id));
                    id
                }
            };
            mesh.material_ids.push(id);
        }
    }
    Some(mesh)
}

fn smoothstep(t: f32) -> f32 {
    t * t * (3.0 - 2.0 * t)
}

/// The rings of one segment (residues `s` of `res`).
fn rings(m: &Molecule, res: &[Residue], kinds: &[SecondaryKind], s: std::ops::Range<usize>, p: &CartoonParams) -> Vec<Ring> {
    let pos = |a: u32| m.atoms[a as usize].position;
    let pts: Vec<Vec3> = s.clone().map(|k| pos(res[k].trace_atom().expect("segment residues have one"))).collect();
    let n = pts.len();
    let spline = spline::Spline::new(&pts);
    // Carbonyl guides, made to point like their predecessor's.
    let mut guides: Vec<Option<Vec3>> = s
        .clone()
        .map(|k| match (res[k].c, res[k].o) {
            (Some(c), Some(o)) if res[k].kind == Polymer::Protein => (pos(o) - pos(c)).try_normalize(),
            _ => None,
        })
        .collect();
    let mut prev: Option<Vec3> = None;
    for g in guides.iter_mut().flatten() {
        if prev.is_some_and(|q| q.dot(*g) < 0.0) {
            *g = -*g;
        }
        prev = Some(*g);
    }
    let kind = |i: usize| kinds[s.start + i];
    let is_strand_end = |i: usize| kind(i) == SecondaryKind::Strand && (i + 1 >= n || kind(i + 1) != SecondaryKind::Strand);
    let nucleic = res[s.start].kind == Polymer::Nucleic;
    let coil = if nucleic { [p.nucleic_radius; 2] } else { [p.coil_radius; 2] };
    let profile = |k: SecondaryKind| match k {
        SecondaryKind::Helix => p.helix,
        SecondaryKind::Strand => p.strand,
        SecondaryKind::Coil => coil,
    };
    let lerp = |a: Profile, b: Profile, t: f32| [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t];
    let sub = p.subdivisions.max(1) as usize;
    let mut out: Vec<Ring> = Vec::with_capacity((n - 1) * sub + 2);
    let mut width_prev: Option<Vec3> = None;
    for j in 0..n - 1 {
        // The arrow head spans the last segment of a strand.
        let head = kind(j) == SecondaryKind::Strand && is_strand_end(j + 1);
        let start = if is_strand_end(j) { coil } else { profile(kind(j)) };
        let end = profile(kind(j + 1));
        let last = j + 2 == n;
        for si in 0..sub + usize::from(last) {
            let t = si as f32 / sub as f32;
            let (c, d) = spline.eval(j, t);
            let tangent = d.try_normalize().unwrap_or(Vec3::X);
            let guide = match (guides[j], guides[j + 1]) {
                (Some(a), Some(b)) => Some(a.lerp(b, t)),
                (Some(a), None) | (None, Some(a)) => Some(a),
                (None, None) => None,
            };
            // Width direction: the guide, else the previous ring's (parallel transport).
            let w = guide
                .or(width_prev)
                .and_then(|g| (g - g.dot(tangent) * tangent).try_normalize())
                .or_else(|| width_prev.and_then(|g| (g - g.dot(tangent) * tangent).try_normalize()))
                .unwrap_or_else(|| tangent.any_orthonormal_vector());
            width_prev = Some(w);
            let residue = (s.start + j + usize::from(t >= 0.5)) as u32;
            let prof = if head { lerp([p.arrow_half_width, p.strand[1]], coil, t) } else { lerp(start, end, smoothstep(t)) };
            if head && si == 0 {
                out.push(Ring { center: c, tangent, width: w, profile: start, residue, step: false });
            }
            out.push(Ring { center: c, tangent, width: w, profile: prof, residue, step: head && si == 0 });
        }
    }
    out
}

/// Sweeps the cross sections along the rings: the side strips, a step face at each arrow base
/// and caps at both ends.
fn sweep(rings: &[Ring], sides: usize) -> Part {
    let mut p = Part::default();
    let sides = sides.max(3);
    let angles: Vec<(f32, f32)> = (0..sides).map(|m| (std::f32::consts::TAU * m as f32 / sides as f32).sin_cos()).collect();
    let ring_vertices = |p: &mut Part, r: &Ring, flat: Option<Vec3>| -> u32 {
        let base = p.positions.len() as u32;
        let nrm = r.tangent.cross(r.width);
        let [a, b] = r.profile;
        for &(s, c) in &angles {
            p.positions.push(r.center + r.width * (a * c) + nrm * (b * s));
            p.normals.push(flat.unwrap_or_else(|| (r.width * (c / a.max(1e-4)) + nrm * (s / b.max(1e-4))).normalize()));
        }
        base
    };
    // Between rings a and b (b ahead of a along the curve, or outside a at a step), facing
    // outwards (away from the curve, or backwards at a step).
    let quad_strip = |p: &mut Part, a: u32, b: u32, residue: u32| {
        for m in 0..sides as u32 {
            let m1 = (m + 1) % sides as u32;
            p.indices.push([a + m, b + m1, b + m]);
            p.indices.push([a + m, a + m1, b + m1]);
            p.residue.push(residue);
            p.residue.push(residue);
        }
    };
    let cap = |p: &mut Part, r: &Ring, outward: Vec3| {
        let ring = ring_vertices(p, r, Some(outward));
        let c = p.positions.len() as u32;
        p.positions.push(r.center);
        p.normals.push(outward);
        let forward = outward.dot(r.tangent) > 0.0;
        for m in 0..sides as u32 {
            let m1 = (m + 1) % sides as u32;
            p.indices.push(if forward { [c, ring + m, ring + m1] } else { [c, ring + m1, ring + m] });
            p.residue.push(r.residue);
        }
    };
    let Some(first) = rings.first() else { return p };
    cap(&mut p, first, -first.tangent);
    let mut prev = ring_vertices(&mut p, first, None);
    for w in rings.windows(2) {
        let (r0, r1) = (&w[0], &w[1]);
        if r1.step {
            let back = -r1.tangent;
            let inner = ring_vertices(&mut p, r0, Some(back));
            let outer = ring_vertices(&mut p, r1, Some(back));
            quad_strip(&mut p, inner, outer, r1.residue);
            prev = ring_vertices(&mut p, r1, None);
            continue;
        }
        let next = ring_vertices(&mut p, r1, None);
        quad_strip(&mut p, prev, next, r0.residue);
        prev = next;
    }
    let last = rings.last().expect("non-empty");
    cap(&mut p, last, last.tangent);
    p
}
