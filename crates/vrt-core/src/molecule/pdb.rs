//! PDB format reader (wwPDB "Atomic Coordinate Entry Format" v3.3, fixed columns).
//!
//! Read: `ATOM`/`HETATM` (columns 7-11 serial, 13-16 name, 17 altLoc, 18-20 resName, 22 chainID,
//! 23-26 resSeq, 27 iCode, 31-54 x y z, 55-60 occupancy, 61-66 B, 77-78 element), `MODEL`/`ENDMDL`,
//! `CONECT` (columns 7-11 and the bonded atoms in 12-16, 17-21, 22-26, 27-31), `REMARK 350` BIOMT
//! assemblies and `END`; everything else (`TER` included) is skipped. Lines may be shorter than
//! 80 columns and end in CRLF. Serial and residue numbers in hybrid-36 (`A0000` = 100000, as
//! written for files of more than 99,999 atoms) are decoded.
//!
//! Without columns 77-78 the element comes from the atom name, which by convention holds the
//! element right-justified in columns 13-14: " CA " is a carbon alpha, "CA  " calcium. When
//! column 13 is blank or a digit the element is column 14; when it is a letter, a valid two-letter
//! symbol in 13-14 is taken where the whole name is that symbol ("CA", "FE", "SE") or the record
//! is a HETATM not starting with H ("FE1 ", "CL2 "), else the single letter in column 13 (which
//! covers 4-character hydrogen names such as "HD21").

use glam::{Mat4, Vec3, Vec4};

use super::{bonds, owned, parse_f32, resolve_altlocs, Assembly, AssemblyPart, Atom, Element, Molecule, MoleculeOptions};
use crate::LoadErrorKind;

/// 1-based inclusive columns `from..=to` of a line, clipped to the line (empty when it is shorter).
fn col(line: &[u8], from: usize, to: usize) -> &[u8] {
    let a = from.saturating_sub(1).min(line.len());
    let b = to.min(line.len()).max(a);
    &line[a..b]
}

/// A hybrid-36 number of `width` characters (plain decimal included); `None` if it is neither.
pub fn hybrid36(field: &[u8], width: u32) -> Option<i64> {
    let t = field.trim_ascii();
    if let Some(v) = super::parse_int(t) {
        return Some(v);
    }
    if t.len() != width as usize {
        return None;
    }
    let upper = t[0].is_ascii_uppercase();
    let lower = t[0].is_ascii_lowercase();
    if !upper && !lower {
        return None;
    }
    let mut v: i64 = 0;
    for &c in t {
        let d = match c {
            b'0'..=b'9' => c - b'0',
            b'A'..=b'Z' if upper => c - b'A' + 10,
            b'a'..=b'z' if lower => c - b'a' + 10,
            _ => return None,
        } as i64;
        v = v * 36 + d;
    }
    let p36 = 36i64.pow(width - 1);
    let p10 = 10i64.pow(width);
    Some(if upper { v - 10 * p36 + p10 } else { v + 16 * p36 + p10 })
}

/// The element of an ATOM/HETATM line (see the module comment).
fn element_of(line: &[u8], hetero: bool) -> Element {
    let sym = col(line, 77, 78).trim_ascii();
    if !sym.is_empty() && sym.iter().all(u8::is_ascii_alphabetic) {
        if let Some(e) = Element::from_symbol_bytes(sym) {
            return e;
        }
    }
    let name = col(line, 13, 16);
    let n = |i: usize| name.get(i).copied().unwrap_or(b' ');
    let (c0, c1) = (n(0), n(1));
    if c0 == b' ' || c0.is_ascii_digit() {
        return if c1.is_ascii_alphabetic() { Element::from_symbol_bytes(&[c1]).unwrap_or(Element::UNKNOWN) } else { Element::UNKNOWN };
    }
    if !c0.is_ascii_alphabetic() {
        return Element::UNKNOWN;
    }
    if c1.is_ascii_alphabetic() {
        if let Some(e) = Element::from_symbol_bytes(&[c0, c1]) {
            let whole = name.trim_ascii().len() == 2;
            if whole || (hetero && !c0.eq_ignore_ascii_case(&b'H')) {
                return e;
            }
        }
    }
    Element::from_symbol_bytes(&[c0]).unwrap_or(Element::UNKNOWN)
}

/// REMARK 350 state: assemblies being built.
#[derive(Default)]
struct Remark350 {
    assemblies: Vec<Assembly>,
    /// Rows of the BIOMT matrix being read: serial and rows 1..=3.
    rows: [Option<[f32; 4]>; 3],
    /// Whether the last line was an `APPLY`/`AND CHAINS` line (consecutive lines extend one part).
    in_chains: bool,
    /// Assemblies that cannot be built (id, reason): a singular BIOMT operator.
    errors: Vec<(String, String)>,
}

