//! Secondary structure: helices and strands as the file records them (PDB `HELIX` / `SHEET`,
//! mmCIF `struct_conf` / `struct_sheet_range`), or as computed from the backbone hydrogen bonds
//! by the DSSP rule ([`dssp`]) where the file has none.

pub mod dssp;

use std::collections::HashMap;

use super::backbone::{Polymer, Residue};
use super::mmcif::cif::Block;
use super::{parse_int, Molecule};
use crate::LoadErrorKind;

/// Secondary structure of one residue, as a cartoon draws it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum SecondaryKind {
    /// Any helix (alpha, 3-10, pi).
    Helix,
    /// A strand of a beta sheet.
    Strand,
    /// Neither (loops, turns, isolated bridges).
    #[default]
    Coil,
}

/// A residue range of one chain, in the file's author numbering (as [`super::Atom`] stores it).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SecondaryRange {
    pub kind: SecondaryKind,
    pub chain: String,
    /// (residue number, insertion code `' '` for none) of the first and the last residue.
    pub start: (i32, char),
    pub end: (i32, char),
}

/// Where the secondary structure of a cartoon comes from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SecondarySource {
    /// The file's records where it has any, else computed.
    #[default]
    Auto,
    /// The file's records only (no helices or strands without records).
    File,
    /// Computed from the backbone hydrogen bonds, ignoring the file's records.
    Computed,
}

fn icode(b: Option<&u8>) -> char {
    match b {
        Some(&c) if c != b' ' && c.is_ascii_graphic() => c as char,
        _ => ' ',
    }
}

/// The `HELIX` and `SHEET` records of PDB text (1-based columns of the PDB format: HELIX start
/// chain 20, number 22-25, insertion 26, end chain 32, number 34-37, insertion 38; SHEET start
/// chain 22, number 23-26, insertion 27, end chain 33, number 34-37, insertion 38). A record
/// whose residue numbers do not parse is an error naming its line.
pub fn from_pdb_text(text: &[u8]) -> Result<Vec<SecondaryRange>, LoadErrorKind> {
    let mut out = Vec::new();
    for (i, raw) in text.split(|&c| c == b'\n').enumerate() {
        let (helix, sheet) = (raw.starts_with(b"HELIX "), raw.starts_with(b"SHEET "));
        if !helix && !sheet {
            continue;
        }
        let line = raw.strip_suffix(b"\r").unwrap_or(raw);
        let col = |a: usize, b: usize| line.get(a - 1..b.min(line.len())).unwrap_or(b"");
        let (c0, n0, i0, c1, n1, i1) = if helix { (20, (22, 25), 26, 32, (34, 37), 38) } else { (22, (23, 26), 27, 33, (34, 37), 38) };
        let what = if helix { "HELIX" } else { "SHEET" };
        let bad = |field: &str| LoadErrorKind::BadData(format!("line {}: {what} record: {field}", i + 1));
        let start = parse_int(col(n0.0, n0.1)).ok_or_else(|| bad("the first residue number (columns 22-25 / 23-26) is not a number"))?;
        let end = parse_int(col(n1.0, n1.1)).ok_or_else(|| bad("the last residue number (columns 34-37) is not a number"))?;
        let chain = super::owned(col(c0, c0));
        let end_chain = super::owned(col(c1, c1));
        if chain != end_chain {
            return Err(bad(&format!("starts in chain {chain:?} and ends in chain {end_chain:?}")));
        }
        out.push(SecondaryRange {
            kind: if helix { SecondaryKind::Helix } else { SecondaryKind::Strand },
            chain,
            start: (start as i32, icode(line.get(i0 - 1))),
            end: (end as i32, icode(line.get(i1 - 1))),
        });
    }
    Ok(out)
}

