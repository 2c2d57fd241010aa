//! The CIF 1.1 syntax: a tokenizer ([`CifTokens`]) and the first data block as categories of
//! rows ([`parse_first_block`]); see the [`super`] module docs for the rules.

use crate::LoadErrorKind;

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
}
