//! PDBx/mmCIF reader: a small CIF 1.1 tokenizer and the categories a viewer needs.
//!
//! The tokenizer ([`CifTokens`]) follows the CIF 1.1 syntax: `data_` blocks, `loop_`, `_tags`,
//! `#` comments, unquoted values, `'single'` and `"double"` quoted values where a quote ends the
//! value only when whitespace (or the end of the file) follows it (`'O5' A'` is `O5' A`), and
//! text fields from a `;` at the start of a line to the next line starting with `;`. Unquoted `.`
//! (inapplicable) and `?` (unknown) read as missing values; quoted ones are plain strings.
//! Values are slices of the input, so reading allocates per row, not per token.
//!
//! Only the first data block is read. Categories used:
//! - `_atom_site`: columns found by name, in any order. Chain and residue number prefer the
//!   author ids (`auth_asym_id`, `auth_seq_id`), as viewers show them; names prefer
//!   `auth_atom_id`/`auth_comp_id`, falling back to the `label_` ones.
//! - `_struct_conn`: bonds of type `covale` (and its `covale_*` variants) and `disulf`; metal
//!   coordination (`metalc`), hydrogen bonds (`hydrog`) and the rest are not bonds here, nor are
//!   connections between different symmetry copies (`ptnr1_symmetry` != `ptnr2_symmetry`).
//!   Partners are found by label asym id, author residue number (label residue number where the
//!   author one is missing), insertion code and label atom name.
//! - `_pdbx_struct_assembly_gen` with `_pdbx_struct_oper_list`: assemblies (see
//!   [`super::AssemblyPart`] for the operator order).

use std::collections::HashMap;

use glam::{Mat4, Vec3, Vec4};

use super::{bonds, owned, parse_int, resolve_altlocs, Assembly, AssemblyPart, Atom, Element, Molecule, MoleculeOptions};
use crate::LoadErrorKind;

/// Most operators one assembly may expand to (a virus capsid needs 60 to a few thousand).
pub const MAX_ASSEMBLY_OPERATORS: usize = 100_000;

/// A CIF value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Value<'a> {
    /// A string (quotes removed; a text field without its `;` delimiters).
    Str(&'a [u8]),
    /// `?`: unknown.
    Unknown,
    /// `.`: inapplicable.
    Inapplicable,
}

impl<'a> Value<'a> {
    /// The string, `None` for `?` and `.`.
    pub fn str(self) -> Option<&'a [u8]> {
        match self {
            Value::Str(s) => Some(s),
            _ => None,
        }
    }
}

