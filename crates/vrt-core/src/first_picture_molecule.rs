//! The first picture of a freshly loaded molecule, by the same idea as [`crate::first_picture`]
//! for volumes: one rule, used by `vrt render` (and open to the viewer and the library), that
//! shows what a structural biologist draws first.
//!
//! - Polymer chains (protein, nucleic acid) as a cartoon coloured by chain.
//! - Ligands and ions (hetero atoms that are neither water nor polymer) as ball-and-stick
//!   coloured by element.
//! - Water hidden.
//! - Above [`SPACE_FILLING_ABOVE`] drawn atoms (the model times its assembly copies), the
//!   polymer as space-filling coloured by chain instead (a cartoon of a large complex is a
//!   tangle at the sizes it is shown; the shape of the complex reads better).
//! - A molecule without polymer residues (a small molecule): ball-and-stick by element.
//! - Ambient occlusion on, with a radius that suits molecules in Å, and ambient light so that no
//!   side is black.
//!
//! A scene file or a `vrt render` style flag overrides it.

use crate::molecule::backbone::{self, Polymer};
use crate::molecule::{ColorBy, Molecule, Representation, Selection, Style};
use crate::RenderSettings;

/// Drawn atoms above which the polymer is space-filling instead of a cartoon.
pub const SPACE_FILLING_ABOVE: usize = 100_000;

/// What to show for a molecule, and why.
#[derive(Clone, Debug, PartialEq)]
pub struct MoleculePicture {
    pub representations: Vec<Representation>,
    /// One line saying what was chosen and why.
    pub reason: String,
}

fn rep(style: Style, color: ColorBy, selection: &str) -> Representation {
    let mut r = Representation::new(style);
    r.color = color;
    r.selection = Selection::parse(selection).expect("a valid built-in selection");
    r
}

/// The first picture of `m` built as assembly `assembly` (`None` = the model as stored).
pub fn auto_molecule_representation(m: &Molecule, assembly: Option<&str>) -> MoleculePicture {
    let copies = m.assembly_operators(assembly).map(|o| o.len()).unwrap_or(1).max(1);
    let ligand = Selection::parse("ligand").expect("valid");
    let water = Selection::parse("water").expect("valid");
    let drawn = m.atoms.iter().filter(|a| !water.matches(a)).count() * copies;
    let res = backbone::residues(m);
    let polymer = res.iter().filter(|r| r.kind != Polymer::Other && r.trace_atom().is_some()).count();
    let ligands = m.atoms.iter().any(|a| ligand.matches(a));
    let mut reps = Vec::new();
    let reason;
    if polymer < 2 {
        reps.push(rep(Style::BallAndStick, ColorBy::Element, "not water"));
        reason = format!("{} atoms, no polymer chain: ball-and-stick by element, water hidden", m.atoms.len());
    } else if drawn > SPACE_FILLING_ABOVE {
        reps.push(rep(Style::SpaceFilling, ColorBy::Chain, "not water"));
        reason = format!("{drawn} atoms drawn ({copies} copies), more than {SPACE_FILLING_ABOVE}: space-filling by chain, water hidden");
    } else {
        reps.push(rep(Style::Cartoon, ColorBy::Chain, "not water"));
        if ligands {
            reps.push(rep(Style::BallAndStick, ColorBy::Element, "ligand"));
        }
        reason = format!(
            "{} chains, {polymer} polymer residues: cartoon by chain{}, water hidden",
            m.chains().len(),
            if ligands { ", ligands and ions as ball-and-stick by element" } else { "" }
        );
    }
    MoleculePicture { representations: reps, reason }
}

/// Render settings of a molecule's first picture: surface AO on (radius 3 Å, so grooves and
/// the space between chains darken) and ambient light for the sides the key light misses.
pub fn apply_molecule_settings(s: &mut RenderSettings) {
    s.ao.enabled = true;
    s.ao.surface_radius = 3.0;
    s.ambient = s.ambient.max(0.35);
}

/// Adds `m` to `scene` in its first picture ([`auto_molecule_representation`], built as
/// assembly `assembly`) and turns on the molecule settings ([`apply_molecule_settings`]).
/// Returns the new molecule instance and the one line saying what was chosen. The viewer, the
/// Python `Scene.load` and library users call this; `vrt render` does the same.
pub fn add_molecule_first_picture(scene: &mut crate::Scene, m: Molecule, transform: glam::Mat4, assembly: Option<&str>) -> (usize, String) {
    let auto = auto_molecule_representation(&m, assembly);
    apply_molecule_settings(&mut scene.settings);
    let i = scene.add_molecule(m, transform, auto.representations);
    scene.molecule_instances[i].assembly = assembly.map(str::to_string);
    (i, auto.reason)
}
