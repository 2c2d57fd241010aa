//! GROMACS `.gro` files: a title line, the atom count, one fixed-column line per atom and the
//! box line, repeated for every frame of a multi-frame file.
//!
//! Atom lines: columns 1-5 residue number, 6-10 residue name, 11-15 atom name, 16-20 atom number,
//! then x, y, z in nm (`%8.3f`; the field width is taken from the distance between the decimal
//! points of the first atom line, as GROMACS reads files of higher precision), and optional
//! velocities (ignored). The box line holds 3 numbers (a rectangular box: its edge lengths) or 9
//! (v1x v2y v3z v1y v1z v2x v2z v3x v3y), in nm. Positions and the box are read as Å (x 10).
//! GRO has no elements, chains or B-factors: the element is the atom name's first letter (two
//! letters where the atom is an ion named as its residue, `NA`, `CL`, `MG`, `ZN`, `CA`), the
//! chain is `A`. Later frames must list the same atoms; they become the molecule's trajectory.

use glam::Vec3;

use super::models::ModelFrames;
use super::trajectory::PeriodicBox;
use super::{bonds, owned, parse_f32, parse_int, Atom, Element, Molecule, MoleculeOptions};
use crate::LoadErrorKind;

fn element_of(name: &str, residue: &str) -> Element {
    let n = name.trim_start_matches(|c: char| c.is_ascii_digit());
    if n.len() == 2 && n.eq_ignore_ascii_case(residue) {
        if let Some(e) = Element::from_symbol_bytes(n.as_bytes()) {
            return e;
        }
    }
    n.bytes().next().and_then(|c| Element::from_symbol_bytes(&[c])).unwrap_or(Element::UNKNOWN)
}

/// The box line (nm) as a box in Å; `None` for an all-zero box.
fn parse_box(line: &[u8], lineno: usize) -> Result<Option<PeriodicBox>, LoadErrorKind> {
    let v: Vec<f32> = line
        .split(|c| c.is_ascii_whitespace())
        .filter(|t| !t.is_empty())
        .map(|t| parse_f32(t).ok_or_else(|| LoadErrorKind::BadData(format!("line {lineno}: the box line has {:?}, not a number", String::from_utf8_lossy(t)))))
        .collect::<Result<_, _>>()?;
    let b = match v.len() {
        3 => PeriodicBox::orthorhombic(Vec3::new(v[0], v[1], v[2]) * 10.0),
        9 => PeriodicBox { vectors: [Vec3::new(v[0], v[3], v[4]) * 10.0, Vec3::new(v[5], v[1], v[6]) * 10.0, Vec3::new(v[7], v[8], v[2]) * 10.0] },
        n => return Err(LoadErrorKind::BadData(format!("line {lineno}: the box line has {n} numbers, not 3 or 9"))),
    };
    Ok(b.is_valid().then_some(b))
}

/// Field width of the coordinates from the first atom line's decimal points.
fn field_width(line: &[u8], lineno: usize) -> Result<usize, LoadErrorKind> {
    let dots: Vec<usize> = line.iter().enumerate().skip(20).filter(|(_, &c)| c == b'.').map(|(i, _)| i).take(2).collect();
    match dots.as_slice() {
        [a, b] if b > a && b - a >= 4 => Ok(b - a),
        _ => Err(LoadErrorKind::BadData(format!("line {lineno}: no coordinates after column 20 (x y z with decimal points)"))),
    }
}

