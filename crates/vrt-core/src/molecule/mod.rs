//! Atomic models: atoms, bonds, models and biological assemblies read from PDB and PDBx/mmCIF
//! files, and the representations (space-filling, ball-and-stick, licorice) that turn them into
//! analytic spheres and capped cylinders for the ray tracer.
//!
//! Coordinates are in Å in the file's frame, the same frame as a map fitted to the model, so a
//! map and its model line up without a transform.

pub mod backbone;
pub mod bonds;
pub mod cartoon;
pub mod derived;
pub mod describe;
pub mod elements;
pub mod gro;
pub mod mmcif;
pub(crate) mod models;
pub mod pdb;
pub mod repr;
pub mod scene_entry;
pub mod secondary;
pub mod selection;
pub mod surface;
pub mod trajectory;

use std::path::Path;
use std::sync::Arc;

use glam::{Mat4, Vec3};

pub use elements::Element;
pub use repr::{build_geometry, geometry_bounds, ColorBy, Cylinder, MoleculeGeometry, Representation, Selection, Sphere, Style};

use crate::{LoadError, LoadErrorKind};

/// One atom of the chosen model.
#[derive(Clone, Debug, PartialEq)]
pub struct Atom {
    /// Å, the file's frame.
    pub position: Vec3,
    pub element: Element,
    /// Atom name (`CA`, `N`, `O5'`), trimmed.
    pub name: String,
    /// Residue name (`ALA`, `HOH`, `RET`), trimmed.
    pub residue_name: String,
    /// Residue sequence number (author numbering where the file has it).
    pub residue_seq: i32,
    /// Insertion code, `' '` when none.
    pub insertion_code: char,
    /// Chain identifier (author chain id where the file has it), trimmed.
    pub chain: String,
    pub b_factor: f32,
    pub occupancy: f32,
    /// HETATM record.
    pub hetero: bool,
    /// Serial number from the file (PDB `serial`, mmCIF `id`), used to resolve CONECT records.
    pub serial: i64,
}

impl Atom {
    /// An atom with the given position and element and neutral defaults elsewhere (residue
    /// `UNK` 1 of chain `A`, occupancy 1, B 0), for molecules made in memory.
    pub fn new(position: Vec3, element: Element) -> Atom {
        Atom {
            position,
            element,
            name: String::new(),
            residue_name: "UNK".into(),
            residue_seq: 1,
            insertion_code: ' ',
            chain: "A".into(),
            b_factor: 0.0,
            occupancy: 1.0,
            hetero: false,
            serial: 0,
        }
    }
}

/// Where the bonds of a molecule came from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum BondSource {
    /// No bonds.
    #[default]
    None,
    /// Only the file's records (CONECT, `struct_conn`).
    File,
    /// Computed from covalent radii (see [`bonds`]), plus the file's records where it has them.
    Distance,
}

/// A biological assembly: the model placed once per operator (mmCIF `pdbx_struct_assembly_gen`
/// with `pdbx_struct_oper_list`, PDB `REMARK 350`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Assembly {
    pub id: String,
    /// One world transform per copy (identity included where the file lists it): the operators
    /// of all [`Assembly::parts`] in order. Exact for the common case of one part that applies to
    /// every chain; where the parts select different chains, use `parts`.
    pub operators: Vec<Mat4>,
    /// Which chains each group of operators applies to (one part per mmCIF
    /// `pdbx_struct_assembly_gen` row, per PDB `APPLY THE FOLLOWING TO CHAINS` line).
    pub parts: Vec<AssemblyPart>,
}

/// Operators applied to a set of chains of an [`Assembly`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AssemblyPart {
    /// Author chain ids, as in [`Atom::chain`] (mmCIF `asym_id_list` entries are mapped from
    /// label to author ids); empty = every chain.
    pub chains: Vec<String>,
    /// mmCIF operator expressions expand to the Cartesian product in the file's order:
    /// `(1-3)(4-5)` gives `M1·M4, M1·M5, M2·M4, ...` (the right factor is applied first).
    pub operators: Vec<Mat4>,
}

/// (chains, operators) of one part of an assembly; chains empty = every chain.
pub type AssemblyPartOps = (Vec<String>, Vec<Mat4>);

/// Which alternate location to keep.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum AltLocPolicy {
    /// The first alternate location of each atom (as most viewers do).
    #[default]
    First,
    /// The alternate location with the highest occupancy (the first on a tie).
    HighestOccupancy,
}

