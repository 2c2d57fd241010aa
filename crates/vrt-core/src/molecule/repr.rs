//! Molecule representations: which atoms are drawn (a [`Selection`]), how (a [`Style`]: space
//! filling, ball and stick, licorice) and in which colours (a [`ColorBy`] scheme), turned into
//! analytic spheres and capped cylinders ([`MoleculeGeometry`]) in the molecule's own frame.
//!
//! Several representations of one molecule are drawn together (e.g. a licorice ligand inside a
//! translucent space-filling protein); each has its own material (specular, shininess, opacity).

use std::fmt;

use glam::Vec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::backbone::{is_amino, is_nucleic};
use super::{Atom, Element, Molecule};
use crate::Material;

/// How atoms and bonds are drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Style {
    /// One sphere per atom of its van der Waals radius (times `atom_scale`); no bonds.
    SpaceFilling,
    /// Spheres of `atom_scale` x the van der Waals radius, bonds as cylinders of `bond_radius`.
    BallAndStick,
    /// Bonds as cylinders of `bond_radius` with spheres of the same radius at every atom (so
    /// the joints are round and unbonded atoms still show).
    Licorice,
    /// Ribbons, arrows and tubes through the backbone (see [`super::cartoon`]): triangles added
    /// to the scene's meshes by `cartoon::scene::add_cartoon_meshes`; no spheres or cylinders.
    Cartoon,
    /// A Gaussian molecular surface (see [`super::surface`]): an isosurface of a density grid
    /// added to the scene's volumes by `derived::add_derived_geometry`; no spheres or cylinders.
    Surface,
}

impl Style {
    pub fn parse(s: &str) -> Option<Style> {
        match s.to_ascii_lowercase().replace(['_', ' '], "-").as_str() {
            "space-filling" | "spacefilling" | "vdw" | "cpk" | "spheres" => Some(Style::SpaceFilling),
            "ball-and-stick" | "ballandstick" | "balls" | "bs" => Some(Style::BallAndStick),
            "licorice" | "sticks" | "stick" => Some(Style::Licorice),
            "cartoon" | "ribbon" | "ribbons" => Some(Style::Cartoon),
            "surface" | "gaussian-surface" | "quicksurf" => Some(Style::Surface),
            _ => None,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Style::SpaceFilling => "space-filling",
            Style::BallAndStick => "ball-and-stick",
            Style::Licorice => "licorice",
            Style::Cartoon => "cartoon",
            Style::Surface => "surface",
        }
    }
    /// Default sphere scale (of the van der Waals radius) of the style.
    pub fn default_atom_scale(self) -> f32 {
        match self {
            Style::SpaceFilling => 1.0,
            // ~0.42 Å for carbon, 0.3 Å for hydrogen: balls clearly larger than sticks.
            Style::BallAndStick => 0.25,
            Style::Licorice | Style::Cartoon | Style::Surface => 0.0,
        }
    }
    /// Default bond radius in Å.
    pub fn default_bond_radius(self) -> f32 {
        match self {
            Style::SpaceFilling | Style::Cartoon | Style::Surface => 0.0,
            Style::BallAndStick => 0.15,
            Style::Licorice => 0.25,
        }
    }
}

/// Colour scheme of a representation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ColorBy {
    /// CPK / Jmol element colours.
    Element,
    /// A palette colour per chain, in order of first appearance.
    Chain,
    /// Residue type: hydrophobic, polar, acidic, basic, nucleic acid, water, other (ligands).
    ResidueType,
    /// B-factor on a blue-white-red map over the molecule's B range.
    BFactor,
    /// One colour (linear RGB).
    Uniform([f32; 3]),
    /// Helix, strand, coil (the file's records, else computed; see [`super::secondary`]).
    SecondaryStructure,
    /// Each chain's residues from blue (N end) to red (C end).
    Rainbow,
}