/// A CIF token.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Token<'a> {
    /// `data_NAME` (the name).
    Data(&'a [u8]),
    Loop,
    /// `save_NAME` (save frames are skipped by the reader).
    Save(&'a [u8]),
    /// `_category.item` (the whole tag with its `_`).
    Tag(&'a [u8]),
    Value(Value<'a>),
}

/// The CIF tokenizer.
pub struct CifTokens<'a> {
    s: &'a [u8],
    pos: usize,
    line: usize,
}

/// CIF whitespace, as a table (the tokenizer's inner loops test every byte).
const SPACE: [bool; 256] = {
    let mut t = [false; 256];
    t[b' ' as usize] = true;
    t[b'\t' as usize] = true;
    t[b'\r' as usize] = true;
    t[b'\n' as usize] = true;
    t[0x0b] = true;
    t[0x0c] = true;
    t
};

fn is_space(c: u8) -> bool {
    SPACE[c as usize]
}

impl<'a> CifTokens<'a> {
    pub fn new(s: &'a [u8]) -> Self {
        Self { s, pos: 0, line: 1 }
    }

    /// 1-based line of the next token.
    pub fn line(&self) -> usize {
        self.line
    }

    /// The next token, `Ok(None)` at the end.
    pub fn next_token(&mut self) -> Result<Option<Token<'a>>, LoadErrorKind> {
        let s = self.s;
        // Whitespace and comments.
        while self.pos < s.len() {
            match s[self.pos] {
                b'\n' => {
                    self.line += 1;
                    self.pos += 1;
                }
                b'#' => {
                    while self.pos < s.len() && s[self.pos] != b'\n' {
                        self.pos += 1;
                    }
                }
                c if is_space(c) => self.pos += 1,
                _ => break,
            }
        }
        if self.pos >= s.len() {
            return Ok(None);
        }
        let start = self.pos;
        let c = s[start];
        if c == b';' && (start == 0 || s[start - 1] == b'\n') {
            // Text field: up to the next line that starts with ';'.
            let open_line = self.line;
            let mut i = start + 1;
            loop {
                match s[i..].iter().position(|&b| b == b'\n') {
                    None => {
                        return Err(LoadErrorKind::Truncated(format!("the text field opened by ';' on line {open_line} is never closed")));
                    }
                    Some(k) => {
                        let nl = i + k;
                        self.line += 1;
                        if s.get(nl + 1) == Some(&b';') {
                            let mut body = &s[start + 1..nl];
                            if let Some(b) = body.strip_suffix(b"\r") {
                                body = b;
                            }
                            self.pos = nl + 2;
                            return Ok(Some(Token::Value(Value::Str(body))));
                        }
                        i = nl + 1;
                    }
                }
            }
        }
        if c == b'\'' || c == b'"' {
            // A quote closes only when whitespace or the end follows; a value never spans lines.
            let mut i = start + 1;
            while i < s.len() && s[i] != b'\n' {
                if s[i] == c && (i + 1 == s.len() || is_space(s[i + 1])) {
                    self.pos = i + 1;
                    return Ok(Some(Token::Value(Value::Str(&s[start + 1..i]))));
                }
                i += 1;
            }
            return Err(LoadErrorKind::BadData(format!("line {}: a value opened by {} is not closed on its line", self.line, c as char)));
        }
        let i = s[start..].iter().position(|&b| is_space(b)).map_or(s.len(), |k| start + k);
        self.pos = i;
        let t = &s[start..i];
        let tok = if t[0] == b'_' {
            Token::Tag(t)
        } else if t.eq_ignore_ascii_case(b"loop_") {
            Token::Loop
        } else if t.len() >= 5 && t[..5].eq_ignore_ascii_case(b"data_") {
            Token::Data(&t[5..])
        } else if t.len() >= 5 && t[..5].eq_ignore_ascii_case(b"save_") {
            Token::Save(&t[5..])
        } else if t == b"?" {
            Token::Value(Value::Unknown)
        } else if t == b"." {
            Token::Value(Value::Inapplicable)
        } else {
            Token::Value(Value::Str(t))
        };
        Ok(Some(tok))
    }
}

/// A value stored as a range of the text (8 bytes instead of a 24-byte [`Value`]: a 50k-atom
/// `_atom_site` holds 1.4M of them); `len` [`CELL_UNKNOWN`] / [`CELL_INAPPLICABLE`] for `?` / `.`.
#[derive(Clone, Copy, Debug)]
struct Cell {
    start: u32,
    len: u32,
}

const CELL_UNKNOWN: u32 = u32::MAX;
const CELL_INAPPLICABLE: u32 = u32::MAX - 1;

/// One category of a data block: its item names and its values row by row.
#[derive(Debug)]
pub struct Category<'a> {
    /// Without the leading `_` (`atom_site`).
    pub name: &'a [u8],
    /// Item names after the `.` (`Cartn_x`); empty for a tag without a dot.
    pub items: Vec<&'a [u8]>,
    /// `rows * items.len()` values, row-major.
    cells: Vec<Cell>,
    text: &'a [u8],
}

impl<'a> Category<'a> {
    pub fn rows(&self) -> usize {
        if self.items.is_empty() {
            0
        } else {
            self.cells.len() / self.items.len()
        }
    }

    /// Column of an item (case-insensitive).
    pub fn column(&self, item: &str) -> Option<usize> {
        self.items.iter().position(|i| i.eq_ignore_ascii_case(item.as_bytes()))
    }

    /// The value at a row and column (`Unknown` outside the table).
    pub fn get(&self, row: usize, col: Option<usize>) -> Value<'a> {
        match col {
            Some(c) if c < self.items.len() => match self.cells.get(row * self.items.len() + c) {
                None => Value::Unknown,
                Some(&Cell { len: CELL_UNKNOWN, .. }) => Value::Unknown,
                Some(&Cell { len: CELL_INAPPLICABLE, .. }) => Value::Inapplicable,
                Some(&Cell { start, len }) => self.text.get(start as usize..start as usize + len as usize).map_or(Value::Unknown, Value::Str),
            },
            _ => Value::Unknown,
        }
    }

    /// The string at a row and column, `None` when missing.
    pub fn str(&self, row: usize, col: Option<usize>) -> Option<&'a [u8]> {
        self.get(row, col).str()
    }
}

