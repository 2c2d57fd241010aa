//! Chemical elements: symbols, covalent and van der Waals radii, CPK colours.
//!
//! Sources (values transcribed by hand from the publications' tables):
//! - Covalent radii: B. Cordero et al., "Covalent radii revisited", Dalton Trans. 2008, 2832–2838
//!   (doi:10.1039/b801115j), Table 2, for Z = 1..=96. Carbon is the sp³ value (0.76; sp² 0.73,
//!   sp 0.69); Mn, Fe and Co are the low-spin values (1.39, 1.32, 1.26). Z = 97..=118 have no
//!   Cordero value and get 1.50 Å (our choice, close to Pyykkö's single-bond radii of the heavy
//!   actinides).
//! - Van der Waals radii: A. Bondi, J. Phys. Chem. 68 (1964) 441 where Bondi gives one (38
//!   elements: H, He, Li, C, N, O, F, Ne, Na, Mg, Si, P, S, Cl, Ar, K, Ni, Cu, Zn, Ga, As, Se, Br,
//!   Kr, Pd, Ag, Cd, In, Sn, Te, I, Xe, Pt, Au, Hg, Tl, Pb, U); otherwise S. Alvarez, "A cartography
//!   of the van der Waals territories", Dalton Trans. 42 (2013) 8617 (doi:10.1039/c3dt50599e),
//!   which covers Z up to 99 (Es) except Pm, Po, At, Rn, Fr and Ra; those and Z >= 100 get 2.0 Å.
//! - Colours: the Jmol element colours (<https://jmol.sourceforge.net/jscolors/>), Z = 1..=109.
//!   They are sRGB-encoded 8-bit values; [`Element::cpk_color`] returns them as `hex / 255`
//!   (what Jmol shows), [`Element::cpk_color_linear`] decoded to linear RGB. Z >= 110 and unknown
//!   atoms get Jmol's deep pink for unknown types (`FF1493`).

/// A chemical element by atomic number (1..=118); 0 = unknown (`X`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Element(pub u8);

/// Symbols with conventional case, index = Z - 1.
const SYMBOLS: [&str; 118] = [
    "H", "He", "Li", "Be", "B", "C", "N", "O", "F", "Ne", "Na", "Mg", "Al", "Si", "P", "S", "Cl", "Ar", "K", "Ca", "Sc", "Ti", "V", "Cr", "Mn", "Fe", "Co",
    "Ni", "Cu", "Zn", "Ga", "Ge", "As", "Se", "Br", "Kr", "Rb", "Sr", "Y", "Zr", "Nb", "Mo", "Tc", "Ru", "Rh", "Pd", "Ag", "Cd", "In", "Sn", "Sb", "Te", "I",
    "Xe", "Cs", "Ba", "La", "Ce", "Pr", "Nd", "Pm", "Sm", "Eu", "Gd", "Tb", "Dy", "Ho", "Er", "Tm", "Yb", "Lu", "Hf", "Ta", "W", "Re", "Os", "Ir", "Pt", "Au",
    "Hg", "Tl", "Pb", "Bi", "Po", "At", "Rn", "Fr", "Ra", "Ac", "Th", "Pa", "U", "Np", "Pu", "Am", "Cm", "Bk", "Cf", "Es", "Fm", "Md", "No", "Lr", "Rf", "Db",
    "Sg", "Bh", "Hs", "Mt", "Ds", "Rg", "Cn", "Nh", "Fl", "Mc", "Lv", "Ts", "Og",
];

