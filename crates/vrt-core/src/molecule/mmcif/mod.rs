//! PDBx/mmCIF reader: a small CIF 1.1 tokenizer and the categories a viewer needs.
//!
//! The tokenizer ([`CifTokens`]) follows the CIF 1.1 syntax: `data_` blocks, `loop_`, `_tags`,
//! `#` comments, unquoted values, `'single'` and `"double"` quoted values where a quote ends the
//! value only when whitespace (or the end of the file) follows it (`'O5' A'` is `O5' A`), and
//! text fields from a `;` at the start of a line to the next line starting with `;`. Unquoted `.`
//! (inapplicable) and `?` (unknown) read as missing values; quoted ones are plain strings.
//! Values are slices of the input, so reading allocates per row, not per token.
//!
//! Only the first data block is read. Categories used:
//! - `_atom_site`: columns found by name, in any order. Chain and residue number prefer the
//!   author ids (`auth_asym_id`, `auth_seq_id`), as viewers show them; names prefer
//!   `auth_atom_id`/`auth_comp_id`, falling back to the `label_` ones.
//! - `_struct_conn`: bonds of type `covale` (and its `covale_*` variants) and `disulf`; metal
//!   coordination (`metalc`), hydrogen bonds (`hydrog`) and the rest are not bonds here, nor are
//!   connections between different symmetry copies (`ptnr1_symmetry` != `ptnr2_symmetry`).
//!   Partners are found by label asym id, author residue number (label residue number where the
//!   author one is missing), insertion code and label atom name.
//! - `_pdbx_struct_assembly_gen` with `_pdbx_struct_oper_list`: assemblies (see
//!   [`super::AssemblyPart`] for the operator order, [`assembly`] for the caps and for how an
//!   assembly that cannot be built is refused only when asked for).
//!
//! The tokenizer and the block reader are in [`cif`].

mod assembly;
pub mod cif;

use std::collections::HashMap;

use glam::Vec3;

pub use assembly::{parse_oper_expression, MAX_ASSEMBLY_OPERATORS, MAX_FILE_OPERATORS};
pub use cif::{parse_first_block, Block, Category, CifTokens, Token, Value};

use super::{bonds, owned, parse_int, resolve_altlocs, Atom, Element, Molecule, MoleculeOptions};
use crate::LoadErrorKind;

/// A CIF number: decimal with an optional standard uncertainty in parentheses (`1.234(5)`).
fn num(v: Option<&[u8]>) -> Option<f32> {
    let b = v?;
    let b = match b.iter().position(|&c| c == b'(') {
        Some(p) => &b[..p],
        None => b,
    };
    super::parse_f32(b)
}

/// Label asym id, label seq id, auth seq id, insertion code and label atom name of an atom.
type SiteKey<'a> = [Option<&'a [u8]>; 5];

/// Atom rows kept from `_atom_site`, with what struct_conn and assemblies need.
struct SiteRows<'a> {
    atoms: Vec<Atom>,
    /// Later models, as frames of the first (only when no model was asked for).
    frames: super::models::ModelFrames,
    alt: Vec<u8>,
    keys: Vec<SiteKey<'a>>,
}

fn letters_element(b: &[u8]) -> Option<Element> {
    let n = b.iter().take_while(|c| c.is_ascii_alphabetic()).count();
    Element::from_symbol_bytes(&b[..n])
}

/// Element from an atom name when `type_symbol` is missing: the leading letters (digits
/// skipped), two letters only where the whole name is a two-letter symbol.
fn element_from_name(name: &[u8]) -> Element {
    let t: &[u8] = {
        let k = name.iter().take_while(|c| c.is_ascii_digit()).count();
        &name[k..]
    };
    if t.len() == 2 {
        if let Some(e) = Element::from_symbol_bytes(t) {
            return e;
        }
    }
    t.first().and_then(|&c| Element::from_symbol_bytes(&[c])).unwrap_or(Element::UNKNOWN)
}