/// A data block: its name and categories in file order.
#[derive(Debug)]
pub struct Block<'a> {
    pub name: &'a [u8],
    pub categories: Vec<Category<'a>>,
}

impl<'a> Block<'a> {
    /// A category by name without the `_` (case-insensitive).
    pub fn category(&self, name: &str) -> Option<&Category<'a>> {
        self.categories.iter().find(|c| c.name.eq_ignore_ascii_case(name.as_bytes()))
    }
}

/// `_cat.item` → (`cat`, `item`).
fn split_tag(tag: &[u8]) -> (&[u8], &[u8]) {
    let t = tag.strip_prefix(b"_").unwrap_or(tag);
    match t.iter().position(|&c| c == b'.') {
        Some(p) => (&t[..p], &t[p + 1..]),
        None => (t, &t[t.len()..]),
    }
}

/// Reads the first data block of a CIF text (values before any `data_` line are an error; save
/// frames are skipped).
pub fn parse_first_block(text: &[u8]) -> Result<Block<'_>, LoadErrorKind> {
    if text.len() >= CELL_INAPPLICABLE as usize {
        return Err(LoadErrorKind::TooLarge(format!("{} bytes of CIF text; at most 4 GiB can be read", text.len())));
    }
    // Values are slices of `text`: store their offsets.
    let base = text.as_ptr() as usize;
    let cell = |v: Value| match v {
        Value::Unknown => Cell { start: 0, len: CELL_UNKNOWN },
        Value::Inapplicable => Cell { start: 0, len: CELL_INAPPLICABLE },
        Value::Str(s) => Cell { start: (s.as_ptr() as usize - base) as u32, len: s.len() as u32 },
    };
    let mut tk = CifTokens::new(text);
    let mut block: Option<Block> = None;
    let mut pending: Option<Token> = None;
    let mut in_save = false;
    loop {
        let tok = match pending.take() {
            Some(t) => t,
            None => match tk.next_token()? {
                Some(t) => t,
                None => break,
            },
        };
        match tok {
            Token::Data(name) => {
                if block.is_some() {
                    break; // only the first block
                }
                block = Some(Block { name, categories: Vec::new() });
            }
            Token::Save(name) => in_save = !name.is_empty(),
            _ if in_save => {}
            Token::Loop => {
                let b = block.as_mut().ok_or_else(|| no_block(tk.line()))?;
                let line = tk.line();
                let mut items = Vec::new();
                let mut cat_name: Option<&[u8]> = None;
                let mut values = Vec::new();
                loop {
                    match tk.next_token()? {
                        Some(Token::Tag(t)) if values.is_empty() => {
                            let (c, i) = split_tag(t);
                            cat_name.get_or_insert(c);
                            items.push(i);
                        }
                        Some(Token::Value(v)) => {
                            if items.is_empty() {
                                return Err(LoadErrorKind::BadData(format!("line {line}: loop_ without tags")));
                            }
                            values.push(cell(v));
                        }
                        other => {
                            pending = other;
                            break;
                        }
                    }
                }
                let Some(name) = cat_name else {
                    return Err(LoadErrorKind::BadData(format!("line {line}: loop_ without tags")));
                };
                if values.len() % items.len() != 0 {
                    return Err(LoadErrorKind::Truncated(format!(
                        "the loop of _{} (line {line}) has {} values, not a whole number of rows of {} columns",
                        String::from_utf8_lossy(name),
                        values.len(),
                        items.len()
                    )));
                }
                b.categories.push(Category { name, items, cells: values, text });
            }
            Token::Tag(t) => {
                let b = block.as_mut().ok_or_else(|| no_block(tk.line()))?;
                let v = match tk.next_token()? {
                    Some(Token::Value(v)) => v,
                    _ => {
                        return Err(LoadErrorKind::BadData(format!("line {}: tag {} has no value", tk.line(), String::from_utf8_lossy(t))));
                    }
                };
                let (c, i) = split_tag(t);
                // Key-value items of one category join into a one-row category.
                match b.categories.iter_mut().rev().find(|k| k.name.eq_ignore_ascii_case(c)) {
                    Some(k) if k.rows() == 1 && k.column_bytes(i).is_none() => {
                        k.items.push(i);
                        k.cells.push(cell(v));
                    }
                    _ => b.categories.push(Category { name: c, items: vec![i], cells: vec![cell(v)], text }),
                }
            }
            Token::Value(_) => {
                return Err(LoadErrorKind::BadData(format!("line {}: a value without a tag", tk.line())));
            }
        }
    }
    block.ok_or_else(|| LoadErrorKind::BadHeader("no data_ block: not a CIF file".into()))
}

