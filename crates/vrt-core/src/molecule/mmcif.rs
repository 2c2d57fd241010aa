//! PDBx/mmCIF reader (being written).
use super::{Molecule, MoleculeOptions};
use crate::LoadErrorKind;

/// Parses mmCIF text (the bytes of a `.cif` file, decompressed); `name` names the molecule.
pub fn parse_mmcif(text: &[u8], name: &str, opts: &MoleculeOptions) -> Result<Molecule, LoadErrorKind> {
    let _ = (text, name, opts);
    todo!("mmCIF reader")
}