impl Remark350 {
    fn line(&mut self, line: &[u8], lineno: usize) -> Result<(), LoadErrorKind> {
        let rest = col(line, 11, line.len()).trim_ascii();
        let text = std::str::from_utf8(rest).unwrap_or("");
        if let Some(id) = text.strip_prefix("BIOMOLECULE:") {
            self.assemblies.push(Assembly { id: id.trim().to_string(), ..Default::default() });
            self.rows = [None; 3];
            self.in_chains = false;
            return Ok(());
        }
        let chains = text.split_once("APPLY THE FOLLOWING TO CHAINS:").or_else(|| text.split_once("AND CHAINS:")).map(|(_, c)| c);
        if let Some(list) = chains {
            let extend = self.in_chains;
            let asm = self.current();
            if !extend || asm.parts.is_empty() {
                asm.parts.push(AssemblyPart::default());
            }
            let part = asm.parts.last_mut().expect("a part was just pushed");
            part.chains.extend(list.split([',', ' ']).map(str::trim).filter(|c| !c.is_empty()).map(str::to_string));
            self.in_chains = true;
            return Ok(());
        }
        if let Some(r) = text.strip_prefix("BIOMT") {
            self.in_chains = false;
            let mut tok = r.split_ascii_whitespace();
            let k = match tok.next() {
                Some("1") => 0,
                Some("2") => 1,
                Some("3") => 2,
                _ => return Err(LoadErrorKind::BadData(format!("line {lineno}: REMARK 350 BIOMT row number is not 1, 2 or 3"))),
            };
            let _serial = tok.next();
            let mut v = [0.0f32; 4];
            for x in v.iter_mut() {
                *x = tok
                    .next()
                    .and_then(|t| parse_f32(t.as_bytes()))
                    .ok_or_else(|| LoadErrorKind::BadData(format!("line {lineno}: REMARK 350 BIOMT{} needs 3 matrix numbers and a translation", k + 1)))?;
            }
            self.rows[k] = Some(v);
            if k == 2 {
                if let [Some(a), Some(b), Some(c)] = self.rows {
                    let serial = r.split_ascii_whitespace().nth(1).unwrap_or("?").to_string();
                    let m = Mat4::from_cols(
                        Vec4::new(a[0], b[0], c[0], 0.0),
                        Vec4::new(a[1], b[1], c[1], 0.0),
                        Vec4::new(a[2], b[2], c[2], 0.0),
                        Vec4::new(a[3], b[3], c[3], 1.0),
                    );
                    if let Some(why) = super::operator_problem(&m) {
                        let id = self.current().id.clone();
                        if !self.errors.iter().any(|(a, _)| *a == id) {
                            self.errors.push((id, format!("REMARK 350 BIOMT operator {} (line {lineno}) {why}", super::quote_short(&serial))));
                        }
                    }
                    let asm = self.current();
                    if asm.parts.is_empty() {
                        asm.parts.push(AssemblyPart::default());
                    }
                    asm.parts.last_mut().expect("a part exists").operators.push(m);
                    asm.operators.push(m);
                } else {
                    return Err(LoadErrorKind::BadData(format!("line {lineno}: REMARK 350 BIOMT3 without BIOMT1 and BIOMT2 before it")));
                }
                self.rows = [None; 3];
            }
            return Ok(());
        }
        self.in_chains = false;
        Ok(())
    }

    /// The assemblies that can be built and the (id, reason) of those that cannot.
    fn finish(self) -> (Vec<Assembly>, Vec<(String, String)>) {
        let errors = self.errors;
        let ok = self.assemblies.into_iter().filter(|a| !a.operators.is_empty() && !errors.iter().any(|(id, _)| *id == a.id)).collect();
        (ok, errors)
    }

    /// The assembly being read (one without a `BIOMOLECULE` line gets id "1").
    fn current(&mut self) -> &mut Assembly {
        if self.assemblies.is_empty() {
            self.assemblies.push(Assembly { id: "1".into(), ..Default::default() });
        }
        self.assemblies.last_mut().expect("an assembly was just pushed")
    }
}

