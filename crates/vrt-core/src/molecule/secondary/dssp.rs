//! Secondary structure from backbone hydrogen bonds, after Kabsch & Sander's DSSP (Biopolymers
//! 22, 2577, 1983): the electrostatic energy of each C=O ... H-N pair, n-turns, minimal helices
//! from two consecutive 4-turns (and 3-turns, 3-10 helices, where no alpha helix is), and
//! ladders of consecutive bridges for strands. Written from the paper's definitions; no bulge
//! linking (a ladder interrupted by a bulge is two ladders) and no pi helices.

use std::collections::{HashMap, HashSet};

use glam::Vec3;
use rayon::prelude::*;

use super::SecondaryKind;
use crate::molecule::backbone::{Polymer, Residue};
use crate::molecule::Molecule;

/// DSSP's coupling: q1 q2 f = 0.42 e * 0.20 e * 332 kcal Å / mol.
const COUPLING: f32 = 0.084 * 332.0;
/// A hydrogen bond is an energy below -0.5 kcal/mol.
const HBOND_MAX_ENERGY: f32 = -0.5;
/// Pairs of residues farther apart than this (CA-CA, Å) are never bonded.
const CUTOFF: f32 = 9.0;

/// Backbone of one residue that has N, CA, C and O.
#[derive(Clone, Copy)]
struct Bb {
    n: Vec3,
    ca: Vec3,
    c: Vec3,
    o: Vec3,
    /// Amide hydrogen (none for the first residue of a segment and for proline).
    h: Option<Vec3>,
    /// Index of the segment (continuous backbone run) the residue belongs to.
    seg: u32,
}

/// Energy (kcal/mol) of the hydrogen bond from the N-H of `d` to the C=O of `a`.
fn energy(a: &Bb, d: &Bb) -> f32 {
    let Some(h) = d.h else { return 0.0 };
    let inv = |p: Vec3, q: Vec3| 1.0 / p.distance(q).max(0.5);
    COUPLING * (inv(a.o, d.n) + inv(a.c, h) - inv(a.o, h) - inv(a.c, d.n))
}

/// Hydrogen bonds of a backbone: `bonded(i, j)` = the C=O of residue `i` accepts from the N-H
/// of residue `j` (indices into the backbone list).
struct HBonds {
    set: HashSet<(u32, u32)>,
}

impl HBonds {
    fn bonded(&self, i: usize, j: usize) -> bool {
        self.set.contains(&(i as u32, j as u32))
    }
}

fn hbonds(bb: &[Bb]) -> HBonds {
    // Uniform grid of CA positions with CUTOFF-sized cells.
    let mut grid: HashMap<[i32; 3], Vec<u32>> = HashMap::new();
    let cell = |p: Vec3| (p / CUTOFF).floor().as_ivec3().to_array();
    for (i, b) in bb.iter().enumerate() {
        grid.entry(cell(b.ca)).or_default().push(i as u32);
    }
    let set = (0..bb.len())
        .into_par_iter()
        .flat_map_iter(|i| {
            let a = &bb[i];
            let c = cell(a.ca);
            let mut out = Vec::new();
            for dz in -1..=1 {
                for dy in -1..=1 {
                    for dx in -1..=1 {
                        let Some(list) = grid.get(&[c[0] + dx, c[1] + dy, c[2] + dz]) else { continue };
                        for &j in list {
                            let j = j as usize;
                            let d = &bb[j];
                            // Neighbours along the chain (i - 1, i, i + 1) are never bonded.
                            if (a.seg == d.seg && (i as i64 - j as i64).abs() < 2) || a.ca.distance_squared(d.ca) > CUTOFF * CUTOFF {
                                continue;
                            }
                            if energy(a, d) < HBOND_MAX_ENERGY {
                                out.push((i as u32, j as u32));
                            }
                        }
                    }
                }
            }
            out
        })
        .collect();
    HBonds { set }
}