impl ColorBy {
    pub fn parse(s: &str) -> Option<ColorBy> {
        let l = s.trim().to_ascii_lowercase().replace(['_', ' '], "-");
        match l.as_str() {
            "element" | "cpk" | "atom" => Some(ColorBy::Element),
            "chain" => Some(ColorBy::Chain),
            "residue" | "residue-type" | "restype" => Some(ColorBy::ResidueType),
            "b-factor" | "bfactor" | "beta" | "b" => Some(ColorBy::BFactor),
            "secondary-structure" | "secondary" | "structure" | "ss" => Some(ColorBy::SecondaryStructure),
            "rainbow" | "n-to-c" => Some(ColorBy::Rainbow),
            _ => {
                let parts: Vec<f32> = l.split(',').map(|p| p.trim().parse::<f32>()).collect::<Result<_, _>>().ok()?;
                (parts.len() == 3 && parts.iter().all(|x| x.is_finite())).then(|| ColorBy::Uniform([parts[0], parts[1], parts[2]]))
            }
        }
    }
    pub fn name(&self) -> String {
        match self {
            ColorBy::Element => "element".into(),
            ColorBy::Chain => "chain".into(),
            ColorBy::ResidueType => "residue".into(),
            ColorBy::BFactor => "b-factor".into(),
            ColorBy::SecondaryStructure => "secondary-structure".into(),
            ColorBy::Rainbow => "rainbow".into(),
            ColorBy::Uniform(c) => format!("{},{},{}", c[0], c[1], c[2]),
        }
    }
}

/// One term of a selection.
#[derive(Clone, Debug, PartialEq)]
enum Term {
    All,
    Protein,
    Nucleic,
    Water,
    /// Hetero atoms that are not water (ligands, ions).
    Ligand,
    Hetero,
    Hydrogen,
    Backbone,
    /// Amino-acid atoms that are not backbone.
    Sidechain,
    /// Protein or nucleic acid.
    Polymer,
    /// Monatomic ions (by residue name: NA, K, CL, MG, CA, ZN, ...).
    Ion,
    /// Any of these chains.
    Chain(Vec<String>),
    ResName(String),
    Element(Element),
    /// Residue sequence numbers in any of the ranges `lo..=hi`.
    Resid(Vec<(i32, i32)>),
}

/// Which atoms a representation draws: terms joined by `and`, each optionally negated with `not`,
/// e.g. `"protein"`, `"ligand"`, `"not water"`, `"chain A and not hydrogen"`, `"resname RET"`,
/// `"element S"`, `"resid 10-20"`, `"chain A,B"`, `"all"`. Terms: all, protein, nucleic,
/// polymer (protein or nucleic), ion (monatomic ion residues), sidechain, water, ligand (hetero
/// atoms that are not water), hetero, hydrogen, backbone, chain X, resname X, element X,
/// resid N | N-M.
#[derive(Clone, Debug, PartialEq)]
pub struct Selection {
    text: String,
    terms: Vec<(bool, Term)>,
}

/// Why a selection string did not parse.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("selection {}: {reason}", crate::io::quote::quoted(text, 60))]
pub struct SelectionError {
    pub text: String,
    pub reason: String,
}

impl Default for Selection {
    fn default() -> Self {
        Selection::parse("all").expect("valid")
    }
}

impl fmt::Display for Selection {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text)
    }
}