/// Reading options.
#[derive(Clone, Debug)]
pub struct MoleculeOptions {
    /// 1-based model number (`MODEL n`, `pdbx_PDB_model_num`); `None` = the first model.
    pub model: Option<u32>,
    pub altloc: AltLocPolicy,
    /// Compute bonds from distances (default on); off, only the file's records (CONECT,
    /// `struct_conn`) are bonds. See [`bonds`].
    pub distance_bonds: bool,
}

impl Default for MoleculeOptions {
    fn default() -> Self {
        Self { model: None, altloc: AltLocPolicy::default(), distance_bonds: true }
    }
}

/// Largest molecule file (after decompression) [`load_molecule_with`] reads: 2 GiB.
pub const MAX_MOLECULE_FILE_BYTES: u64 = 2 << 30;

/// Most a molecule file may inflate (decompressed over compressed bytes, checked as it is read,
/// see [`crate::io::compress::read_all_with`]): real PDB and mmCIF files compress 4 to 8 times.
pub const MAX_MOLECULE_GZIP_RATIO: u64 = 64;

/// The molecule formats [`load_molecule_with`] knows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MoleculeFormat {
    Pdb,
    Mmcif,
    /// GROMACS `.gro` (coordinates in nm, read as Å).
    Gro,
}

/// An atomic model (one model of the file).
#[derive(Clone, Debug, Default)]
pub struct Molecule {
    /// File stem, for messages and the viewer.
    pub name: String,
    pub atoms: Vec<Atom>,
    /// Pairs of indices into `atoms`, each pair once with `a < b`, sorted.
    pub bonds: Vec<[u32; 2]>,
    pub bond_source: BondSource,
    /// Biological assemblies the file defines (may be empty).
    pub assemblies: Vec<Assembly>,
    /// Number of models in the file.
    pub model_count: u32,
    /// The file it was read from (`None` for molecules made in memory).
    pub source: Option<std::path::PathBuf>,
    /// What the reader noticed and did not stop for (MODEL/ENDMDL oddities, bonds capped per
    /// atom): one line each, for the CLI to print and the viewer to show.
    pub warnings: Vec<String>,
    /// Assemblies the file names but that cannot be built, with the reason (a bad
    /// `oper_expression`, a singular operator, too many operators): refused when asked for.
    pub assembly_errors: Vec<(String, String)>,
    /// Helices and strands the file records (PDB `HELIX`/`SHEET`, mmCIF `struct_conf`/
    /// `struct_sheet_range`); empty when it has none (a cartoon then computes them).
    pub secondary: Vec<secondary::SecondaryRange>,
    /// The frames of its coordinates (the later models of a multi-model file, or an MD
    /// trajectory attached with [`Molecule::attach_trajectory`]); `None`: one frame.
    pub trajectory: Option<Arc<trajectory::Trajectory>>,
    /// The frame whose coordinates `atoms` hold (0 = the first model).
    pub frame: usize,
    /// The periodic box of the current frame (GRO box line, XTC/DCD frame boxes), if any.
    pub periodic_box: Option<trajectory::PeriodicBox>,
}

impl Molecule {
    /// A molecule made in memory from atoms and bonds (pairs are normalised to `a < b`,
    /// sorted and deduplicated; pairs naming a missing atom or an atom twice are dropped).
    pub fn from_atoms(name: &str, atoms: Vec<Atom>, bonds: Vec<[u32; 2]>) -> Molecule {
        let n = atoms.len() as u32;
        let mut bonds: Vec<[u32; 2]> = bonds.into_iter().filter(|&[a, b]| a < n && b < n && a != b).map(|[a, b]| [a.min(b), a.max(b)]).collect();
        bonds.sort_unstable();
        bonds.dedup();
        let bond_source = if bonds.is_empty() { BondSource::None } else { BondSource::File };
        Molecule { name: name.to_string(), atoms, bonds, bond_source, model_count: 1, ..Default::default() }
    }