/// Parses PDB text (the bytes of a `.pdb`/`.ent` file, decompressed); `name` names the molecule.
pub fn parse_pdb(text: &[u8], name: &str, opts: &MoleculeOptions) -> Result<Molecule, LoadErrorKind> {
    let mut atoms: Vec<Atom> = Vec::new();
    let mut alt: Vec<u8> = Vec::new();
    let mut conect: Vec<[i64; 2]> = Vec::new();
    let mut remark = Remark350::default();
    let mut models: Vec<i64> = Vec::new();
    let mut current_model: Option<i64> = None;
    // The model whose atoms are kept: fixed by `opts.model`, else by the first atom's model.
    let mut target: Option<i64> = opts.model.map(i64::from);
    let mut any_atom = false;
    // MODEL/ENDMDL oddities, reported instead of merged silently: whether a MODEL block is
    // open, the line of each model number's first MODEL, and what was skipped.
    let mut in_model = false;
    let mut model_line: std::collections::HashMap<i64, usize> = std::collections::HashMap::new();
    let mut warnings: Vec<String> = Vec::new();
    let mut outside = (0usize, 0usize); // atoms after ENDMDL outside any MODEL: count, first line
    let mut repeated = (0usize, 0usize); // atoms of a repeated MODEL number: count, first line
    let mut skip_block = false;
    let mut frames = super::models::ModelFrames::default();

    for (i, raw) in text.split(|&c| c == b'\n').enumerate() {
        let lineno = i + 1;
        let line = raw.strip_suffix(b"\r").unwrap_or(raw);
        let hetero = line.starts_with(b"HETATM");
        if hetero || line.starts_with(b"ATOM") {
            any_atom = true;
            if !models.is_empty() && !in_model {
                outside.1 = if outside.0 == 0 { lineno } else { outside.1 };
                outside.0 += 1;
                continue;
            }
            if skip_block {
                repeated.1 = if repeated.0 == 0 { lineno } else { repeated.1 };
                repeated.0 += 1;
                continue;
            }
            let model = current_model.unwrap_or(1);
            match target {
                None => target = Some(model),
                Some(t) if t != model => {
                    // Later models are frames of the first (only when no model was asked for).
                    if opts.model.is_none() {
                        let (name, res) = atom_names(line);
                        frames.push(lineno, model, Vec3::from(coordinates(line, lineno)?), name, res, &atoms)?;
                    }
                    continue;
                }
                _ => {}
            }
            let xyz = coordinates(line, lineno)?;
            let serial = hybrid36(col(line, 7, 11), 5).unwrap_or(atoms.len() as i64 + 1);
            let altloc = col(line, 17, 17).first().copied().filter(|&c| c != b' ').unwrap_or(0);
            let icode = col(line, 27, 27).first().copied().filter(|c| c.is_ascii_graphic()).map_or(' ', char::from);
            atoms.push(Atom {
                position: Vec3::from(xyz),
                element: element_of(line, hetero),
                name: owned(col(line, 13, 16)),
                residue_name: owned(col(line, 18, 20)),
                residue_seq: hybrid36(col(line, 23, 26), 4).and_then(|v| i32::try_from(v).ok()).unwrap_or(0),
                insertion_code: icode,
                chain: owned(col(line, 22, 22)),
                b_factor: parse_f32(col(line, 61, 66)).unwrap_or(0.0),
                occupancy: parse_f32(col(line, 55, 60)).unwrap_or(1.0),
                hetero,
                serial,
            });
            alt.push(altloc);
        } else if line.starts_with(b"MODEL") {
            let n = super::parse_int(col(line, 7, line.len().min(80))).unwrap_or(models.len() as i64 + 1);
            in_model = true;
            skip_block = false;
            if let Some(&first) = model_line.get(&n) {
                warnings.push(format!("line {lineno}: a second MODEL {n} (the first is on line {first}); its atoms are not read"));
                skip_block = true;
                continue;
            }
            model_line.insert(n, lineno);
            models.push(n);
            current_model = Some(n);
            frames.start(n, lineno, atoms.len())?;
        } else if line.starts_with(b"ENDMDL") {
            if !in_model {
                warnings.push(format!("line {lineno}: ENDMDL without a MODEL before it; ignored"));
            }
            in_model = false;
            skip_block = false;
        } else if line.starts_with(b"CONECT") {
            if let Some(a) = hybrid36(col(line, 7, 11), 5) {
                for k in 0..4 {
                    if let Some(b) = hybrid36(col(line, 12 + 5 * k, 16 + 5 * k), 5) {
                        conect.push([a, b]);
                    }
                }
            }
        } else if line.starts_with(b"REMARK 350") {
            remark.line(line, lineno)?;
        } else if line.trim_ascii_end() == b"END" {
            break;
        }
    }

    if outside.0 > 0 {
        warnings.push(format!("{} ATOM/HETATM records after ENDMDL outside any MODEL (from line {}) are not read", outside.0, outside.1));
    }
    if repeated.0 > 0 {
        warnings.push(format!("{} ATOM/HETATM records of repeated MODEL numbers (from line {}) are not read", repeated.0, repeated.1));
    }
    if let Some(want) = opts.model {
        let present = if models.is_empty() { any_atom && want == 1 } else { models.contains(&i64::from(want)) };
        if !present {
            let list = if models.is_empty() { "one model without MODEL records".to_string() } else { format!("models {models:?}") };
            return Err(LoadErrorKind::BadData(format!("model {want} is not in the file (it has {list})")));
        }
    }
    if atoms.is_empty() {
        return Err(LoadErrorKind::BadData("no atoms (no ATOM or HETATM records)".into()));
    }

    frames.finish(atoms.len())?;
    let keep = resolve_altlocs(&atoms, &alt, opts.altloc);
    let trajectory = frames.into_trajectory(&atoms, &keep);
    let atoms: Vec<Atom> = if keep.len() == atoms.len() {
        atoms
    } else {
        let mut slots: Vec<Option<Atom>> = atoms.into_iter().map(Some).collect();
        keep.iter().filter_map(|&i| slots[i].take()).collect()
    };

    // CONECT serials to indices of the kept atoms (the first atom of a duplicated serial wins).
    let mut by_serial = std::collections::HashMap::with_capacity(atoms.len());
    for (i, a) in atoms.iter().enumerate() {
        by_serial.entry(a.serial).or_insert(i as u32);
    }
    let file_bonds: Vec<[u32; 2]> = conect.iter().filter_map(|&[a, b]| Some([*by_serial.get(&a)?, *by_serial.get(&b)?])).collect();
    let (bonds, bond_source, notes) = bonds::bond_policy(&atoms, file_bonds, opts.distance_bonds);
    warnings.extend(notes.warnings());

    let (assemblies, assembly_errors) = remark.finish();
    let secondary = super::secondary::from_pdb_text(text)?;
    Ok(Molecule {
        name: name.to_string(),
        atoms,
        bonds,
        bond_source,
        assemblies,
        model_count: models.len().max(1) as u32,
        source: None,
        warnings,
        assembly_errors,
        secondary,
        trajectory,
        ..Default::default()
    })
}