/// Cordero et al. 2008 covalent radii in Å, index = Z - 1, Z = 1..=96 (H .. Cm).
const COVALENT: [f32; 96] = [
    0.31, 0.28, // H He
    1.28, 0.96, 0.84, 0.76, 0.71, 0.66, 0.57, 0.58, // Li .. Ne
    1.66, 1.41, 1.21, 1.11, 1.07, 1.05, 1.02, 1.06, // Na .. Ar
    2.03, 1.76, 1.70, 1.60, 1.53, 1.39, 1.39, 1.32, 1.26, 1.24, 1.32, 1.22, 1.22, 1.20, 1.19, 1.20, 1.20, 1.16, // K .. Kr
    2.20, 1.95, 1.90, 1.75, 1.64, 1.54, 1.47, 1.46, 1.42, 1.39, 1.45, 1.44, 1.42, 1.39, 1.39, 1.38, 1.39, 1.40, // Rb .. Xe
    2.44, 2.15, // Cs Ba
    2.07, 2.04, 2.03, 2.01, 1.99, 1.98, 1.98, 1.96, 1.94, 1.92, 1.92, 1.89, 1.90, 1.87, 1.87, // La .. Lu
    1.75, 1.70, 1.62, 1.51, 1.44, 1.41, 1.36, 1.36, 1.32, 1.45, 1.46, 1.48, 1.40, 1.50, 1.50, // Hf .. Rn
    2.60, 2.21, // Fr Ra
    2.15, 2.06, 2.00, 1.96, 1.90, 1.87, 1.80, 1.69, // Ac .. Cm
];

/// Covalent radius of elements without a Cordero value (Z = 97..=118).
const COVALENT_HEAVY: f32 = 1.50;

/// Van der Waals radii in Å, index = Z - 1, Z = 1..=99; 0 = no value in either source.
/// Bondi 1964 where marked `b`, the rest Alvarez 2013.
const VDW: [f32; 99] = [
    1.20, 1.40, // H b, He b
    1.82, 1.98, 1.91, 1.70, 1.55, 1.52, 1.47, 1.54, // Li b, Be, B, C b, N b, O b, F b, Ne b
    2.27, 1.73, 2.25, 2.10, 1.80, 1.80, 1.75, 1.88, // Na b, Mg b, Al, Si b, P b, S b, Cl b, Ar b
    2.75, 2.62, 2.58, 2.46, 2.42, 2.45, 2.45, 2.44, 2.40, 1.63, 1.40, 1.39, // K b, Ca, Sc, Ti, V, Cr, Mn, Fe, Co, Ni b, Cu b, Zn b
    1.87, 2.29, 1.85, 1.90, 1.85, 2.02, // Ga b, Ge, As b, Se b, Br b, Kr b
    3.21, 2.84, 2.75, 2.52, 2.56, 2.45, 2.44, 2.46, 2.44, 1.63, 1.72, 1.58, // Rb, Sr, Y, Zr, Nb, Mo, Tc, Ru, Rh, Pd b, Ag b, Cd b
    1.93, 2.17, 2.47, 2.06, 1.98, 2.16, // In b, Sn b, Sb, Te b, I b, Xe b
    3.48, 3.03, // Cs, Ba
    2.98, 2.88, 2.92, 2.95, 0.0, 2.90, 2.87, 2.83, 2.79, 2.87, 2.81, 2.83, 2.79, 2.80, 2.74, // La .. Lu (no Pm)
    2.63, 2.53, 2.57, 2.49, 2.48, 2.41, 1.75, 1.66, 1.55, 1.96, 2.02, 2.54, 0.0, 0.0,
    0.0, // Hf, Ta, W, Re, Os, Ir, Pt b, Au b, Hg b, Tl b, Pb b, Bi, Po, At, Rn
    0.0, 0.0, // Fr, Ra
    2.80, 2.93, 2.88, 1.86, 2.82, 2.81, 2.83, 3.05, 3.40, 3.05, 2.70, // Ac, Th, Pa, U b, Np, Pu, Am, Cm, Bk, Cf, Es
];

/// Van der Waals radius of elements with no value in either source.
const VDW_FALLBACK: f32 = 2.0;