    /// The parts of assembly `id` as (chains, operators), chains empty = every chain; `None` =
    /// the model as stored (every chain, identity). An assembly without parts is one part of
    /// every chain with its `operators`.
    pub fn assembly_parts(&self, id: Option<&str>) -> Result<Vec<AssemblyPartOps>, String> {
        let ops = self.assembly_operators(id)?;
        let Some(a) = id.and_then(|id| self.assemblies.iter().find(|a| a.id == id)) else { return Ok(vec![(Vec::new(), ops)]) };
        let parts: Vec<(Vec<String>, Vec<Mat4>)> =
            a.parts.iter().filter(|p| !p.operators.is_empty()).map(|p| (p.chains.clone(), p.operators.clone())).collect();
        if parts.is_empty() {
            Ok(vec![(Vec::new(), ops)])
        } else {
            Ok(parts)
        }
    }

    /// The operators of assembly `id` (`None` = the asymmetric unit as stored: identity).
    pub fn assembly_operators(&self, id: Option<&str>) -> Result<Vec<Mat4>, String> {
        match id {
            None => Ok(vec![Mat4::IDENTITY]),
            Some(id) => {
                if let Some((_, why)) = self.assembly_errors.iter().find(|(a, _)| a == id) {
                    return Err(format!("{}: assembly {}: {why}", self.display_name(), crate::io::quote::quoted(id, 80)));
                }
                let a = self.assemblies.iter().find(|a| a.id == id).ok_or_else(|| {
                    let known: Vec<&str> = self.assemblies.iter().map(|a| a.id.as_str()).chain(self.assembly_errors.iter().map(|(a, _)| a.as_str())).collect();
                    let known = if known.is_empty() { "none".to_string() } else { crate::io::quote::truncated(&known.join(", "), 200) };
                    format!("{} has no assembly {} (it has: {known})", self.display_name(), crate::io::quote::quoted(id, 80))
                })?;
                if a.operators.is_empty() {
                    return Err(format!("{}: assembly {} has no operators", self.display_name(), crate::io::quote::quoted(id, 80)));
                }
                Ok(a.operators.clone())
            }
        }
    }

    /// Number of frames (1 without a trajectory).
    pub fn frame_count(&self) -> usize {
        self.trajectory.as_ref().map_or(1, |t| t.frame_count())
    }

    /// Opens an XTC or DCD file as this molecule's trajectory (its atom count must be the
    /// molecule's) and shows its frame 0.
    pub fn attach_trajectory(&mut self, path: &Path) -> Result<(), trajectory::TrajectoryError> {
        let topology = self.source.clone().unwrap_or_else(|| std::path::PathBuf::from(format!("molecule {}", self.name)));
        let t = trajectory::Trajectory::open(path, &topology, self.atoms.len())?;
        self.trajectory = Some(Arc::new(t));
        self.set_frame(0)
    }

    /// Moves every atom to its position in frame `n` (0-based) and takes that frame's box; bonds,
    /// names and everything else stay those of the topology. Without a trajectory only frame 0
    /// exists.
    pub fn set_frame(&mut self, n: usize) -> Result<(), trajectory::TrajectoryError> {
        let Some(t) = self.trajectory.clone() else {
            if n == 0 {
                return Ok(());
            }
            return Err(trajectory::TrajectoryError::OutOfRange { file: self.display_name().into(), frame: n, count: 1 });
        };
        let f = t.frame(n)?;
        if f.positions.len() != self.atoms.len() {
            return Err(trajectory::TrajectoryError::AtomCount {
                trajectory: t.display_path(),
                topology: self.display_name().into(),
                trajectory_atoms: f.positions.len(),
                topology_atoms: self.atoms.len(),
            });
        }
        for (a, p) in self.atoms.iter_mut().zip(&f.positions) {
            a.position = *p;
        }
        self.frame = n;
        if f.periodic_box.is_some() {
            self.periodic_box = f.periodic_box;
        }
        Ok(())
    }

    /// The file it came from, else `molecule NAME` (for messages).
    pub fn display_name(&self) -> String {
        match &self.source {
            Some(p) => p.display().to_string(),
            None => format!("molecule {}", self.name),
        }
    }

    /// Number of residues: runs of atoms with the same (chain, residue_seq, insertion_code, residue_name).
    pub fn residue_count(&self) -> usize {
        let mut n = 0;
        let mut prev: Option<(&str, i32, char, &str)> = None;
        for a in &self.atoms {
            let key = (a.chain.as_str(), a.residue_seq, a.insertion_code, a.residue_name.as_str());
            if prev != Some(key) {
                n += 1;
                prev = Some(key);
            }
        }
        n
    }