impl Selection {
    pub fn parse(text: &str) -> Result<Selection, SelectionError> {
        let err = |reason: String| SelectionError { text: text.to_string(), reason };
        let mut terms = Vec::new();
        let lowered = text.trim();
        if lowered.is_empty() {
            return Err(err("empty selection (use \"all\")".into()));
        }
        for clause in split_and(lowered) {
            let mut words: Vec<&str> = clause.split_whitespace().collect();
            let mut negate = false;
            while words.first().is_some_and(|w| w.eq_ignore_ascii_case("not")) {
                negate = !negate;
                words.remove(0);
            }
            let Some(head) = words.first() else { return Err(err("a term is missing after \"not\" or \"and\"".into())) };
            let arg = || -> Result<&str, SelectionError> {
                match words.len() {
                    2 => Ok(words[1]),
                    _ => Err(err(format!("{} takes one argument", super::quote_term(head)))),
                }
            };
            let single = |t: Term| -> Result<Term, SelectionError> {
                if words.len() == 1 {
                    Ok(t)
                } else {
                    Err(err(format!("{} takes no argument", super::quote_term(head))))
                }
            };
            let term = match head.to_ascii_lowercase().as_str() {
                "all" | "*" => single(Term::All)?,
                "protein" => single(Term::Protein)?,
                "nucleic" => single(Term::Nucleic)?,
                "water" | "waters" | "solvent" => single(Term::Water)?,
                "ligand" | "ligands" => single(Term::Ligand)?,
                "hetero" | "hetatm" => single(Term::Hetero)?,
                "hydrogen" | "hydrogens" => single(Term::Hydrogen)?,
                "backbone" => single(Term::Backbone)?,
                "sidechain" | "sidechains" => single(Term::Sidechain)?,
                "polymer" => single(Term::Polymer)?,
                "ion" | "ions" => single(Term::Ion)?,
                // `chain A`, `chain A,B`, `chain A B C`.
                "chain" | "chains" => {
                    let list: Vec<String> = words[1..].iter().flat_map(|w| w.split(',')).filter(|c| !c.is_empty()).map(str::to_string).collect();
                    if list.is_empty() {
                        return Err(err("\"chain\" takes one or more chain ids (chain A, chain A,B)".into()));
                    }
                    Term::Chain(list)
                }
                "resname" => Term::ResName(arg()?.to_ascii_uppercase()),
                "element" => {
                    let a = arg()?;
                    Term::Element(Element::from_symbol(a).ok_or_else(|| err(format!("unknown element {}", super::quote_term(a))))?)
                }
                // `resid 10`, `resid 10-20`, `resid 1-5,9,30-40`, `resid 1-5 9`.
                "resid" | "resids" => {
                    let mut ranges = Vec::new();
                    for a in words[1..].iter().flat_map(|w| w.split(',')).filter(|a| !a.is_empty()) {
                        // A '-' after the first character splits a range (the first may be a sign).
                        let (lo, hi) = match a.char_indices().skip(1).find(|&(_, c)| c == '-').map(|(k, _)| k) {
                            Some(k) => (a[..k].parse::<i32>(), a[k + 1..].parse::<i32>()),
                            None => (a.parse::<i32>(), a.parse::<i32>()),
                        };
                        match (lo, hi) {
                            (Ok(l), Ok(h)) if l <= h => ranges.push((l, h)),
                            _ => return Err(err(format!("resid wants N or N-M (comma-separated), got {}", super::quote_term(a)))),
                        }
                    }
                    if ranges.is_empty() {
                        return Err(err("resid wants N or N-M (comma-separated)".into()));
                    }
                    Term::Resid(ranges)
                }
                other => {
                    return Err(err(format!(
                        "unknown term {}; known: all, protein, nucleic, polymer, water, ligand, ion, hetero, hydrogen, backbone, sidechain, chain X[,Y], resname X, element X, resid N-M[,K]",
                        super::quote_term(other)
                    )))
                }
            };
            terms.push((negate, term));
        }
        Ok(Selection { text: text.trim().to_string(), terms })
    }

    pub fn as_str(&self) -> &str {
        &self.text
    }

    /// Whether the atom is selected.
    pub fn matches(&self, a: &Atom) -> bool {
        self.terms.iter().all(|(neg, t)| term_matches(t, a) != *neg)
    }
}

fn split_and(s: &str) -> Vec<String> {
    let mut out = vec![String::new()];
    for w in s.split_whitespace() {
        if w.eq_ignore_ascii_case("and") {
            out.push(String::new());
        } else {
            let cur = out.last_mut().expect("non-empty");
            if !cur.is_empty() {
                cur.push(' ');
            }
            cur.push_str(w);
        }
    }
    out
}

const ION: [&str; 24] =
    ["NA", "K", "CL", "MG", "CA", "ZN", "MN", "FE", "FE2", "CU", "CU1", "CO", "NI", "CD", "HG", "SR", "BA", "CS", "RB", "LI", "BR", "IOD", "F", "AL"];
const WATER: [&str; 6] = ["HOH", "WAT", "H2O", "DOD", "SOL", "TIP3"];

fn is_water(res: &str) -> bool {
    WATER.contains(&res)
}