/// Jmol colours (sRGB, `0xRRGGBB`), index = Z - 1, Z = 1..=109.
const JMOL: [u32; 109] = [
    0xFFFFFF, 0xD9FFFF, 0xCC80FF, 0xC2FF00, 0xFFB5B5, 0x909090, 0x3050F8, 0xFF0D0D, 0x90E050, 0xB3E3F5, // H .. Ne
    0xAB5CF2, 0x8AFF00, 0xBFA6A6, 0xF0C8A0, 0xFF8000, 0xFFFF30, 0x1FF01F, 0x80D1E3, // Na .. Ar
    0x8F40D4, 0x3DFF00, 0xE6E6E6, 0xBFC2C7, 0xA6A6AB, 0x8A99C7, 0x9C7AC7, 0xE06633, 0xF090A0, 0x50D050, 0xC88033, 0x7D80B0, // K .. Zn
    0xC28F8F, 0x668F8F, 0xBD80E3, 0xFFA100, 0xA62929, 0x5CB8D1, // Ga .. Kr
    0x702EB0, 0x00FF00, 0x94FFFF, 0x94E0E0, 0x73C2C9, 0x54B5B5, 0x3B9E9E, 0x248F8F, 0x0A7D8C, 0x006985, 0xC0C0C0, 0xFFD98F, // Rb .. Cd
    0xA67573, 0x668080, 0x9E63B5, 0xD47A00, 0x940094, 0x429EB0, // In .. Xe
    0x57178F, 0x00C900, // Cs Ba
    0x70D4FF, 0xFFFFC7, 0xD9FFC7, 0xC7FFC7, 0xA3FFC7, 0x8FFFC7, 0x61FFC7, 0x45FFC7, 0x30FFC7, 0x1FFFC7, 0x00FF9C, 0x00E675, 0x00D452, 0x00BF38,
    0x00AB24, // La .. Lu
    0x4DC2FF, 0x4DA6FF, 0x2194D6, 0x267DAB, 0x266696, 0x175487, 0xD0D0E0, 0xFFD123, 0xB8B8D0, 0xA6544D, 0x575961, 0x9E4FB5, 0xAB5C00, 0x754F45,
    0x428296, // Hf .. Rn
    0x420066, 0x007D00, // Fr Ra
    0x70ABFA, 0x00BAFF, 0x00A1FF, 0x008FFF, 0x0080FF, 0x006BFF, 0x545CF2, 0x785CE3, 0x8A4FE3, 0xA136D4, 0xB31FD4, 0xB31FBA, 0xB30DA6, 0xBD0D87,
    0xC70066, // Ac .. Lr
    0xCC0059, 0xD1004F, 0xD90045, 0xE00038, 0xE6002E, 0xEB0026, // Rf .. Mt
];

/// Colour of unknown atoms and of Z >= 110 (Jmol's colour for unknown atom types).
const UNKNOWN_COLOR: u32 = 0xFF1493;

fn rgb(hex: u32) -> [f32; 3] {
    [((hex >> 16) & 0xff) as f32 / 255.0, ((hex >> 8) & 0xff) as f32 / 255.0, (hex & 0xff) as f32 / 255.0]
}

/// sRGB transfer function, decoded (IEC 61966-2-1).
fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

impl Element {
    pub const UNKNOWN: Element = Element(0);
    pub const H: Element = Element(1);
    pub const C: Element = Element(6);
    pub const N: Element = Element(7);
    pub const O: Element = Element(8);
    pub const S: Element = Element(16);

    /// From a symbol, case-insensitive (`"C"`, `"CL"`, `"Fe"`); `None` if unknown. `D` and `T`
    /// (deuterium, tritium) read as hydrogen. Surrounding whitespace is ignored.
    pub fn from_symbol(s: &str) -> Option<Element> {
        Self::from_symbol_bytes(s.trim().as_bytes())
    }

    /// [`Element::from_symbol`] on bytes (no surrounding whitespace allowed).
    pub fn from_symbol_bytes(s: &[u8]) -> Option<Element> {
        let (a, b) = match *s {
            [a] => (a.to_ascii_uppercase(), None),
            [a, b] => (a.to_ascii_uppercase(), Some(b.to_ascii_lowercase())),
            _ => return None,
        };
        if b.is_none() && (a == b'D' || a == b'T') {
            return Some(Element::H);
        }
        SYMBOLS
            .iter()
            .position(|sym| {
                let sb = sym.as_bytes();
                sb[0] == a && sb.get(1).copied() == b
            })
            .map(|i| Element(i as u8 + 1))
    }

    /// From an atomic number; `None` outside 1..=118.
    pub fn from_number(z: u8) -> Option<Element> {
        (1..=118).contains(&z).then_some(Element(z))
    }

    /// Atomic number (0 for unknown).
    pub fn number(self) -> u8 {
        self.0
    }

    fn index(self) -> Option<usize> {
        (1..=118).contains(&self.0).then(|| self.0 as usize - 1)
    }