    /// Distinct chain identifiers in order of first appearance.
    pub fn chains(&self) -> Vec<&str> {
        let mut seen = std::collections::HashSet::new();
        let mut out: Vec<&str> = Vec::new();
        for a in &self.atoms {
            // Consecutive atoms mostly share their chain: skip the set for them.
            if out.last() != Some(&a.chain.as_str()) && seen.insert(a.chain.as_str()) {
                out.push(a.chain.as_str());
            }
        }
        out
    }

    /// Axis-aligned bounds of the atom centres; `None` without atoms.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        let mut it = self.atoms.iter().map(|a| a.position);
        let first = it.next()?;
        Some(it.fold((first, first), |(lo, hi), p| (lo.min(p), hi.max(p))))
    }
}

/// Whether the path names a molecule file (`.pdb .ent .cif .mmcif .gro`, optionally `.gz`).
pub fn is_molecule_path(path: &Path) -> bool {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("").to_ascii_lowercase();
    let name = name.strip_suffix(".gz").unwrap_or(&name);
    [".pdb", ".ent", ".cif", ".mmcif", ".gro"].iter().any(|e| name.ends_with(e))
}

/// Reads a PDB or mmCIF file (plain or gzip) with default options.
pub fn load_molecule(path: &Path) -> Result<Molecule, LoadError> {
    load_molecule_with(path, &MoleculeOptions::default())
}

/// Reads a PDB or mmCIF file (plain or gzip; the format from the extension, else from the
/// content, see [`sniff_format`]), bonds included (see [`bonds`] and
/// [`MoleculeOptions::distance_bonds`]). Only regular files are read, at most
/// [`MAX_MOLECULE_FILE_BYTES`] after decompression; every failure, a file without atoms
/// included, is a [`LoadError`] naming the file.
pub fn load_molecule_with(path: &Path, opts: &MoleculeOptions) -> Result<Molecule, LoadError> {
    let fail = |kind| LoadError::new(path, kind);
    // Refuse devices, FIFOs and directories before reading (`/dev/zero` would never end).
    let meta = std::fs::metadata(path).map_err(|e| fail(LoadErrorKind::Io(e)))?;
    if !meta.is_file() {
        return Err(fail(LoadErrorKind::Unsupported("not a regular file".into())));
    }
    read_molecule(path, opts)
}

/// Reads a PDB, mmCIF or GRO file (plain or gzip) from bytes in memory, as
/// [`load_molecule_with`] reads a file: `name` is its file name (format, molecule name, errors).
pub fn load_molecule_from_bytes(name: &str, bytes: Arc<Vec<u8>>, opts: &MoleculeOptions) -> Result<Molecule, LoadError> {
    let path = Path::new(name);
    crate::io::compress::with_file_bytes(path, bytes, || read_molecule(path, opts))
}

/// [`load_molecule_with`] after the regular-file check.
fn read_molecule(path: &Path, opts: &MoleculeOptions) -> Result<Molecule, LoadError> {
    let fail = |kind| LoadError::new(path, kind);
    let (bytes, _gz) = crate::io::compress::read_all_with(path, MAX_MOLECULE_FILE_BYTES, Some(MAX_MOLECULE_GZIP_RATIO)).map_err(fail)?;
    let format = molecule_format(path).or_else(|| sniff_format(&bytes)).ok_or_else(|| {
        fail(LoadErrorKind::Unsupported(
            "not a molecule file: the extension is none of .pdb .ent .cif .mmcif (optionally .gz) and the content looks neither like PDB nor like mmCIF".into(),
        ))
    })?;
    let name = crate::io::volume_name(path);
    let mut mol = match format {
        MoleculeFormat::Pdb => pdb::parse_pdb(&bytes, &name, opts),
        MoleculeFormat::Mmcif => mmcif::parse_mmcif(&bytes, &name, opts),
        MoleculeFormat::Gro => gro::parse_gro(&bytes, &name, opts),
    }
    .map_err(fail)?;
    mol.source = Some(path.to_path_buf());
    if let Some(t) = mol.trajectory.as_mut().and_then(Arc::get_mut) {
        t.path = Some(path.to_path_buf());
    }
    Ok(mol)
}