impl Category<'_> {
    fn column_bytes(&self, item: &[u8]) -> Option<usize> {
        self.items.iter().position(|i| i.eq_ignore_ascii_case(item))
    }
}

fn no_block(line: usize) -> LoadErrorKind {
    LoadErrorKind::BadData(format!("line {line}: data before the first data_ block"))
}

/// A CIF number: decimal with an optional standard uncertainty in parentheses (`1.234(5)`).
fn num(v: Option<&[u8]>) -> Option<f32> {
    let b = v?;
    let b = match b.iter().position(|&c| c == b'(') {
        Some(p) => &b[..p],
        None => b,
    };
    super::parse_f32(b)
}

/// Label asym id, label seq id, auth seq id, insertion code and label atom name of an atom.
type SiteKey<'a> = [Option<&'a [u8]>; 5];

/// Atom rows kept from `_atom_site`, with what struct_conn and assemblies need.
struct SiteRows<'a> {
    atoms: Vec<Atom>,
    alt: Vec<u8>,
    keys: Vec<SiteKey<'a>>,
}

fn letters_element(b: &[u8]) -> Option<Element> {
    let n = b.iter().take_while(|c| c.is_ascii_alphabetic()).count();
    Element::from_symbol_bytes(&b[..n])
}

/// Element from an atom name when `type_symbol` is missing: the leading letters (digits
/// skipped), two letters only where the whole name is a two-letter symbol.
fn element_from_name(name: &[u8]) -> Element {
    let t: &[u8] = {
        let k = name.iter().take_while(|c| c.is_ascii_digit()).count();
        &name[k..]
    };
    if t.len() == 2 {
        if let Some(e) = Element::from_symbol_bytes(t) {
            return e;
        }
    }
    t.first().and_then(|&c| Element::from_symbol_bytes(&[c])).unwrap_or(Element::UNKNOWN)
}