/// Secondary structure per residue of `res` (coil for residues without a full backbone).
pub fn assign(m: &Molecule, res: &[Residue]) -> Vec<SecondaryKind> {
    // The backbone residues, in order, with their residue index.
    let mut bb: Vec<Bb> = Vec::new();
    let mut of: Vec<usize> = Vec::new();
    let mut seg = 0u32;
    for (k, r) in res.iter().enumerate() {
        let (Some(n), Some(ca), Some(c), Some(o)) = (r.n, r.ca, r.c, r.o) else { continue };
        if r.kind != Polymer::Protein {
            continue;
        }
        let p = |i: u32| m.atoms[i as usize].position;
        let (n, ca, c, o) = (p(n), p(ca), p(c), p(o));
        // Peptide bond to the previous backbone residue: C(i-1)-N(i) about 1.33 Å.
        let prev = bb
            .last()
            .filter(|q| q.c.distance(n) < 2.0 && m.atoms[res[*of.last().expect("same length")].first as usize].chain == m.atoms[r.first as usize].chain);
        let h = match prev {
            Some(q) if m.atoms[r.first as usize].residue_name != "PRO" => Some(n + (q.c - q.o).normalize_or_zero()),
            _ => None,
        };
        if prev.is_none() {
            seg += 1;
        }
        bb.push(Bb { n, ca, c, o, h, seg });
        of.push(k);
    }
    let mut out = vec![SecondaryKind::Coil; res.len()];
    let nb = bb.len();
    if nb == 0 {
        return out;
    }
    let hb = hbonds(&bb);
    // Residues i..=i+n of one continuous segment.
    let contiguous = |i: usize, n: usize| i + n < nb && bb[i].seg == bb[i + n].seg;
    let turn = |n: usize| -> Vec<bool> { (0..nb).map(|i| contiguous(i, n) && hb.bonded(i, i + n)).collect() };
    let mut kind = vec![SecondaryKind::Coil; nb];
    // Minimal helices: n-turns at i - 1 and i mark i..i+n-1 (alpha first, then 3-10 where free).
    for n in [4usize, 3] {
        let t = turn(n);
        let mut mark = vec![false; nb];
        for i in 1..nb {
            if t[i - 1] && t[i] && bb[i - 1].seg == bb[i].seg {
                mark[i..(i + n).min(nb)].iter_mut().for_each(|x| *x = true);
            }
        }
        for i in 0..nb {
            // A 3-10 helix only where its whole span is free of alpha helix.
            if mark[i] && (n == 4 || kind[i] == SecondaryKind::Coil) {
                kind[i] = SecondaryKind::Helix;
            }
        }
    }
    // Bridges: (i, j, parallel). i - 1 ..= i + 1 and j - 1 ..= j + 1 must be continuous.
    let inner = |i: usize| i >= 1 && contiguous(i - 1, 2);
    let mut bridges: HashSet<(u32, u32, bool)> = HashSet::new();
    for &(a, d) in &hb.set {
        // Every bridge pattern contains a bond; test the pairs around each bond.
        let (a, d) = (a as usize, d as usize);
        for (i, j) in
            [(a, d), (a + 1, d), (a, d + 1), (a + 1, d.wrapping_sub(1)), (a.wrapping_sub(1), d), (d, a), (d.wrapping_sub(1), a + 1), (d + 1, a.wrapping_sub(1))]
        {
            if i >= nb || j >= nb || i.abs_diff(j) < 3 || !inner(i) || !inner(j) {
                continue;
            }
            let parallel = (hb.bonded(i - 1, j) && hb.bonded(j, i + 1)) || (hb.bonded(j - 1, i) && hb.bonded(i, j + 1));
            let anti = (hb.bonded(i, j) && hb.bonded(j, i)) || (hb.bonded(i - 1, j + 1) && hb.bonded(j - 1, i + 1));
            if parallel {
                bridges.insert((i as u32, j as u32, true));
            }
            if anti {
                bridges.insert((i as u32, j as u32, false));
            }
        }
    }
    // Ladders: a bridge with a consecutive partner bridge marks both residue pairs as strand.
    for &(i, j, par) in &bridges {
        let next = if par { (i + 1, j + 1, true) } else { (i + 1, j.wrapping_sub(1), false) };
        if bridges.contains(&next) {
            for k in [i, j, next.0, next.1] {
                if kind[k as usize] == SecondaryKind::Coil {
                    kind[k as usize] = SecondaryKind::Strand;
                }
            }
        }
    }
    for (b, k) in of.iter().zip(kind) {
        out[*b] = k;
    }
    out
}
