//! PDB format reader (being written).
use super::{Molecule, MoleculeOptions};
use crate::LoadErrorKind;

/// Parses PDB text (the bytes of a `.pdb`/`.ent` file, decompressed); `name` names the molecule.
pub fn parse_pdb(text: &[u8], name: &str, opts: &MoleculeOptions) -> Result<Molecule, LoadErrorKind> {
    let _ = (text, name, opts);
    todo!("PDB reader")
}