fn term_matches(t: &Term, a: &Atom) -> bool {
    let res = a.residue_name.as_str();
    match t {
        Term::All => true,
        Term::Protein => is_amino(res),
        Term::Nucleic => is_nucleic(res),
        Term::Water => is_water(res),
        Term::Ligand => a.hetero && !is_water(res) && !is_amino(res) && !is_nucleic(res),
        Term::Hetero => a.hetero,
        Term::Hydrogen => a.element == Element::H || a.element.0 == 1,
        Term::Backbone => {
            let n = a.name.as_str();
            (is_amino(res) && matches!(n, "N" | "CA" | "C" | "O" | "OXT"))
                || (is_nucleic(res) && matches!(n, "P" | "OP1" | "OP2" | "O5'" | "C5'" | "C4'" | "C3'" | "O3'" | "O1P" | "O2P"))
        }
        Term::Sidechain => is_amino(res) && !matches!(a.name.as_str(), "N" | "CA" | "C" | "O" | "OXT" | "H" | "HA" | "H1" | "H2" | "H3"),
        Term::Polymer => is_amino(res) || is_nucleic(res),
        Term::Ion => ION.contains(&res),
        Term::Chain(c) => c.contains(&a.chain),
        Term::ResName(r) => res.eq_ignore_ascii_case(r),
        Term::Element(e) => a.element == *e,
        Term::Resid(r) => r.iter().any(|(lo, hi)| (*lo..=*hi).contains(&a.residue_seq)),
    }
}

/// One representation of a molecule.
#[derive(Clone, Debug, PartialEq)]
pub struct Representation {
    pub style: Style,
    pub color: ColorBy,
    pub selection: Selection,
    /// Specular, shininess and opacity; `diffuse` is replaced by the colour scheme.
    pub material: Material,
    /// Sphere radius as a multiple of the van der Waals radius (space-filling, ball-and-stick).
    pub atom_scale: f32,
    /// Bond cylinder radius in Å (ball-and-stick, licorice; also the licorice sphere radius).
    pub bond_radius: f32,
    /// Grid spacing, Gaussian width and level of the surface style.
    pub surface: super::surface::SurfaceParams,
}

impl Representation {
    /// A style with its default radii, colour by element, every atom but water, opaque.
    pub fn new(style: Style) -> Self {
        Representation {
            style,
            color: ColorBy::Element,
            selection: Selection::parse("not water").expect("valid"),
            material: Material { diffuse: [1.0; 3], specular: [0.25; 3], shininess: 48.0, opacity: 1.0 },
            atom_scale: style.default_atom_scale(),
            bond_radius: style.default_bond_radius(),
            surface: super::surface::SurfaceParams::default(),
        }
    }

    pub fn validate(&self) -> Result<(), RepresentationError> {
        let style = self.style.name();
        self.material.validate().map_err(|source| RepresentationError::Material { style, source })?;
        if let ColorBy::Uniform(c) = &self.color {
            if !c.iter().all(|v| v.is_finite() && (0.0..=1.0).contains(v)) {
                return Err(RepresentationError::BadColor { style, color: *c });
            }
        }
        if self.style == Style::Surface {
            self.surface.validate().map_err(|reason| RepresentationError::Surface { style, reason })?;
        }
        let (s, b) = (self.atom_scale, self.bond_radius);
        if !s.is_finite() || !b.is_finite() || s < 0.0 || b < 0.0 {
            return Err(RepresentationError::BadRadii { style, atom_scale: s, bond_radius: b });
        }
        match self.style {
            // Ball-and-stick with atom_scale 0 draws the sticks alone.
            Style::SpaceFilling if s <= 0.0 => Err(RepresentationError::ZeroAtomScale { style }),
            Style::BallAndStick | Style::Licorice if b <= 0.0 => Err(RepresentationError::ZeroBondRadius { style }),
            _ => Ok(()),
        }
    }
}

