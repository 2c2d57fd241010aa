//! Molecule representations: which atoms are drawn (a [`Selection`]), how (a [`Style`]: space
//! filling, ball and stick, licorice) and in which colours (a [`ColorBy`] scheme), turned into
//! analytic spheres and capped cylinders ([`MoleculeGeometry`]) in the molecule's own frame.
//!
//! Several representations of one molecule are drawn together (e.g. a licorice ligand inside a
//! translucent space-filling protein); each has its own material (specular, shininess, opacity).

use glam::Vec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::backbone::is_nucleic;
use super::selection::is_water;
pub use super::selection::{Selection, SelectionError};
use super::{Atom, Molecule};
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
            material: Material { diffuse: [1.0; 3], specular: [0.25; 3], shininess: 48.0, opacity: 1.0, ..Default::default() },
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
        let sel = rep.selection.mask(m);
        for a in m.atoms.iter().zip(&sel).filter(|(a, &s)| s && a.position.is_finite()).map(|(a, _)| a) {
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
        let selected: Vec<bool> = m.atoms.par_iter().zip(rep.selection.mask(m)).map(|(a, s)| s && a.position.is_finite()).collect();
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
