//! Chemical elements: symbols, covalent and van der Waals radii, CPK colours.

/// A chemical element by atomic number (1..=118); 0 = unknown (`X`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Element(pub u8);

impl Element {
    pub const UNKNOWN: Element = Element(0);
    pub const H: Element = Element(1);
    pub const C: Element = Element(6);
    pub const N: Element = Element(7);
    pub const O: Element = Element(8);
    pub const S: Element = Element(16);

    /// From a symbol, case-insensitive (`"C"`, `"CL"`, `"Fe"`); `None` if unknown.
    pub fn from_symbol(s: &str) -> Option<Element> {
        let _ = s;
        todo!()
    }
    /// Symbol with conventional case (`"C"`, `"Cl"`); `"X"` for unknown.
    pub fn symbol(self) -> &'static str {
        todo!()
    }
    /// Covalent radius in Å (unknown elements: 0.77, carbon's).
    pub fn covalent_radius(self) -> f32 {
        todo!()
    }
    /// Van der Waals radius in Å (unknown elements: 1.7, carbon's).
    pub fn vdw_radius(self) -> f32 {
        todo!()
    }
    /// CPK / Jmol colour, linear RGB in [0, 1].
    pub fn cpk_color(self) -> [f32; 3] {
        todo!()
    }
}