/// The molecule format of a path from its extension (case-insensitive, `.gz` stripped).
pub fn molecule_format(path: &Path) -> Option<MoleculeFormat> {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("").to_ascii_lowercase();
    let name = name.strip_suffix(".gz").unwrap_or(&name);
    if name.ends_with(".pdb") || name.ends_with(".ent") {
        Some(MoleculeFormat::Pdb)
    } else if name.ends_with(".cif") || name.ends_with(".mmcif") {
        Some(MoleculeFormat::Mmcif)
    } else if name.ends_with(".gro") {
        Some(MoleculeFormat::Gro)
    } else {
        None
    }
}

/// The molecule format from the content: mmCIF when the first token (after blank lines and
/// `#` comments) is a `data_` block header, PDB when a line of the first 64 KiB starts with a PDB
/// record name.
pub fn sniff_format(bytes: &[u8]) -> Option<MoleculeFormat> {
    let head = &bytes[..bytes.len().min(1 << 16)];
    for line in head.split(|&c| c == b'\n') {
        let t = line.trim_ascii_start();
        if t.is_empty() || t[0] == b'#' {
            continue;
        }
        if t.len() >= 5 && t[..5].eq_ignore_ascii_case(b"data_") {
            return Some(MoleculeFormat::Mmcif);
        }
        break;
    }
    const RECORDS: [&[u8]; 8] = [b"ATOM  ", b"HETATM", b"HEADER", b"CRYST1", b"MODEL ", b"REMARK", b"COMPND", b"TITLE "];
    head.split(|&c| c == b'\n').any(|l| RECORDS.iter().any(|r| l.starts_with(r))).then_some(MoleculeFormat::Pdb)
}

/// Resolves alternate locations: `alt[i]` is atom `i`'s altloc (0 = none). Atoms without an
/// altloc are all kept; of the atoms with one, one per (chain, residue number, insertion code,
/// atom name) is kept (the residue name is left out of the key, so microheterogeneity, two
/// residue types at one position, resolves to one of them). Returns the kept indices in file
/// order.
pub(crate) fn resolve_altlocs(atoms: &[Atom], alt: &[u8], policy: AltLocPolicy) -> Vec<usize> {
    use std::collections::HashMap;
    let mut best: HashMap<(&str, i32, char, &str), usize> = HashMap::new();
    for (i, a) in atoms.iter().enumerate() {
        if alt.get(i).copied().unwrap_or(0) == 0 {
            continue;
        }
        let key = (a.chain.as_str(), a.residue_seq, a.insertion_code, a.name.as_str());
        match best.get_mut(&key) {
            None => {
                best.insert(key, i);
            }
            Some(b) => {
                if policy == AltLocPolicy::HighestOccupancy && a.occupancy > atoms[*b].occupancy {
                    *b = i;
                }
            }
        }
    }
    let mut keep = vec![false; atoms.len()];
    for (i, k) in keep.iter_mut().enumerate() {
        *k = alt.get(i).copied().unwrap_or(0) == 0;
    }
    for &i in best.values() {
        keep[i] = true;
    }
    (0..atoms.len()).filter(|&i| keep[i]).collect()
}

/// Why an assembly operator cannot place a copy (`None` when it can): not finite, or a
/// singular (or nearly singular) linear part, which would flatten the copy.
pub(crate) fn operator_problem(m: &Mat4) -> Option<&'static str> {
    if !m.is_finite() {
        return Some("is not finite");
    }
    let l = glam::Mat3::from_mat4(*m);
    let scale = l.x_axis.length() * l.y_axis.length() * l.z_axis.length();
    let det = l.determinant();
    // NaN-safe: a NaN determinant is singular too.
    let regular = det.abs() > 1e-6 * scale && scale > 0.0;
    (!regular).then_some("is singular (its 3x3 matrix has determinant 0)")
}

/// An identifier from the file, quoted and cut for a message.
pub(crate) fn quote_short(s: &str) -> String {
    crate::io::quote::quoted(s, crate::io::quote::MAX_QUOTED_CHARS)
}

/// A word of a selection or expression, quoted and cut shorter (its whole text is quoted too).
pub(crate) fn quote_term(s: &str) -> String {
    crate::io::quote::quoted(s, 30)
}

/// A decimal number with surrounding spaces; `None` when it is not one or not finite.
pub(crate) fn parse_f32(b: &[u8]) -> Option<f32> {
    let t = b.trim_ascii();
    if t.is_empty() {
        return None;
    }
    if let Some(v) = fast_decimal(t) {
        return Some(v);
    }
    std::str::from_utf8(t).ok()?.parse::<f32>().ok().filter(|v| v.is_finite())
}