/// The coordinates (columns 31-54) of an ATOM/HETATM line.
pub(crate) fn coordinates(line: &[u8], lineno: usize) -> Result<[f32; 3], LoadErrorKind> {
    if line.len() < 54 {
        return Err(LoadErrorKind::Truncated(format!(
            "line {lineno}: the {} record ends at column {}, before the end of its coordinates (columns 31-54)",
            if line.starts_with(b"HETATM") { "HETATM" } else { "ATOM" },
            line.len()
        )));
    }
    let mut xyz = [0.0f32; 3];
    for (k, v) in xyz.iter_mut().enumerate() {
        let f = col(line, 31 + 8 * k, 38 + 8 * k);
        *v = parse_f32(f).ok_or_else(|| {
            LoadErrorKind::BadData(format!(
                "line {lineno}: the {} coordinate {:?} (columns {}-{}) is not a number",
                ["x", "y", "z"][k],
                String::from_utf8_lossy(f).trim(),
                31 + 8 * k,
                38 + 8 * k
            ))
        })?;
    }
    Ok(xyz)
}

/// Atom name (columns 13-16) and residue name (18-20) of an ATOM/HETATM line, trimmed.
pub(crate) fn atom_names(line: &[u8]) -> (&[u8], &[u8]) {
    (col(line, 13, 16).trim_ascii(), col(line, 18, 20).trim_ascii())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hybrid36_numbers() {
        assert_eq!(hybrid36(b"99999", 5), Some(99999));
        assert_eq!(hybrid36(b"A0000", 5), Some(100000));
        assert_eq!(hybrid36(b"A0001", 5), Some(100001));
        assert_eq!(hybrid36(b"ZZZZZ", 5), Some(100000 + 26 * 36i64.pow(4) - 1));
        assert_eq!(hybrid36(b"a0000", 5), Some(100000 + 26 * 36i64.pow(4)));
        assert_eq!(hybrid36(b"A000", 4), Some(10000));
        assert_eq!(hybrid36(b" -12", 4), Some(-12));
        assert_eq!(hybrid36(b"A0a00", 5), None);
        assert_eq!(hybrid36(b"", 5), None);
    }

    #[test]
    fn element_from_name_columns() {
        let l = |name: &str, het: bool| {
            let s = format!("{:6}    1 {name:4} XXX A   1       0.000   0.000   0.000", if het { "HETATM" } else { "ATOM" });
            element_of(s.as_bytes(), het).symbol()
        };
        assert_eq!(l(" CA ", false), "C");
        assert_eq!(l("CA  ", true), "Ca");
        assert_eq!(l("FE1 ", true), "Fe");
        assert_eq!(l("HD21", false), "H");
        assert_eq!(l("1HG1", false), "H");
        assert_eq!(l(" OG1", false), "O");
        assert_eq!(l("SE  ", false), "Se");
        assert_eq!(l("HG  ", true), "Hg");
        assert_eq!(l("HO2'", true), "H");
        assert_eq!(l("    ", false), "X");
    }
}
