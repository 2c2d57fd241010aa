//! Atomic models: atoms, bonds, models and biological assemblies read from PDB and PDBx/mmCIF
//! files, and the representations (space-filling, ball-and-stick, licorice) that turn them into
//! analytic spheres and capped cylinders for the ray tracer.
//!
//! Coordinates are in Å in the file's frame, the same frame as a map fitted to the model, so a
//! map and its model line up without a transform.

pub mod elements;
pub mod bonds;
pub mod pdb;
pub mod mmcif;
pub mod describe;
pub mod repr;
pub mod scene_entry;

use std::path::Path;

use glam::{Mat4, Vec3};

pub use elements::Element;
pub use repr::{build_geometry, ColorBy, Cylinder, MoleculeGeometry, Representation, Selection, Sphere, Style};

use crate::LoadError;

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
#[derive(Clone, Debug, PartialEq)]
pub struct Assembly {
    pub id: String,
    /// One world transform per copy (identity included where the file lists it).
    pub operators: Vec<Mat4>,
}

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
#[derive(Clone, Debug, Default)]
pub struct MoleculeOptions {
    /// 1-based model number (`MODEL n`, `pdbx_PDB_model_num`); `None` = the first model.
    pub model: Option<u32>,
    pub altloc: AltLocPolicy,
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
        Molecule { name: name.to_string(), atoms, bonds, bond_source, assemblies: Vec::new(), model_count: 1, source: None }
    }

    /// The operators of assembly `id` (`None` = the asymmetric unit as stored: identity).
    pub fn assembly_operators(&self, id: Option<&str>) -> Result<Vec<Mat4>, String> {
        match id {
            None => Ok(vec![Mat4::IDENTITY]),
            Some(id) => {
                let a = self.assemblies.iter().find(|a| a.id == id).ok_or_else(|| {
                    let known: Vec<&str> = self.assemblies.iter().map(|a| a.id.as_str()).collect();
                    format!("molecule {} has no assembly {id:?} (it has: {})", self.name, if known.is_empty() { "none".to_string() } else { known.join(", ") })
                })?;
                if a.operators.is_empty() {
                    return Err(format!("molecule {}: assembly {id:?} has no operators", self.name));
                }
                Ok(a.operators.clone())
            }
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
        let mut out: Vec<&str> = Vec::new();
        for a in &self.atoms {
            if !out.contains(&a.chain.as_str()) {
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

/// Whether the path names a molecule file (`.pdb .ent .cif .mmcif`, optionally `.gz`).
pub fn is_molecule_path(path: &Path) -> bool {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("").to_ascii_lowercase();
    let name = name.strip_suffix(".gz").unwrap_or(&name);
    [".pdb", ".ent", ".cif", ".mmcif"].iter().any(|e| name.ends_with(e))
}

/// Reads a PDB or mmCIF file (plain or gzip) with default options.
pub fn load_molecule(path: &Path) -> Result<Molecule, LoadError> {
    load_molecule_with(path, &MoleculeOptions::default())
}

/// Reads a PDB or mmCIF file (plain or gzip; the format from the extension, else from the
/// content), bonds included (see [`bonds`]).
pub fn load_molecule_with(path: &Path, opts: &MoleculeOptions) -> Result<Molecule, LoadError> {
    let _ = (path, opts);
    todo!("molecule reader")
}