fn read_atom_site<'a>(site: &Category<'a>, opts: &MoleculeOptions) -> Result<(SiteRows<'a>, Vec<i64>), LoadErrorKind> {
    let c = |n: &str| site.column(n);
    let (cx, cy, cz) = (c("Cartn_x"), c("Cartn_y"), c("Cartn_z"));
    if cx.is_none() || cy.is_none() || cz.is_none() {
        return Err(LoadErrorKind::BadData("_atom_site has no Cartn_x/Cartn_y/Cartn_z columns".into()));
    }
    let group = c("group_PDB");
    let id = c("id");
    let type_symbol = c("type_symbol");
    let label_atom = c("label_atom_id");
    let auth_atom = c("auth_atom_id");
    let label_comp = c("label_comp_id");
    let auth_comp = c("auth_comp_id");
    let label_asym = c("label_asym_id");
    let auth_asym = c("auth_asym_id");
    let label_seq = c("label_seq_id");
    let auth_seq = c("auth_seq_id");
    let ins = c("pdbx_PDB_ins_code");
    let alt_id = c("label_alt_id");
    let occ = c("occupancy");
    let b_iso = c("B_iso_or_equiv");
    let model_col = c("pdbx_PDB_model_num");

    let rows = site.rows();
    let mut models: Vec<i64> = Vec::new();
    let mut last_model: Option<i64> = None;
    let mut target: Option<i64> = opts.model.map(i64::from);
    let mut out = SiteRows { atoms: Vec::with_capacity(rows), alt: Vec::with_capacity(rows), keys: Vec::with_capacity(rows) };
    for r in 0..rows {
        let model = match model_col {
            Some(_) => parse_int(site.str(r, model_col).unwrap_or(b"1")).unwrap_or(1),
            None => 1,
        };
        if last_model != Some(model) {
            last_model = Some(model);
            if !models.contains(&model) {
                models.push(model);
            }
        }
        match target {
            None => target = Some(model),
            Some(t) if t != model => continue,
            _ => {}
        }
        let coord = |col: Option<usize>, axis: &str| {
            num(site.str(r, col)).ok_or_else(|| {
                let shown = site.str(r, col).map(|b| String::from_utf8_lossy(b).into_owned()).unwrap_or_else(|| "?".into());
                LoadErrorKind::BadData(format!("_atom_site row {}: Cartn_{axis} {shown:?} is not a number", r + 1))
            })
        };
        let position = Vec3::new(coord(cx, "x")?, coord(cy, "y")?, coord(cz, "z")?);
        let name_b = site.str(r, auth_atom).or_else(|| site.str(r, label_atom)).unwrap_or(b"");
        let element = site.str(r, type_symbol).and_then(letters_element).unwrap_or_else(|| element_from_name(name_b));
        let seq =
            site.str(r, auth_seq).and_then(parse_int).or_else(|| site.str(r, label_seq).and_then(parse_int)).and_then(|v| i32::try_from(v).ok()).unwrap_or(0);
        let icode = site.str(r, ins).and_then(|b| b.first().copied()).filter(u8::is_ascii_graphic).map_or(' ', char::from);
        let serial = site.str(r, id).and_then(parse_int).unwrap_or(r as i64 + 1);
        out.atoms.push(Atom {
            position,
            element,
            name: owned(name_b),
            residue_name: owned(site.str(r, auth_comp).or_else(|| site.str(r, label_comp)).unwrap_or(b"")),
            residue_seq: seq,
            insertion_code: icode,
            chain: owned(site.str(r, auth_asym).or_else(|| site.str(r, label_asym)).unwrap_or(b"")),
            b_factor: num(site.str(r, b_iso)).unwrap_or(0.0),
            occupancy: num(site.str(r, occ)).unwrap_or(1.0),
            hetero: site.str(r, group).is_some_and(|g| g.eq_ignore_ascii_case(b"HETATM")),
            serial,
        });
        out.alt.push(site.str(r, alt_id).and_then(|b| b.first().copied()).unwrap_or(0));
        out.keys.push([
            site.str(r, label_asym),
            site.str(r, label_seq),
            site.str(r, auth_seq),
            site.str(r, ins),
            site.str(r, label_atom).or_else(|| site.str(r, auth_atom)),
        ]);
    }
    Ok((out, models))
}

/// Key of an atom for `struct_conn` partners: label asym, residue number, insertion code, atom.
type ConnKey<'a> = (&'a [u8], &'a [u8], &'a [u8], &'a [u8]);

/// [`ConnKey`] from (label asym, label seq, auth seq, insertion code, label atom).
fn conn_key<'a>(k: SiteKey<'a>, use_auth: bool, use_ins: bool) -> ConnKey<'a> {
    let seq = if use_auth { k[2] } else { k[1] };
    let ins = if use_ins { k[3].unwrap_or(b"") } else { b"" };
    (k[0].unwrap_or(b""), seq.unwrap_or(b""), ins, k[4].unwrap_or(b""))
}

/// FNV-1a (Fowler, Noll, Vo), for the short byte-string keys of the `struct_conn` index: hashing
/// every atom's key with std's SipHash cost about 10 ms for 50k atoms.
#[derive(Clone, Copy, Default)]
struct Fnv;

struct FnvHasher(u64);

impl std::hash::BuildHasher for Fnv {
    type Hasher = FnvHasher;
    fn build_hasher(&self) -> FnvHasher {
        FnvHasher(0xcbf2_9ce4_8422_2325)
    }
}

impl std::hash::Hasher for FnvHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ b as u64).wrapping_mul(0x0100_0000_01b3);
        }
    }
}