/// Why a [`Representation`] is invalid.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RepresentationError {
    #[error("representation {style}: {source}")]
    Material { style: &'static str, source: crate::mesh::MaterialError },
    #[error("representation {style}: atom_scale {atom_scale} and bond_radius {bond_radius} must be finite and >= 0")]
    BadRadii { style: &'static str, atom_scale: f32, bond_radius: f32 },
    #[error("representation {style}: color [{}, {}, {}] must have components in [0, 1]", color[0], color[1], color[2])]
    BadColor { style: &'static str, color: [f32; 3] },
    #[error("representation {style}: atom_scale must be > 0")]
    ZeroAtomScale { style: &'static str },
    #[error("representation {style}: bond_radius must be > 0")]
    ZeroBondRadius { style: &'static str },
    #[error("representation {style}: {reason}")]
    Surface { style: &'static str, reason: String },
}

impl Default for Representation {
    fn default() -> Self {
        Representation::new(Style::BallAndStick)
    }
}

/// A sphere in the molecule's frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    pub center: Vec3,
    pub radius: f32,
    /// Linear RGB.
    pub color: [f32; 3],
    /// Index of the representation (its material).
    pub representation: u32,
    /// Index into `Molecule::atoms`.
    pub atom: u32,
}

/// A capped cylinder from `p0` to `p1`, coloured `color0` on the half at `p0` and `color1` on
/// the half at `p1` (a bond between two atoms, each half in its atom's colour).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cylinder {
    pub p0: Vec3,
    pub p1: Vec3,
    pub radius: f32,
    pub color0: [f32; 3],
    pub color1: [f32; 3],
    pub representation: u32,
    /// The bonded atoms (indices into `Molecule::atoms`).
    pub atoms: [u32; 2],
}

/// The analytic primitives of a molecule's representations.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MoleculeGeometry {
    pub spheres: Vec<Sphere>,
    pub cylinders: Vec<Cylinder>,
}

impl MoleculeGeometry {
    pub fn is_empty(&self) -> bool {
        self.spheres.is_empty() && self.cylinders.is_empty()
    }
    /// Bounds of every primitive (radii included); `None` when empty.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for s in &self.spheres {
            lo = lo.min(s.center - s.radius);
            hi = hi.max(s.center + s.radius);
        }
        for c in &self.cylinders {
            lo = lo.min(c.p0.min(c.p1) - c.radius);
            hi = hi.max(c.p0.max(c.p1) + c.radius);
        }
        (lo.x <= hi.x).then_some((lo, hi))
    }
}

/// 12 well-separated chain colours (linear RGB).
const CHAIN_PALETTE: [[f32; 3]; 12] = [
    [0.12, 0.47, 0.71],
    [1.00, 0.50, 0.05],
    [0.17, 0.63, 0.17],
    [0.84, 0.15, 0.16],
    [0.58, 0.40, 0.74],
    [0.55, 0.34, 0.29],
    [0.89, 0.47, 0.76],
    [0.50, 0.50, 0.50],
    [0.74, 0.74, 0.13],
    [0.09, 0.75, 0.81],
    [0.68, 0.78, 0.91],
    [1.00, 0.73, 0.47],
];

/// Residue-type colour: hydrophobic, polar, acidic, basic, nucleic, water, other.
fn residue_color(res: &str) -> [f32; 3] {
    match res {
        "ALA" | "VAL" | "LEU" | "ILE" | "MET" | "PHE" | "TRP" | "PRO" | "GLY" | "MSE" => [0.85, 0.85, 0.85],
        "SER" | "THR" | "ASN" | "GLN" | "CYS" | "TYR" | "HIS" | "HID" | "HIE" | "CYX" | "SEC" => [0.30, 0.80, 0.30],
        "ASP" | "GLU" => [0.90, 0.15, 0.15],
        "ARG" | "LYS" | "HIP" => [0.20, 0.35, 0.95],
        r if is_nucleic(r) => [0.95, 0.60, 0.10],
        r if is_water(r) => [0.55, 0.75, 1.00],
        _ => [0.80, 0.30, 0.80],
    }
}

/// Blue (low) - white - red (high) map of `x` in [0, 1].
pub fn blue_white_red(x: f32) -> [f32; 3] {
    let x = if x.is_finite() { x.clamp(0.0, 1.0) } else { 0.5 };
    if x < 0.5 {
        let k = x * 2.0;
        [k, k, 1.0]
    } else {
        let k = (1.0 - x) * 2.0;
        [1.0, k, k]
    }
}