fn read_atom_site<'a>(site: &Category<'a>, opts: &MoleculeOptions) -> Result<(SiteRows<'a>, Vec<i64>), LoadErrorKind> {
    let c = |n: &str| site.column(n);
    let (cx, cy, cz) = (c("Cartn_x"), c("Cartn_y"), c("Cartn_z"));
    if cx.is_none() || cy.is_none() || cz.is_none() {
        return Err(LoadErrorKind::BadData("_atom_site has no Cartn_x/Cartn_y/Cartn_z columns".into()));
    }
    let group = c("group_PDB");
    let id = c("id");
    let type_symbol = c("type_symbol");
    let label_atom = c("label_atom_id");
    let auth_atom = c("auth_atom_id");
    let label_comp = c("label_comp_id");
    let auth_comp = c("auth_comp_id");
    let label_asym = c("label_asym_id");
    let auth_asym = c("auth_asym_id");
    let label_seq = c("label_seq_id");
    let auth_seq = c("auth_seq_id");
    let ins = c("pdbx_PDB_ins_code");
    let alt_id = c("label_alt_id");
    let occ = c("occupancy");
    let b_iso = c("B_iso_or_equiv");
    let model_col = c("pdbx_PDB_model_num");

    let rows = site.rows();
    let mut models: Vec<i64> = Vec::new();
    let mut last_model: Option<i64> = None;
    let mut target: Option<i64> = opts.model.map(i64::from);
    let mut out = SiteRows {
        atoms: Vec::with_capacity(rows),
        frames: super::models::ModelFrames::new("_atom_site row"),
        alt: Vec::with_capacity(rows),
        keys: Vec::with_capacity(rows),
    };
    for r in 0..rows {
        let model = match model_col {
            Some(_) => parse_int(site.str(r, model_col).unwrap_or(b"1")).unwrap_or(1),
            None => 1,
        };
        if last_model != Some(model) {
            last_model = Some(model);
            if !models.contains(&model) {
                models.push(model);
            }
        }
        let coord = |col: Option<usize>, axis: &str| {
            num(site.str(r, col)).ok_or_else(|| {
                let shown = site.str(r, col).map(|b| String::from_utf8_lossy(b).into_owned()).unwrap_or_else(|| "?".into());
                LoadErrorKind::BadData(format!("_atom_site row {}: Cartn_{axis} {shown:?} is not a number", r + 1))
            })
        };
        let name_b = site.str(r, auth_atom).or_else(|| site.str(r, label_atom)).unwrap_or(b"");
        match target {
            None => target = Some(model),
            Some(t) if t != model => {
                if opts.model.is_none() {
                    let position = Vec3::new(coord(cx, "x")?, coord(cy, "y")?, coord(cz, "z")?);
                    let res = site.str(r, auth_comp).or_else(|| site.str(r, label_comp)).unwrap_or(b"");
                    out.frames.push(r + 1, model, position, name_b.trim_ascii(), res.trim_ascii(), &out.atoms)?;
                }
                continue;
            }
            _ => {}
        }
        let position = Vec3::new(coord(cx, "x")?, coord(cy, "y")?, coord(cz, "z")?);
        let element = site.str(r, type_symbol).and_then(letters_element).unwrap_or_else(|| element_from_name(name_b));
        let seq =
            site.str(r, auth_seq).and_then(parse_int).or_else(|| site.str(r, label_seq).and_then(parse_int)).and_then(|v| i32::try_from(v).ok()).unwrap_or(0);
        let icode = site.str(r, ins).and_then(|b| b.first().copied()).filter(u8::is_ascii_graphic).map_or(' ', char::from);
        let serial = site.str(r, id).and_then(parse_int).unwrap_or(r as i64 + 1);
        out.atoms.push(Atom {
            position,
            element,
            name: owned(name_b),
            residue_name: owned(site.str(r, auth_comp).or_else(|| site.str(r, label_comp)).unwrap_or(b"")),
            residue_seq: seq,
            insertion_code: icode,
            chain: owned(site.str(r, auth_asym).or_else(|| site.str(r, label_asym)).unwrap_or(b"")),
            b_factor: num(site.str(r, b_iso)).unwrap_or(0.0),
            occupancy: num(site.str(r, occ)).unwrap_or(1.0),
            hetero: site.str(r, group).is_some_and(|g| g.eq_ignore_ascii_case(b"HETATM")),
            serial,
        });
        out.alt.push(site.str(r, alt_id).and_then(|b| b.first().copied()).unwrap_or(0));
        out.keys.push([
            site.str(r, label_asym),
            site.str(r, label_seq),
            site.str(r, auth_seq),
            site.str(r, ins),
            site.str(r, label_atom).or_else(|| site.str(r, auth_atom)),
        ]);
    }
    Ok((out, models))
}

/// Key of an atom for `struct_conn` partners: label asym, residue number, insertion code, atom.
type ConnKey<'a> = (&'a [u8], &'a [u8], &'a [u8], &'a [u8]);

/// [`ConnKey`] from (label asym, label seq, auth seq, insertion code, label atom).
fn conn_key<'a>(k: SiteKey<'a>, use_auth: bool, use_ins: bool) -> ConnKey<'a> {
    let seq = if use_auth { k[2] } else { k[1] };
    let ins = if use_ins { k[3].unwrap_or(b"") } else { b"" };
    (k[0].unwrap_or(b""), seq.unwrap_or(b""), ins, k[4].unwrap_or(b""))
}

/// FNV-1a (Fowler, Noll, Vo), for the short byte-string keys of the `struct_conn` index: hashing
/// every atom's key with std's SipHash cost about 10 ms for 50k atoms.
#[derive(Clone, Copy, Default)]
struct Fnv;

struct FnvHasher(u64);

impl std::hash::BuildHasher for Fnv {
    type Hasher = FnvHasher;
    fn build_hasher(&self) -> FnvHasher {
        FnvHasher(0xcbf2_9ce4_8422_2325)
    }
}

