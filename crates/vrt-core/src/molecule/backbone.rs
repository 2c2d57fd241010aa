//! Residues and backbone traces of a molecule: the runs of atoms that make one residue, the
//! backbone atoms of each (N, CA, C, O of amino acids; P, C4' of nucleotides), and the
//! continuous chain segments a cartoon or the hydrogen-bond rule walks along.

use std::collections::HashMap;

use super::Molecule;

/// What kind of polymer unit a residue is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Polymer {
    Protein,
    Nucleic,
    Other,
}

/// One residue: a run of atoms with the same (chain, number, insertion code, name).
#[derive(Clone, Debug, PartialEq)]
pub struct Residue {
    /// Atom index range `[first, end)` in `Molecule::atoms`.
    pub first: u32,
    pub end: u32,
    pub kind: Polymer,
    /// Backbone atoms (indices into `Molecule::atoms`), `None` where missing.
    pub n: Option<u32>,
    pub ca: Option<u32>,
    pub c: Option<u32>,
    pub o: Option<u32>,
    /// Nucleotide phosphorus and C4' (the trace falls back to C4' where P is missing).
    pub p: Option<u32>,
    pub c4: Option<u32>,
}

impl Residue {
    /// The atom a cartoon passes through: CA of an amino acid, P (else C4') of a nucleotide.
    pub fn trace_atom(&self) -> Option<u32> {
        match self.kind {
            Polymer::Protein => self.ca,
            Polymer::Nucleic => self.p.or(self.c4),
            Polymer::Other => None,
        }
    }
}

/// Largest distance (Å) between consecutive trace atoms of one segment: CA-CA is 3.8 Å
/// (2.9 Å for a cis peptide); P-P up to about 7.5 Å.
pub fn max_trace_step(kind: Polymer) -> f32 {
    match kind {
        Polymer::Protein => 4.3,
        _ => 8.0,
    }
}

/// The residues of a molecule in file order.
pub fn residues(m: &Molecule) -> Vec<Residue> {
    let mut out: Vec<Residue> = Vec::new();
    let mut start = 0usize;
    let atoms = &m.atoms;
    for i in 1..=atoms.len() {
        let boundary = i == atoms.len() || {
            let (a, b) = (&atoms[i - 1], &atoms[i]);
            a.residue_seq != b.residue_seq || a.insertion_code != b.insertion_code || a.chain != b.chain || a.residue_name != b.residue_name
        };
        if !boundary {
            continue;
        }
        let res = &atoms[start].residue_name;
        let kind = if is_amino(res) {
            Polymer::Protein
        } else if is_nucleic(res) {
            Polymer::Nucleic
        } else {
            Polymer::Other
        };
        let mut r = Residue { first: start as u32, end: i as u32, kind, n: None, ca: None, c: None, o: None, p: None, c4: None };
        for (k, a) in atoms[start..i].iter().enumerate() {
            if !a.position.is_finite() {
                continue;
            }
            let k = Some((start + k) as u32);
            let slot = match a.name.as_str() {
                "N" => &mut r.n,
                "CA" => &mut r.ca,
                "C" => &mut r.c,
                "O" | "OT1" => &mut r.o,
                "P" => &mut r.p,
                "C4'" | "C4*" => &mut r.c4,
                _ => continue,
            };
            if slot.is_none() {
                *slot = k;
            }
        }
        // A non-standard residue with a full backbone (a modified amino acid) is protein.
        if r.kind == Polymer::Other && r.n.is_some() && r.ca.is_some() && r.c.is_some() {
            r.kind = Polymer::Protein;
        }
        out.push(r);
        start = i;
    }
    out
}

/// Continuous polymer segments: maximal runs of consecutive residues of one chain and polymer
/// kind that have a trace atom, with consecutive trace atoms closer than [`max_trace_step`].
/// Each segment is a range of indices into `res`.
pub fn segments(m: &Molecule, res: &[Residue]) -> Vec<std::ops::Range<usize>> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < res.len() {
        let Some(a0) = res[i].trace_atom() else {
            i += 1;
            continue;
        };
        let kind = res[i].kind;
        let mut j = i + 1;
        let mut prev = a0;
        while j < res.len() {
            let Some(a) = res[j].trace_atom() else { break };
            let same_chain = m.atoms[a as usize].chain == m.atoms[prev as usize].chain && res[j].kind == kind;
            if !same_chain || m.atoms[a as usize].position.distance(m.atoms[prev as usize].position) > max_trace_step(kind) {
                break;
            }
            prev = a;
            j += 1;
        }
        out.push(i..j);
        i = j;
    }
    out
}

/// Residue names of amino acids (standard, selenocysteine, pyrrolysine and common variants).
const AMINO: [&str; 28] = [
    "ALA", "ARG", "ASN", "ASP", "CYS", "GLN", "GLU", "GLY", "HIS", "ILE", "LEU", "LYS", "MET", "PHE", "PRO", "SER", "THR", "TRP", "TYR", "VAL", "SEC", "PYL",
    "MSE", "HID", "HIE", "HIP", "CYX", "ASX",
];
const NUCLEIC: [&str; 13] = ["A", "C", "G", "U", "T", "I", "DA", "DC", "DG", "DT", "DU", "DI", "N"];

pub(crate) fn is_amino(res: &str) -> bool {
    AMINO.contains(&res)
}
pub(crate) fn is_nucleic(res: &str) -> bool {
    NUCLEIC.contains(&res)
}

/// Per-atom rainbow colours: each chain's polymer residues from blue (N / 5' end) to red (C /
/// 3' end); other atoms grey.
pub fn rainbow_atom_colors(m: &Molecule) -> Vec<[f32; 3]> {
    let res = residues(m);
    let mut out = vec![[0.6, 0.6, 0.6]; m.atoms.len()];
    let mut by_chain: HashMap<&str, Vec<usize>> = HashMap::new();
    for (k, r) in res.iter().enumerate().filter(|(_, r)| r.kind != Polymer::Other) {
        by_chain.entry(m.atoms[r.first as usize].chain.as_str()).or_default().push(k);
    }
    for list in by_chain.values() {
        let n = list.len().max(2) - 1;
        for (j, &k) in list.iter().enumerate() {
            let c = rainbow(j as f32 / n as f32);
            out[res[k].first as usize..res[k].end as usize].fill(c);
        }
    }
    out
}

/// Hue ramp blue -> cyan -> green -> yellow -> red for x in [0, 1].
pub fn rainbow(x: f32) -> [f32; 3] {
    let h = (1.0 - x.clamp(0.0, 1.0)) * 240.0 / 60.0;
    let f = h - h.floor();
    match h as u32 {
        0 => [1.0, f, 0.0],
        1 => [1.0 - f, 1.0, 0.0],
        2 => [0.0, 1.0, f],
        3 => [0.0, 1.0 - f, 1.0],
        _ => [0.0, 0.0, 1.0],
    }
}