/// Per-atom colours of a scheme.
pub fn atom_colors(m: &Molecule, scheme: &ColorBy) -> Vec<[f32; 3]> {
    match scheme {
        ColorBy::Element => m.atoms.par_iter().map(|a| a.element.cpk_color()).collect(),
        ColorBy::Chain => {
            // Chain rank in order of first appearance, looked up by name (a 1M-atom structure
            // has a thousand chains: a linear search per atom was 10^9 comparisons).
            let rank: std::collections::HashMap<&str, usize> = m.chains().into_iter().enumerate().map(|(k, c)| (c, k)).collect();
            m.atoms.par_iter().map(|a| CHAIN_PALETTE[rank.get(a.chain.as_str()).copied().unwrap_or(0) % CHAIN_PALETTE.len()]).collect()
        }
        ColorBy::ResidueType => m.atoms.par_iter().map(|a| residue_color(&a.residue_name)).collect(),
        ColorBy::BFactor => {
            let (lo, hi) =
                m.atoms.iter().filter(|a| a.b_factor.is_finite()).fold((f32::INFINITY, f32::NEG_INFINITY), |(l, h), a| (l.min(a.b_factor), h.max(a.b_factor)));
            let span = if hi > lo { hi - lo } else { 1.0 };
            m.atoms.par_iter().map(|a| blue_white_red((a.b_factor - lo) / span)).collect()
        }
        ColorBy::Uniform(c) => vec![*c; m.atoms.len()],
        ColorBy::SecondaryStructure => super::secondary::atom_colors(m),
        ColorBy::Rainbow => super::backbone::rainbow_atom_colors(m),
    }
}

/// Bounds of what [`build_geometry`] would draw, without building it (for framing and the
/// viewer's per-frame checks): the selected atom centres, padded by the largest sphere or bond
/// radius of the representations. Never smaller than the geometry's bounds.
pub fn geometry_bounds(m: &Molecule, reps: &[Representation]) -> Option<(Vec3, Vec3)> {
    let mut lo = Vec3::splat(f32::INFINITY);
    let mut hi = Vec3::splat(f32::NEG_INFINITY);
    let mut pad = 0.0f32;
    for rep in reps {
        for a in m.atoms.iter().filter(|a| a.position.is_finite() && rep.selection.matches(a)) {
            let r = match rep.style {
                Style::SpaceFilling | Style::BallAndStick => (a.element.vdw_radius() * rep.atom_scale).max(rep.bond_radius),
                Style::Licorice => rep.bond_radius,
                // The widest cartoon part (an arrow head) is 1.7 Å from the curve.
                Style::Cartoon => 2.0,
                Style::Surface => rep.surface.sphere_radius(rep.surface.radius_scale * a.element.vdw_radius()) + rep.surface.spacing,
            };
            pad = pad.max(r);
            lo = lo.min(a.position);
            hi = hi.max(a.position);
        }
    }
    (lo.x <= hi.x).then_some((lo - pad, hi + pad))
}

/// The spheres and cylinders of every representation, in the molecule's frame. Atoms with a
/// non-finite position are skipped (and so are their bonds). Each representation's atoms and
/// bonds are turned into primitives in parallel; the order is that of the atoms and bonds.
pub fn build_geometry(m: &Molecule, reps: &[Representation]) -> MoleculeGeometry {
    let mut g = MoleculeGeometry::default();
    for (ri, rep) in reps.iter().enumerate() {
        let colors = atom_colors(m, &rep.color);
        let selected: Vec<bool> = m.atoms.par_iter().map(|a| a.position.is_finite() && rep.selection.matches(a)).collect();
        let sphere_radius = |a: &Atom| match rep.style {
            Style::SpaceFilling | Style::BallAndStick => a.element.vdw_radius() * rep.atom_scale,
            Style::Licorice => rep.bond_radius,
            Style::Cartoon | Style::Surface => 0.0,
        };
        let has_spheres = !(rep.style == Style::BallAndStick && rep.atom_scale == 0.0);
        if has_spheres {
            g.spheres.par_extend(m.atoms.par_iter().enumerate().filter_map(|(i, a)| {
                let radius = if selected[i] { sphere_radius(a) } else { 0.0 };
                (radius > 0.0).then(|| Sphere { center: a.position, radius, color: colors[i], representation: ri as u32, atom: i as u32 })
            }));
        }
        if matches!(rep.style, Style::BallAndStick | Style::Licorice) {
            g.cylinders.par_extend(m.bonds.par_iter().filter_map(|&[a, b]| {
                let (ia, ib) = (a as usize, b as usize);
                if ia >= m.atoms.len() || ib >= m.atoms.len() || !selected[ia] || !selected[ib] {
                    return None;
                }
                let (p0, p1) = (m.atoms[ia].position, m.atoms[ib].position);
                if p0.distance_squared(p1) <= 0.0 {
                    return None;
                }
                Some(Cylinder { p0, p1, radius: rep.bond_radius, color0: colors[ia], color1: colors[ib], representation: ri as u32, atoms: [a, b] })
            }));
        }
    }
    g
}