/// Parses GRO text; `name` names the molecule. `opts.model` picks a frame (1-based) as the
/// structure; without it the first frame is the structure and later frames its trajectory.
pub fn parse_gro(text: &[u8], name: &str, opts: &MoleculeOptions) -> Result<Molecule, LoadErrorKind> {
    let lines: Vec<&[u8]> = text.split(|&c| c == b'\n').map(|l| l.strip_suffix(b"\r").unwrap_or(l)).collect();
    let mut at = 0usize;
    let mut atoms: Vec<Atom> = Vec::new();
    let mut periodic_box = None;
    let mut frames = ModelFrames::default();
    let mut width = 8usize;
    let mut frame_no = 0i64;
    let want = opts.model.map(i64::from);
    while at < lines.len() {
        if lines[at..].iter().all(|l| l.trim_ascii().is_empty()) {
            break;
        }
        frame_no += 1;
        let count_line = at + 2;
        let n = lines
            .get(at + 1)
            .and_then(|l| parse_int(l))
            .filter(|&n| n >= 0)
            .ok_or_else(|| LoadErrorKind::BadData(format!("line {count_line}: the second line of a frame must be its atom count")))? as usize;
        if lines.len() < at + 3 + n {
            return Err(LoadErrorKind::Truncated(format!(
                "line {count_line}: frame {frame_no} declares {n} atoms but the file ends before they and the box line"
            )));
        }
        let is_first = atoms.is_empty();
        let structure = match want {
            Some(w) => w == frame_no,
            None => is_first,
        };
        if !structure && !is_first && want.is_none() && n != atoms.len() {
            return Err(LoadErrorKind::BadData(format!(
                "line {count_line}: frame {frame_no} has {n} atoms, the first frame {}: the frames of a GRO file must have the same atoms",
                atoms.len()
            )));
        }
        frames.start(frame_no, at + 1, atoms.len())?;
        for k in 0..n {
            let lineno = at + 3 + k;
            let l = lines[lineno - 1];
            if k == 0 && is_first {
                width = field_width(l, lineno)?;
            }
            let field = |i: usize| {
                let a = (20 + i * width).min(l.len());
                &l[a..(20 + (i + 1) * width).min(l.len())]
            };
            let mut p = [0.0f32; 3];
            for (i, v) in p.iter_mut().enumerate() {
                *v = parse_f32(field(i)).ok_or_else(|| {
                    LoadErrorKind::BadData(format!(
                        "line {lineno}: the {} coordinate {:?} is not a number",
                        ["x", "y", "z"][i],
                        String::from_utf8_lossy(field(i)).trim()
                    ))
                })? * 10.0;
            }
            let col = |a: usize, b: usize| &l[a.min(l.len())..b.min(l.len())];
            let (res, atom_name) = (col(5, 10).trim_ascii(), col(10, 15).trim_ascii());
            if structure {
                let (name_s, res_s) = (owned(atom_name), owned(res));
                let element = element_of(&name_s, &res_s);
                atoms.push(Atom {
                    position: Vec3::from(p),
                    element,
                    name: name_s,
                    residue_name: res_s,
                    residue_seq: parse_int(col(0, 5)).and_then(|v| i32::try_from(v).ok()).unwrap_or(0),
                    chain: "A".into(),
                    serial: parse_int(col(15, 20)).unwrap_or(k as i64 + 1),
                    ..Atom::new(Vec3::ZERO, Element::UNKNOWN)
                });
            } else if want.is_none() {
                frames.push(lineno, frame_no, Vec3::from(p), atom_name, res, &atoms)?;
            }
        }
        let box_line = at + 3 + n;
        let b = parse_box(lines[box_line - 1], box_line)?;
        if structure {
            periodic_box = b;
        }
        at = box_line;
    }
    if let Some(w) = want {
        if w > frame_no || atoms.is_empty() {
            return Err(LoadErrorKind::BadData(format!("model {w} is not in the file (it has {frame_no} frames)")));
        }
    }
    if atoms.is_empty() {
        return Err(LoadErrorKind::BadData("no atoms (a GRO file needs a title, an atom count, atom lines and a box line)".into()));
    }
    frames.finish(atoms.len())?;
    let keep: Vec<usize> = (0..atoms.len()).collect();
    let trajectory = frames.into_trajectory(&atoms, &keep);
    let (bonds, bond_source, notes) = bonds::bond_policy(&atoms, Vec::new(), opts.distance_bonds);
    Ok(Molecule {
        name: name.to_string(),
        atoms,
        bonds,
        bond_source,
        model_count: frame_no.max(1) as u32,
        warnings: notes.warnings(),
        trajectory,
        periodic_box,
        ..Default::default()
    })
}