/// `struct_conn` bonds between kept atoms (see the module comment for which are taken).
fn struct_conn_bonds<'a>(conn: &Category<'a>, keys: &[SiteKey<'a>]) -> Vec<[u32; 2]> {
    let ty = conn.column("conn_type_id");
    let cols = |p: char| {
        let n = |s: &str| conn.column(&s.replace('#', &p.to_string()));
        [n("ptnr#_label_asym_id"), n("ptnr#_label_seq_id"), n("ptnr#_auth_seq_id"), n("pdbx_ptnr#_PDB_ins_code"), n("ptnr#_label_atom_id"), n("ptnr#_symmetry")]
    };
    let (p1, p2) = (cols('1'), cols('2'));
    // Match on the author residue number where both tables have it.
    let use_auth = p1[2].is_some() && p2[2].is_some() && keys.iter().any(|k| k[2].is_some());
    let use_ins = p1[3].is_some() && p2[3].is_some();
    let mut index: HashMap<ConnKey<'a>, u32, Fnv> = HashMap::with_capacity_and_hasher(keys.len(), Fnv);
    for (i, k) in keys.iter().enumerate() {
        index.entry(conn_key(*k, use_auth, use_ins)).or_insert(i as u32);
    }
    let mut out = Vec::new();
    for r in 0..conn.rows() {
        let Some(t) = conn.str(r, ty) else { continue };
        let t = t.to_ascii_lowercase();
        if !(t.starts_with(b"covale") || t == b"disulf") {
            continue;
        }
        let (s1, s2) = (conn.str(r, p1[5]), conn.str(r, p2[5]));
        if s1.is_some() && s2.is_some() && s1 != s2 {
            continue;
        }
        let find = |p: &[Option<usize>; 6]| {
            let k = [conn.str(r, p[0]), conn.str(r, p[1]), conn.str(r, p[2]), conn.str(r, p[3]), conn.str(r, p[4])];
            index.get(&conn_key(k, use_auth, use_ins)).copied()
        };
        if let (Some(a), Some(b)) = (find(&p1), find(&p2)) {
            out.push([a, b]);
        }
    }
    out
}

/// Parses an operator expression (`1`, `1,2,5`, `(1-60)`, `(1-5)(6-10)`, `(X0)(1-10,21-25)`)
/// into its factors, each a list of operator ids.
pub fn parse_oper_expression(expr: &str) -> Result<Vec<Vec<String>>, String> {
    let e: String = expr.chars().filter(|c| !c.is_whitespace()).collect();
    if e.is_empty() {
        return Err("empty operator expression".into());
    }
    let groups: Vec<&str> = if e.contains('(') {
        let mut g = Vec::new();
        let mut rest = e.as_str();
        while !rest.is_empty() {
            let Some(inner) = rest.strip_prefix('(') else {
                return Err(format!("operator expression {expr:?}: expected '(' at {rest:?}"));
            };
            let Some(close) = inner.find(')') else {
                return Err(format!("operator expression {expr:?}: '(' without ')'"));
            };
            g.push(&inner[..close]);
            rest = &inner[close + 1..];
        }
        g
    } else {
        vec![e.as_str()]
    };
    let mut factors = Vec::with_capacity(groups.len());
    for g in groups {
        let mut ids = Vec::new();
        for item in g.split(',') {
            if item.is_empty() {
                return Err(format!("operator expression {expr:?}: empty item"));
            }
            match item.split_once('-') {
                Some((a, b)) => {
                    let (a, b) = match (a.parse::<i64>(), b.parse::<i64>()) {
                        (Ok(a), Ok(b)) if a <= b => (a, b),
                        _ => return Err(format!("operator expression {expr:?}: bad range {item:?}")),
                    };
                    if b - a >= MAX_ASSEMBLY_OPERATORS as i64 {
                        return Err(format!("operator expression {expr:?}: range {item:?} is too long"));
                    }
                    ids.extend((a..=b).map(|v| v.to_string()));
                }
                None => ids.push(item.to_string()),
            }
        }
        factors.push(ids);
    }
    Ok(factors)
}