/// The common coordinate syntax `[-+]digits[.digits]` with at most 12 digits, 6 of them after the
/// point, as the integer mantissa divided by a power of ten in f64 (both exact, the quotient
/// correctly rounded) and then rounded to f32. That double rounding could differ from a direct
/// parse only for a value within 2^-53 (relative) of the midpoint of two f32s, and a decimal of
/// at most 6 fractional digits below 10^6 is at least ~10^-12 (relative) away from every such
/// midpoint, so the result equals `str::parse::<f32>`. Anything else (exponents, more digits)
/// returns `None`, for the standard parser. Three times faster than `str::parse` on PDB numbers.
fn fast_decimal(t: &[u8]) -> Option<f32> {
    const POW10: [f64; 7] = [1.0, 10.0, 100.0, 1e3, 1e4, 1e5, 1e6];
    let (neg, d) = match t.first()? {
        b'-' => (true, &t[1..]),
        b'+' => (false, &t[1..]),
        _ => (false, t),
    };
    let mut mant: u64 = 0;
    let mut digits = 0usize;
    let mut frac: Option<usize> = None;
    for &c in d {
        match c {
            b'0'..=b'9' => {
                mant = mant * 10 + (c - b'0') as u64;
                digits += 1;
                if let Some(f) = frac.as_mut() {
                    *f += 1;
                }
            }
            b'.' if frac.is_none() => frac = Some(0),
            _ => return None,
        }
    }
    let f = frac.unwrap_or(0);
    if digits == 0 || digits > 12 || f > 6 {
        return None;
    }
    let v = (mant as f64 / POW10[f]) as f32;
    Some(if neg { -v } else { v })
}

/// A decimal integer with surrounding spaces and an optional sign; `None` when it is not one or
/// does not fit.
pub(crate) fn parse_int(b: &[u8]) -> Option<i64> {
    let t = b.trim_ascii();
    let (neg, digits) = match t.first() {
        Some(b'-') => (true, &t[1..]),
        Some(b'+') => (false, &t[1..]),
        _ => (false, t),
    };
    if digits.is_empty() || digits.len() > 18 || !digits.iter().all(u8::is_ascii_digit) {
        return None;
    }
    let v = digits.iter().fold(0i64, |v, &d| v * 10 + (d - b'0') as i64);
    Some(if neg { -v } else { v })
}

/// Bytes as an owned string (invalid UTF-8 replaced), trimmed.
pub(crate) fn owned(b: &[u8]) -> String {
    let t = b.trim_ascii();
    match std::str::from_utf8(t) {
        Ok(s) => s.to_owned(),
        Err(_) => String::from_utf8_lossy(t).into_owned(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_decimal_equals_std_parse() {
        for s in ["0", "-0.5", "53.553", "-7.050", "1.00", "165.85", "+3.", ".25", "-9999.999", "123456.123456", "0.000001"] {
            assert_eq!(fast_decimal(s.as_bytes()), Some(s.parse::<f32>().unwrap()), "{s}");
        }
        // Every 3-decimal value in -2000..2000 (a PDB coordinate column), every 2-decimal in 0..1000.
        for n in -2_000_000i32..2_000_000 {
            let s = format!("{}{}.{:03}", if n < 0 { "-" } else { "" }, n.unsigned_abs() / 1000, n.unsigned_abs() % 1000);
            assert_eq!(fast_decimal(s.as_bytes()), Some(s.parse::<f32>().unwrap()), "{s}");
        }
        for n in 0..100_000u32 {
            let s = format!("{}.{:02}", n / 100, n % 100);
            assert_eq!(fast_decimal(s.as_bytes()), Some(s.parse::<f32>().unwrap()), "{s}");
        }
        for s in ["", "-", ".", "1e5", "1.2.3", "nan", "inf", "1234567890123", "1.1234567", "1-2", "12a"] {
            assert_eq!(fast_decimal(s.as_bytes()), None, "{s}");
        }
        assert_eq!(parse_f32(b" 1e2 "), Some(100.0));
        assert_eq!(parse_f32(b"nan"), None);
        assert_eq!(parse_f32(b"inf"), None);
    }
}
