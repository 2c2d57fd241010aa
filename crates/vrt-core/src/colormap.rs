//! Colour maps for colouring a volume by a second volume ([`crate::ColorByVolume`]): a few named
//! presets, each a piecewise-linear RGB function of `t` in [0, 1] through evenly spaced knots.

use serde::{Deserialize, Serialize};

/// Entries of a colour-map LUT on the GPU: 257, so that every knot of every preset (at
/// multiples of 1/8 or 1/4) falls exactly on an entry and the linearly interpolated LUT equals
/// [`ColorMap::eval`] (up to f32 rounding).
pub const COLOR_LUT_SIZE: usize = 257;

/// A named colour map, `t = 0` (the low end of the range) to `t = 1` (the high end).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ColorMap {
    /// Red, yellow, green, cyan, blue (ChimeraX's local-resolution look: red = low value = best
    /// resolution, blue = worst).
    #[default]
    Rainbow,
    /// The perceptually uniform viridis map (dark purple to yellow), sampled at 9 points.
    Viridis,
    /// Black to white.
    Grey,
    /// Blue, white, red (a diverging map: white at the middle of the range).
    BlueWhiteRed,
}

const RAINBOW: &[[f32; 3]] = &[[1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0], [0.0, 1.0, 1.0], [0.0, 0.0, 1.0]];
// viridis at t = 0, 1/8, ..., 1 (sRGB values of the published map, as 8-bit triples / 255).
const VIRIDIS: &[[f32; 3]] = &[
    [68.0 / 255.0, 1.0 / 255.0, 84.0 / 255.0],
    [71.0 / 255.0, 44.0 / 255.0, 122.0 / 255.0],
    [59.0 / 255.0, 81.0 / 255.0, 139.0 / 255.0],
    [44.0 / 255.0, 113.0 / 255.0, 142.0 / 255.0],
    [33.0 / 255.0, 144.0 / 255.0, 141.0 / 255.0],
    [39.0 / 255.0, 173.0 / 255.0, 129.0 / 255.0],
    [92.0 / 255.0, 200.0 / 255.0, 99.0 / 255.0],
    [170.0 / 255.0, 220.0 / 255.0, 50.0 / 255.0],
    [253.0 / 255.0, 231.0 / 255.0, 37.0 / 255.0],
];
const GREY: &[[f32; 3]] = &[[0.0; 3], [1.0; 3]];
const BLUE_WHITE_RED: &[[f32; 3]] = &[[0.0, 0.0, 1.0], [1.0, 1.0, 1.0], [1.0, 0.0, 0.0]];

impl ColorMap {
    /// Every preset, in menu order.
    pub const ALL: [ColorMap; 4] = [ColorMap::Rainbow, ColorMap::Viridis, ColorMap::Grey, ColorMap::BlueWhiteRed];

    /// Its name in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            ColorMap::Rainbow => "rainbow",
            ColorMap::Viridis => "viridis",
            ColorMap::Grey => "grey",
            ColorMap::BlueWhiteRed => "blue-white-red",
        }
    }

    /// The preset of a name (`gray` is accepted for `grey`).
    pub fn from_name(s: &str) -> Option<Self> {
        match s.to_ascii_lowercase().as_str() {
            "gray" => Some(ColorMap::Grey),
            n => Self::ALL.into_iter().find(|m| m.name() == n),
        }
    }

    fn knots(self) -> &'static [[f32; 3]] {
        match self {
            ColorMap::Rainbow => RAINBOW,
            ColorMap::Viridis => VIRIDIS,
            ColorMap::Grey => GREY,
            ColorMap::BlueWhiteRed => BLUE_WHITE_RED,
        }
    }

    /// The colour at `t` (clamped to [0, 1]; NaN gives the low end).
    pub fn eval(self, t: f32) -> [f32; 3] {
        let k = self.knots();
        let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
        let x = t * (k.len() - 1) as f32;
        let i = (x.floor() as usize).min(k.len() - 2);
        let f = x - i as f32;
        let (a, b) = (k[i], k[i + 1]);
        [a[0] + (b[0] - a[0]) * f, a[1] + (b[1] - a[1]) * f, a[2] + (b[2] - a[2]) * f]
    }

    /// `n` entries evenly spaced over [0, 1].
    pub fn lut(self, n: usize) -> Vec<[f32; 3]> {
        let d = (n.max(2) - 1) as f32;
        (0..n).map(|i| self.eval(i as f32 / d)).collect()
    }
}

impl std::fmt::Display for ColorMap {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for ColorMap {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::from_name(s).ok_or_else(|| {
            let names: Vec<&str> = Self::ALL.iter().map(|m| m.name()).collect();
            format!("unknown colour map {s:?} (known: {})", names.join(", "))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ends_and_knots() {
        assert_eq!(ColorMap::Rainbow.eval(0.0), [1.0, 0.0, 0.0]);
        assert_eq!(ColorMap::Rainbow.eval(1.0), [0.0, 0.0, 1.0]);
        assert_eq!(ColorMap::Rainbow.eval(0.5), [0.0, 1.0, 0.0]);
        assert_eq!(ColorMap::BlueWhiteRed.eval(0.5), [1.0, 1.0, 1.0]);
        assert_eq!(ColorMap::Grey.eval(0.25), [0.25; 3]);
        assert_eq!(ColorMap::Grey.eval(7.0), [1.0; 3]);
        assert_eq!(ColorMap::Grey.eval(f32::NAN), [0.0; 3]);
    }

    #[test]
    fn the_lut_hits_every_knot() {
        for m in ColorMap::ALL {
            let lut = m.lut(COLOR_LUT_SIZE);
            let knots = m.knots();
            for (j, k) in knots.iter().enumerate() {
                let i = j * (COLOR_LUT_SIZE - 1) / (knots.len() - 1);
                assert!(lut[i].iter().zip(k).all(|(a, b)| (a - b).abs() < 1e-6), "{m}: knot {j}");
            }
        }
    }

    #[test]
    fn names_round_trip() {
        for m in ColorMap::ALL {
            assert_eq!(m.name().parse::<ColorMap>(), Ok(m));
            let t: toml::Value = toml::Value::try_from(m).unwrap();
            assert_eq!(t.as_str(), Some(m.name()));
        }
        assert!("jet".parse::<ColorMap>().unwrap_err().contains("rainbow"));
    }
}