/// Assemblies from `pdbx_struct_assembly_gen` and `pdbx_struct_oper_list`; `chain_of` maps label
/// asym ids to author chain ids.
fn assemblies(block: &Block, chain_of: &HashMap<&[u8], &[u8]>) -> Result<Vec<Assembly>, LoadErrorKind> {
    let (Some(gen), Some(ops)) = (block.category("pdbx_struct_assembly_gen"), block.category("pdbx_struct_oper_list")) else {
        return Ok(Vec::new());
    };
    let bad = |m: String| LoadErrorKind::BadData(m);
    let id_col = ops.column("id");
    let mut mcols = [[None; 4]; 3];
    for (i, row) in mcols.iter_mut().enumerate() {
        for (j, c) in row.iter_mut().enumerate() {
            *c = if j < 3 { ops.column(&format!("matrix[{}][{}]", i + 1, j + 1)) } else { ops.column(&format!("vector[{}]", i + 1)) };
        }
    }
    let mut matrices: HashMap<&[u8], Mat4> = HashMap::new();
    for r in 0..ops.rows() {
        let Some(id) = ops.str(r, id_col) else { continue };
        let mut m = [[0.0f32; 4]; 3];
        for i in 0..3 {
            for j in 0..4 {
                m[i][j] = num(ops.str(r, mcols[i][j])).ok_or_else(|| {
                    bad(format!(
                        "_pdbx_struct_oper_list {}: {} is missing or not a number",
                        String::from_utf8_lossy(id),
                        if j < 3 { format!("matrix[{}][{}]", i + 1, j + 1) } else { format!("vector[{}]", i + 1) }
                    ))
                })?;
            }
        }
        let col = |j: usize| Vec4::new(m[0][j], m[1][j], m[2][j], if j == 3 { 1.0 } else { 0.0 });
        matrices.insert(id, Mat4::from_cols(col(0), col(1), col(2), col(3)));
    }

    let (aid, expr, asyms) = (gen.column("assembly_id"), gen.column("oper_expression"), gen.column("asym_id_list"));
    let mut out: Vec<Assembly> = Vec::new();
    for r in 0..gen.rows() {
        let id = owned(gen.str(r, aid).unwrap_or(b"1"));
        let e = String::from_utf8_lossy(gen.str(r, expr).unwrap_or(b"")).into_owned();
        let factors = parse_oper_expression(&e).map_err(|m| bad(format!("_pdbx_struct_assembly_gen of assembly {id}: {m}")))?;
        let mut total: usize = 1;
        for f in &factors {
            total = total.saturating_mul(f.len());
        }
        if total > MAX_ASSEMBLY_OPERATORS {
            return Err(bad(format!("assembly {id}: {e:?} expands to {total} operators, more than {MAX_ASSEMBLY_OPERATORS}")));
        }
        let mut mats = vec![Mat4::IDENTITY];
        for f in &factors {
            let fm: Vec<Mat4> = f
                .iter()
                .map(|k| matrices.get(k.as_bytes()).copied().ok_or_else(|| bad(format!("assembly {id}: operator {k:?} is not in _pdbx_struct_oper_list"))))
                .collect::<Result<_, _>>()?;
            mats = mats.iter().flat_map(|&a| fm.iter().map(move |&b| a * b)).collect();
        }
        let mut chains: Vec<String> = Vec::new();
        for a in gen.str(r, asyms).unwrap_or(b"").split(|&c| c == b',').map(<[u8]>::trim_ascii).filter(|a| !a.is_empty()) {
            let ch = owned(chain_of.get(a).copied().unwrap_or(a));
            if !chains.contains(&ch) {
                chains.push(ch);
            }
        }
        let idx = match out.iter().position(|x| x.id == id) {
            Some(i) => i,
            None => {
                out.push(Assembly { id, ..Default::default() });
                out.len() - 1
            }
        };
        let asm = &mut out[idx];
        asm.operators.extend_from_slice(&mats);
        asm.parts.push(AssemblyPart { chains, operators: mats });
    }
    Ok(out)
}

