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

use std::path::Path;

use glam::{Mat4, Vec3};

pub use elements::Element;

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
}

impl Molecule {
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
