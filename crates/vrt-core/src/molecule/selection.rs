//! Selections: which atoms a representation draws. Per-atom terms (protein, chain A, resid
//! 10-20, ...) joined by `and`, negated by `not`, and `within D of SEL`, which needs the other
//! atoms' positions: [`Selection::mask`] evaluates it with a spatial grid of the inner
//! selection's atoms (cells of D Å, so each atom looks at 27 cells, not at every atom).

use std::collections::HashMap;
use std::fmt;

use glam::Vec3;
use rayon::prelude::*;

use super::backbone::{is_amino, is_nucleic};
use super::{Atom, Element, Molecule};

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
    /// Atoms within this distance (Å) of any atom of the selection (the selection's own atoms
    /// included, as in VMD and ChimeraX).
    Within(f32, Box<Selection>),
}

/// Which atoms a representation draws: terms joined by `and`, each optionally negated with `not`,
/// e.g. `"protein"`, `"ligand"`, `"not water"`, `"chain A and not hydrogen"`, `"resname RET"`,
/// `"element S"`, `"resid 10-20"`, `"chain A,B"`, `"all"`. Terms: all, protein, nucleic,
/// polymer (protein or nucleic), ion (monatomic ion residues), sidechain, water, ligand (hetero
/// atoms that are not water), hetero, hydrogen, backbone, chain X, resname X, element X,
/// resid N | N-M[,K...], within D of SEL (SEL one term, or any selection in parentheses:
/// `within 5 of (resname RET and chain A)`).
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
        for clause in split_and(lowered).map_err(err)? {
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
                "within" => parse_within(&words).map_err(err)?,
                h if h.starts_with('(') => return Err(err("parentheses group only the selection after \"within D of\"".into())),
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
                        "unknown term {}; known: all protein nucleic polymer water ligand ion hetero hydrogen backbone sidechain, chain X, resname X, element X, resid N-M, within D of SEL",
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

    /// Whether the atom is selected, for selections of per-atom terms only. A `within` term
    /// needs the other atoms: it matches nothing here (use [`Selection::mask`], which every
    /// representation uses, or check [`Selection::needs_molecule`]).
    pub fn matches(&self, a: &Atom) -> bool {
        self.terms.iter().all(|(neg, t)| term_matches(t, a) != *neg)
    }

    /// Whether the selection has a `within` term (anywhere), so that [`Selection::matches`]
    /// cannot decide it atom by atom.
    pub fn needs_molecule(&self) -> bool {
        self.terms.iter().any(|(_, t)| matches!(t, Term::Within(..)))
    }

    /// Which atoms of `m` are selected, one flag per atom (in parallel; a `within` term by a
    /// spatial grid of its inner selection's atoms).
    pub fn mask(&self, m: &Molecule) -> Vec<bool> {
        if !self.needs_molecule() {
            return m.atoms.par_iter().map(|a| self.matches(a)).collect();
        }
        let mut mask = vec![true; m.atoms.len()];
        for (neg, t) in &self.terms {
            let term: Vec<bool> = match t {
                Term::Within(d, inner) => within(m, *d, &inner.mask(m)),
                t => m.atoms.par_iter().map(|a| term_matches(t, a)).collect(),
            };
            mask.par_iter_mut().zip(term).for_each(|(k, x)| *k &= x != *neg);
        }
        mask
    }
}

/// `within D of SEL` from its words (`within`, D, `of`, the rest).
fn parse_within(words: &[&str]) -> Result<Term, String> {
    const FORM: &str = "within wants \"within D of SELECTION\" (D in Å, e.g. within 5 of ligand)";
    if words.len() < 4 || !words[2].eq_ignore_ascii_case("of") {
        return Err(FORM.into());
    }
    let d: f32 = words[1].parse().map_err(|_| format!("{FORM}; {} is not a distance", super::quote_term(words[1])))?;
    if !(d.is_finite() && d >= 0.0) {
        return Err(format!("within: the distance {d} must be finite and >= 0"));
    }
    let rest = words[3..].join(" ");
    let inner = match rest.strip_prefix('(') {
        Some(r) => r.strip_suffix(')').ok_or_else(|| format!("within: unbalanced parentheses in {}", super::quote_term(&rest)))?,
        None => rest.as_str(),
    };
    let sel = Selection::parse(inner).map_err(|e| format!("within {d} of: {}", e.reason))?;
    Ok(Term::Within(d, Box::new(sel)))
}

/// Atoms within `d` of any atom flagged in `inner`: the inner atoms binned into cells of
/// `max(d, 1)` Å, each atom testing the 27 cells around its own.
fn within(m: &Molecule, d: f32, inner: &[bool]) -> Vec<bool> {
    let cell = d.max(1.0);
    let key = |p: Vec3| {
        let c = (p / cell).floor();
        (c.x as i32, c.y as i32, c.z as i32)
    };
    let mut grid: HashMap<(i32, i32, i32), Vec<Vec3>> = HashMap::new();
    for (a, _) in m.atoms.iter().zip(inner).filter(|(a, &s)| s && a.position.is_finite()) {
        grid.entry(key(a.position)).or_default().push(a.position);
    }
    let d2 = d * d;
    m.atoms
        .par_iter()
        .map(|a| {
            if !a.position.is_finite() || grid.is_empty() {
                return false;
            }
            let (x, y, z) = key(a.position);
            (-1..=1).any(|i| {
                (-1..=1).any(|j| (-1..=1).any(|k| grid.get(&(x + i, y + j, z + k)).is_some_and(|ps| ps.iter().any(|p| p.distance_squared(a.position) <= d2))))
            })
        })
        .collect()
}

/// The clauses between top-level `and`s (an `and` inside parentheses stays in its clause).
fn split_and(s: &str) -> Result<Vec<String>, String> {
    let mut out = vec![String::new()];
    let mut depth = 0i32;
    for w in s.split_whitespace() {
        if w.eq_ignore_ascii_case("and") && depth == 0 {
            out.push(String::new());
        } else {
            let cur = out.last_mut().expect("non-empty");
            if !cur.is_empty() {
                cur.push(' ');
            }
            cur.push_str(w);
            depth += w.matches('(').count() as i32 - w.matches(')').count() as i32;
            if depth < 0 {
                return Err("a \")\" without its \"(\"".into());
            }
        }
    }
    if depth != 0 {
        return Err("a \"(\" without its \")\"".into());
    }
    Ok(out)
}

const ION: [&str; 24] =
    ["NA", "K", "CL", "MG", "CA", "ZN", "MN", "FE", "FE2", "CU", "CU1", "CO", "NI", "CD", "HG", "SR", "BA", "CS", "RB", "LI", "BR", "IOD", "F", "AL"];
const WATER: [&str; 6] = ["HOH", "WAT", "H2O", "DOD", "SOL", "TIP3"];

pub(crate) fn is_water(res: &str) -> bool {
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
        Term::Within(..) => false,
    }
}