/// The helices (`struct_conf` rows whose `conf_type_id` starts with `HELX`) and strands
/// (`struct_sheet_range`) of an mmCIF block, in author numbering (`beg_auth_*`, falling back to
/// the label columns).
pub fn from_mmcif(block: &Block) -> Result<Vec<SecondaryRange>, LoadErrorKind> {
    let mut out = Vec::new();
    for (cat, kind) in [("struct_conf", SecondaryKind::Helix), ("struct_sheet_range", SecondaryKind::Strand)] {
        let Some(c) = block.category(cat) else { continue };
        let ty = c.column("conf_type_id");
        let col = |a: &str, b: &str| c.column(a).or_else(|| c.column(b));
        let (bc, bn, bi) = (col("beg_auth_asym_id", "beg_label_asym_id"), col("beg_auth_seq_id", "beg_label_seq_id"), c.column("pdbx_beg_PDB_ins_code"));
        let (ec, en, ei) = (col("end_auth_asym_id", "end_label_asym_id"), col("end_auth_seq_id", "end_label_seq_id"), c.column("pdbx_end_PDB_ins_code"));
        for r in 0..c.rows() {
            if kind == SecondaryKind::Helix && !c.str(r, ty).is_some_and(|t| t.len() >= 4 && t[..4].eq_ignore_ascii_case(b"HELX")) {
                continue;
            }
            let bad = |f: &str| LoadErrorKind::BadData(format!("_{cat} row {}: {f}", r + 1));
            let num = |k| c.str(r, k).and_then(parse_int).ok_or_else(|| bad("a residue number is missing or not a number"));
            let (s, e) = (num(bn)?, num(en)?);
            let chain = super::owned(c.str(r, bc).ok_or_else(|| bad("the chain is missing"))?);
            let end_chain = super::owned(c.str(r, ec).ok_or_else(|| bad("the chain is missing"))?);
            if chain != end_chain {
                return Err(bad(&format!("starts in chain {chain:?} and ends in chain {end_chain:?}")));
            }
            let ins = |k| icode(c.str(r, k).and_then(|v| v.first()));
            out.push(SecondaryRange { kind, chain, start: (s as i32, ins(bi)), end: (e as i32, ins(ei)) });
        }
    }
    Ok(out)
}

/// Per-residue secondary structure (one entry per residue of `res`) from the file's ranges:
/// each range marks the residues of its chain from its first to its last residue in file
/// order. Ranges naming residues that are not in the model are skipped.
pub fn from_ranges(m: &Molecule, res: &[Residue], ranges: &[SecondaryRange]) -> Vec<SecondaryKind> {
    let mut out = vec![SecondaryKind::Coil; res.len()];
    let mut index: HashMap<(&str, i32, char), usize> = HashMap::with_capacity(res.len());
    for (k, r) in res.iter().enumerate() {
        let a = &m.atoms[r.first as usize];
        index.entry((a.chain.as_str(), a.residue_seq, a.insertion_code)).or_insert(k);
    }
    for g in ranges {
        let (Some(&s), Some(&e)) = (index.get(&(g.chain.as_str(), g.start.0, g.start.1)), index.get(&(g.chain.as_str(), g.end.0, g.end.1))) else {
            continue;
        };
        if s <= e {
            for (k, o) in out.iter_mut().enumerate().take(e + 1).skip(s) {
                if res[k].kind == Polymer::Protein {
                    *o = g.kind;
                }
            }
        }
    }
    out
}

/// Per-residue secondary structure by `source` (see [`SecondarySource`]).
pub fn assign(m: &Molecule, res: &[Residue], source: SecondarySource) -> Vec<SecondaryKind> {
    match source {
        SecondarySource::File => from_ranges(m, res, &m.secondary),
        SecondarySource::Computed => dssp::assign(m, res),
        SecondarySource::Auto if m.secondary.is_empty() => dssp::assign(m, res),
        SecondarySource::Auto => from_ranges(m, res, &m.secondary),
    }
}

/// Per-atom colours by secondary structure (helix red, strand yellow, coil and non-polymer
/// grey-white), the file's records or else the computed rule.
pub fn atom_colors(m: &Molecule) -> Vec<[f32; 3]> {
    let res = super::backbone::residues(m);
    let ss = assign(m, &res, SecondarySource::Auto);
    let mut out = vec![COIL_COLOR; m.atoms.len()];
    for (r, k) in res.iter().zip(ss) {
        out[r.first as usize..r.end as usize].fill(kind_color(k));
    }
    out
}

const COIL_COLOR: [f32; 3] = [0.85, 0.85, 0.85];

/// The colour of a secondary-structure kind (linear RGB).
pub fn kind_color(k: SecondaryKind) -> [f32; 3] {
    match k {
        SecondaryKind::Helix => [0.85, 0.12, 0.25],
        SecondaryKind::Strand => [0.95, 0.80, 0.10],
        SecondaryKind::Coil => COIL_COLOR,
    }
}
