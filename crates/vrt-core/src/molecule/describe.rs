//! `vrt info` text for a molecule.

use std::fmt::Write;

use super::{BondSource, Molecule};

/// Atoms, residues, chains, bonds (and where they came from), elements, bounds, models and
/// assemblies of a molecule.
pub fn describe_molecule(m: &Molecule) -> String {
    let mut s = String::new();
    let src = m.source.as_ref().map(|p| p.display().to_string()).unwrap_or_else(|| m.name.clone());
    let _ = writeln!(s, "{src}: molecule {}", m.name);
    let hetero = m.atoms.iter().filter(|a| a.hetero).count();
    let _ = writeln!(s, "  atoms: {} ({} HETATM), residues: {}, models in file: {}", m.atoms.len(), hetero, m.residue_count(), m.model_count);
    let chains = m.chains();
    let shown: Vec<&str> = chains.iter().take(20).copied().collect();
    let more = if chains.len() > 20 { format!(" ... ({} more)", chains.len() - 20) } else { String::new() };
    let _ = writeln!(s, "  chains: {} [{}{}]", chains.len(), shown.join(" "), more);
    let how = match m.bond_source {
        BondSource::None => "none",
        BondSource::File => "from the file's records",
        BondSource::Distance => "by distance (covalent radii) plus the file's records",
    };
    let _ = writeln!(s, "  bonds: {} ({how})", m.bonds.len());
    let mut counts: Vec<(super::Element, usize)> = Vec::new();
    for a in &m.atoms {
        match counts.iter_mut().find(|(e, _)| *e == a.element) {
            Some((_, n)) => *n += 1,
            None => counts.push((a.element, 1)),
        }
    }
    counts.sort_by_key(|c| std::cmp::Reverse(c.1));
    let el: Vec<String> = counts.iter().take(12).map(|(e, n)| format!("{} {n}", e.symbol())).collect();
    let _ = writeln!(s, "  elements: {}", el.join(", "));
    if let Some((lo, hi)) = m.bounds() {
        let _ = writeln!(s, "  bounds (Å): ({:.2}, {:.2}, {:.2}) .. ({:.2}, {:.2}, {:.2})", lo.x, lo.y, lo.z, hi.x, hi.y, hi.z);
    }
    if let Some(t) = &m.trajectory {
        let _ = writeln!(s, "  frames: {} ({}), showing frame {}", t.frame_count(), t.format.name(), m.frame);
    }
    if let Some(b) = &m.periodic_box {
        let _ = writeln!(s, "  periodic box: {}", super::trajectory::describe_box(b));
    }
    if m.assemblies.is_empty() {
        let _ = writeln!(s, "  assemblies: none");
    } else {
        let a: Vec<String> = m.assemblies.iter().map(|a| format!("{} ({} copies)", a.id, a.operators.len())).collect();
        let _ = writeln!(s, "  assemblies: {}", a.join(", "));
    }
    s.trim_end().to_string()
}