/// Parses mmCIF text (the bytes of a `.cif` file, decompressed); `name` names the molecule.
pub fn parse_mmcif(text: &[u8], name: &str, opts: &MoleculeOptions) -> Result<Molecule, LoadErrorKind> {
    let block = parse_first_block(text)?;
    let site = block.category("atom_site").ok_or_else(|| LoadErrorKind::BadData("no atoms (no _atom_site category)".into()))?;
    let (rows, models) = read_atom_site(site, opts)?;
    if let Some(want) = opts.model {
        if !models.contains(&i64::from(want)) {
            return Err(LoadErrorKind::BadData(format!("model {want} is not in the file (it has models {models:?})")));
        }
    }
    if rows.atoms.is_empty() {
        return Err(LoadErrorKind::BadData("no atoms (_atom_site has no rows)".into()));
    }
    let keep = resolve_altlocs(&rows.atoms, &rows.alt, opts.altloc);
    let (atoms, keys): (Vec<Atom>, Vec<SiteKey>) = if keep.len() == rows.atoms.len() {
        (rows.atoms, rows.keys)
    } else {
        let mut slots: Vec<Option<Atom>> = rows.atoms.into_iter().map(Some).collect();
        let keys = keep.iter().map(|&i| rows.keys[i]).collect();
        (keep.iter().filter_map(|&i| slots[i].take()).collect(), keys)
    };

    let file_bonds = block.category("struct_conn").map(|c| struct_conn_bonds(c, &keys)).unwrap_or_default();
    let (bonds, bond_source) = bonds::bond_policy(&atoms, file_bonds, opts.distance_bonds);

    let mut chain_of: HashMap<&[u8], &[u8]> = HashMap::new();
    let (la, aa) = (site.column("label_asym_id"), site.column("auth_asym_id"));
    let mut last: Option<&[u8]> = None;
    for r in 0..site.rows() {
        if let (Some(l), Some(a)) = (site.str(r, la), site.str(r, aa)) {
            if last != Some(l) {
                chain_of.entry(l).or_insert(a);
                last = Some(l);
            }
        }
    }
    let assemblies = assemblies(&block, &chain_of)?;
    let secondary = super::secondary::from_mmcif(&block)?;
    Ok(Molecule { name: name.to_string(), atoms, bonds, bond_source, assemblies, model_count: models.len().max(1) as u32, source: None, secondary })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tokens(s: &str) -> Vec<Token<'_>> {
        let mut t = CifTokens::new(s.as_bytes());
        let mut out = Vec::new();
        while let Some(x) = t.next_token().unwrap() {
            out.push(x);
        }
        out
    }

    #[test]
    fn tokenizer_edge_cases() {
        let s = "data_X\n_a.b 'it''s' _a.c \"x\"y\" # comment\n;line 1\nline 2\n;\n_a.d ? _a.e . _a.f '?' _a.g O5'\r\n";
        let t = tokens(s);
        use super::Value::{Inapplicable, Str, Unknown};
        use Token::{Data, Tag, Value};
        assert_eq!(
            t,
            vec![
                Data(b"X"),
                Tag(b"_a.b"),
                Value(Str(b"it''s")),
                Tag(b"_a.c"),
                Value(Str(b"x\"y")),
                Value(Str(b"line 1\nline 2")),
                Tag(b"_a.d"),
                Value(Unknown),
                Tag(b"_a.e"),
                Value(Inapplicable),
                Tag(b"_a.f"),
                Value(Str(b"?")),
                Tag(b"_a.g"),
                Value(Str(b"O5'")),
            ]
        );
        // ';' inside a line is an ordinary character; a text field needs it at a line start.
        assert_eq!(tokens("data_x _a.b a;b")[2], Value(Str(b"a;b")));
        let mut t = CifTokens::new(b"_a.b 'open\n'");
        t.next_token().unwrap();
        assert!(t.next_token().is_err());
        let mut t = CifTokens::new(b"_a\n;never closed\n");
        t.next_token().unwrap();
        assert!(matches!(t.next_token(), Err(LoadErrorKind::Truncated(_))));
    }

    #[test]
    fn operator_expressions() {
        assert_eq!(parse_oper_expression("1").unwrap(), vec![vec!["1"]]);
        assert_eq!(parse_oper_expression("1,2,5").unwrap(), vec![vec!["1", "2", "5"]]);
        assert_eq!(parse_oper_expression("(1-3)").unwrap(), vec![vec!["1", "2", "3"]]);
        assert_eq!(parse_oper_expression("(1-2)(3,P)").unwrap(), vec![vec!["1", "2"], vec!["3", "P"]]);
        assert_eq!(parse_oper_expression("(X0)(1-2,5)").unwrap(), vec![vec!["X0"], vec!["1", "2", "5"]]);
        assert_eq!(parse_oper_expression(" ( 1 - 2 ) ").unwrap(), vec![vec!["1", "2"]]);
        for bad in ["", "(1-2", "1-", "3-1", "(1,,2)", "1(2)", "(1-99999999999)"] {
            assert!(parse_oper_expression(bad).is_err(), "{bad:?}");
        }
    }
}