    /// Symbol with conventional case (`"C"`, `"Cl"`); `"X"` for unknown.
    pub fn symbol(self) -> &'static str {
        self.index().map_or("X", |i| SYMBOLS[i])
    }

    /// Covalent radius in Å (Cordero et al. 2008; unknown elements: 0.76, carbon's).
    pub fn covalent_radius(self) -> f32 {
        match self.index() {
            None => COVALENT[5],
            Some(i) => COVALENT.get(i).copied().unwrap_or(COVALENT_HEAVY),
        }
    }

    /// Van der Waals radius in Å (Bondi 1964, else Alvarez 2013, else 2.0; unknown elements:
    /// 1.7, carbon's).
    pub fn vdw_radius(self) -> f32 {
        match self.index() {
            None => VDW[5],
            Some(i) => match VDW.get(i).copied() {
                Some(r) if r > 0.0 => r,
                _ => VDW_FALLBACK,
            },
        }
    }

    /// CPK / Jmol colour as Jmol lists it: sRGB-encoded, `hex / 255` in [0, 1] (not linear;
    /// see [`Element::cpk_color_linear`]).
    pub fn cpk_color(self) -> [f32; 3] {
        rgb(self.index().and_then(|i| JMOL.get(i).copied()).unwrap_or(UNKNOWN_COLOR))
    }

    /// [`Element::cpk_color`] decoded from sRGB to linear RGB in [0, 1].
    pub fn cpk_color_linear(self) -> [f32; 3] {
        self.cpk_color().map(srgb_to_linear)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn symbols_round_trip() {
        for z in 1..=118u8 {
            let e = Element(z);
            assert_eq!(Element::from_symbol(e.symbol()), Some(e), "Z = {z}");
            assert_eq!(Element::from_symbol(&e.symbol().to_ascii_uppercase()), Some(e));
            assert_eq!(Element::from_symbol(&e.symbol().to_ascii_lowercase()), Some(e));
        }
        assert_eq!(Element::from_symbol("Og"), Some(Element(118)));
        assert_eq!(Element::from_symbol("CL"), Some(Element(17)));
        assert_eq!(Element::from_symbol(" Fe "), Some(Element(26)));
        assert_eq!(Element::from_symbol("D"), Some(Element::H));
        assert_eq!(Element::from_symbol("Xx"), None);
        assert_eq!(Element::from_symbol(""), None);
        assert_eq!(Element::from_symbol("CAL"), None);
        assert_eq!(Element::UNKNOWN.symbol(), "X");
        assert_eq!(Element(200).symbol(), "X");
    }

    #[test]
    fn radii_and_colours() {
        // Spot checks against the tables of the cited papers.
        assert_eq!(Element::C.covalent_radius(), 0.76);
        assert_eq!(Element::H.covalent_radius(), 0.31);
        assert_eq!(Element::from_symbol("Zn").unwrap().covalent_radius(), 1.22);
        assert_eq!(Element::from_symbol("Cm").unwrap().covalent_radius(), 1.69);
        assert_eq!(Element::from_symbol("Og").unwrap().covalent_radius(), COVALENT_HEAVY);
        assert_eq!(Element::C.vdw_radius(), 1.70);
        assert_eq!(Element::O.vdw_radius(), 1.52);
        assert_eq!(Element::from_symbol("Fe").unwrap().vdw_radius(), 2.44);
        assert_eq!(Element::from_symbol("Rn").unwrap().vdw_radius(), VDW_FALLBACK);
        assert_eq!(Element::UNKNOWN.vdw_radius(), 1.70);
        for z in 0..=255u8 {
            let e = Element(z);
            assert!(e.covalent_radius() > 0.2 && e.covalent_radius() < 3.0);
            assert!(e.vdw_radius() > 1.0 && e.vdw_radius() < 3.5);
            for c in e.cpk_color().into_iter().chain(e.cpk_color_linear()) {
                assert!((0.0..=1.0).contains(&c));
            }
        }
        assert_eq!(Element::O.cpk_color(), [1.0, 13.0 / 255.0, 13.0 / 255.0]);
        assert_eq!(Element::C.cpk_color(), [144.0 / 255.0; 3]);
        let lin = Element::C.cpk_color_linear()[0];
        assert!((lin - 0.2789).abs() < 1e-3, "{lin}");
    }
}