impl std::hash::Hasher for FnvHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ b as u64).wrapping_mul(0x0100_0000_01b3);
        }
    }
}

/// `struct_conn` bonds between kept atoms (see the module comment for which are taken).
fn struct_conn_bonds<'a>(conn: &Category<'a>, keys: &[SiteKey<'a>]) -> Vec<[u32; 2]> {
    let ty = conn.column("conn_type_id");
    let cols = |p: char| {
        let n = |s: &str| conn.column(&s.replace('#', &p.to_string()));
        [n("ptnr#_label_asym_id"), n("ptnr#_label_seq_id"), n("ptnr#_auth_seq_id"), n("pdbx_ptnr#_PDB_ins_code"), n("ptnr#_label_atom_id"), n("ptnr#_symmetry")]
    };
    let (p1, p2) = (cols('1'), cols('2'));
    // Match on the author residue number where both tables have it.
    let use_auth = p1[2].is_some() && p2[2].is_some() && keys.iter().any(|k| k[2].is_some());
    let use_ins = p1[3].is_some() && p2[3].is_some();
    let mut index: HashMap<ConnKey<'a>, u32, Fnv> = HashMap::with_capacity_and_hasher(keys.len(), Fnv);
    for (i, k) in keys.iter().enumerate() {
        index.entry(conn_key(*k, use_auth, use_ins)).or_insert(i as u32);
    }
    let mut out = Vec::new();
    for r in 0..conn.rows() {
        let Some(t) = conn.str(r, ty) else { continue };
        let t = t.to_ascii_lowercase();
        if !(t.starts_with(b"covale") || t == b"disulf") {
            continue;
        }
        let (s1, s2) = (conn.str(r, p1[5]), conn.str(r, p2[5]));
        if s1.is_some() && s2.is_some() && s1 != s2 {
            continue;
        }
        let find = |p: &[Option<usize>; 6]| {
            let k = [conn.str(r, p[0]), conn.str(r, p[1]), conn.str(r, p[2]), conn.str(r, p[3]), conn.str(r, p[4])];
            index.get(&conn_key(k, use_auth, use_ins)).copied()
        };
        if let (Some(a), Some(b)) = (find(&p1), find(&p2)) {
            out.push([a, b]);
        }
    }
    out
}

/// Parses mmCIF text (the bytes of a `.cif` file, decompressed); `name` names the molecule.
pub fn parse_mmcif(text: &[u8], name: &str, opts: &MoleculeOptions) -> Result<Molecule, LoadErrorKind> {
    let block = parse_first_block(text)?;
    let site = block.category("atom_site").ok_or_else(|| LoadErrorKind::BadData("no atoms (no _atom_site category)".into()))?;
    let (mut rows, models) = read_atom_site(site, opts)?;
    rows.frames.finish(rows.atoms.len())?;
    if let Some(want) = opts.model {
        if !models.contains(&i64::from(want)) {
            return Err(LoadErrorKind::BadData(format!("model {want} is not in the file (it has models {models:?})")));
        }
    }
    if rows.atoms.is_empty() {
        return Err(LoadErrorKind::BadData("no atoms (_atom_site has no rows)".into()));
    }
    let keep = resolve_altlocs(&rows.atoms, &rows.alt, opts.altloc);
    let trajectory = std::mem::take(&mut rows.frames).into_trajectory(&rows.atoms, &keep);
    let (atoms, keys): (Vec<Atom>, Vec<SiteKey>) = if keep.len() == rows.atoms.len() {
        (rows.atoms, rows.keys)
    } else {
        let mut slots: Vec<Option<Atom>> = rows.atoms.into_iter().map(Some).collect();
        let keys = keep.iter().map(|&i| rows.keys[i]).collect();
        (keep.iter().filter_map(|&i| slots[i].take()).collect(), keys)
    };

    let file_bonds = block.category("struct_conn").map(|c| struct_conn_bonds(c, &keys)).unwrap_or_default();
    let (bonds, bond_source, notes) = bonds::bond_policy(&atoms, file_bonds, opts.distance_bonds);

    let mut chain_of: HashMap<&[u8], &[u8]> = HashMap::new();
    let (la, aa) = (site.column("label_asym_id"), site.column("auth_asym_id"));
    let mut last: Option<&[u8]> = None;
    for r in 0..site.rows() {
        if let (Some(l), Some(a)) = (site.str(r, la), site.str(r, aa)) {
            if last != Some(l) {
                chain_of.entry(l).or_insert(a);
                last = Some(l);
            }
        }
    }
    let (assemblies, assembly_errors) = assembly::assemblies(&block, &chain_of);
    let secondary = super::secondary::from_mmcif(&block)?;
    Ok(Molecule {
        name: name.to_string(),
        atoms,
        bonds,
        bond_source,
        assemblies,
        model_count: models.len().max(1) as u32,
        source: None,
        warnings: notes.warnings(),
        assembly_errors,
        secondary,
        trajectory,
        ..Default::default()
    })
}
