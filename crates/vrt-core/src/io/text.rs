//! A tolerant scanner for whitespace-separated numbers in text grid formats.
//!
//! Handles the usual float syntax (`1`, `1.`, `.5`, `1.e-6`, `3e0`, Fortran `1.0D-03`),
//! `nan`/`inf`, tabs, commas and line breaks anywhere, and fixed-width fields that touch, such
//! as `-5.19709E-018-1.23E-01` (a sign right after a digit starts a new number).

use crate::LoadErrorKind;

pub(crate) struct Scanner<'a> {
    text: &'a [u8],
    pub pos: usize,
}

/// Why scanning stopped early.
pub(crate) enum Stop {
    /// End of text after this many numbers.
    Eof,
    /// A token that is not a number starts at `pos`.
    NotANumber,
}

impl<'a> Scanner<'a> {
    pub fn new(text: &'a [u8], pos: usize) -> Self {
        Self { text, pos }
    }

    /// 1-based line number of a byte position.
    pub fn line_of(&self, pos: usize) -> usize {
        self.text[..pos.min(self.text.len())].iter().filter(|&&c| c == b'\n').count() + 1
    }

    fn skip_space(&mut self) {
        while self.pos < self.text.len() && matches!(self.text[self.pos], b' ' | b'\t' | b'\r' | b'\n' | b',' | 0x0b | 0x0c) {
            self.pos += 1;
        }
    }

    /// The text of the token at the current position (for messages), at most 24 bytes.
    pub fn token_here(&self) -> String {
        let end = self.text[self.pos..].iter().position(|c| c.is_ascii_whitespace()).map(|k| self.pos + k).unwrap_or(self.text.len()).min(self.pos + 24);
        String::from_utf8_lossy(&self.text[self.pos..end]).into_owned()
    }

    /// Whether the next token starts like a number.
    pub fn number_follows(&mut self) -> bool {
        let save = self.pos;
        let r = matches!(self.next_number(), Some(Ok(_)));
        self.pos = save;
        r
    }

    /// The next number, `None` at the end of the text, `Err(())` when the next token is not a
    /// number (the position is then left at its start).
    pub fn next_number(&mut self) -> Option<Result<f32, ()>> {
        self.skip_space();
        let t = self.text;
        if self.pos >= t.len() {
            return None;
        }
        let start = self.pos;
        let mut p = start;
        if t[p] == b'+' || t[p] == b'-' {
            p += 1;
        }
        if p < t.len() && t[p].is_ascii_alphabetic() {
            let a = p;
            while p < t.len() && t[p].is_ascii_alphabetic() {
                p += 1;
            }
            let word = std::str::from_utf8(&t[a..p]).unwrap_or("").to_ascii_lowercase();
            let neg = t[start] == b'-';
            let v = match word.as_str() {
                "nan" => f32::NAN,
                "inf" | "infinity" => {
                    if neg {
                        f32::NEG_INFINITY
                    } else {
                        f32::INFINITY
                    }
                }
                _ => return Some(Err(())),
            };
            self.pos = p;
            return Some(Ok(v));
        }
        let mut digits = 0;
        while p < t.len() && t[p].is_ascii_digit() {
            p += 1;
            digits += 1;
        }
        if p < t.len() && t[p] == b'.' {
            p += 1;
            while p < t.len() && t[p].is_ascii_digit() {
                p += 1;
                digits += 1;
            }
        }
        if digits == 0 {
            return Some(Err(()));
        }
        let mut fortran = false;
        if p < t.len() && matches!(t[p], b'e' | b'E' | b'd' | b'D') {
            let mut q = p + 1;
            if q < t.len() && (t[q] == b'+' || t[q] == b'-') {
                q += 1;
            }
            if q < t.len() && t[q].is_ascii_digit() {
                fortran = matches!(t[p], b'd' | b'D');
                while q < t.len() && t[q].is_ascii_digit() {
                    q += 1;
                }
                p = q;
            }
        }
        // A number must end at whitespace, a separator, a sign (touching fields) or the end.
        if p < t.len() && !matches!(t[p], b' ' | b'\t' | b'\r' | b'\n' | b',' | b'+' | b'-' | 0x0b | 0x0c) {
            return Some(Err(()));
        }
        let s = std::str::from_utf8(&t[start..p]).unwrap_or("");
        let v = if fortran { s.replace(['d', 'D'], "e").parse::<f32>() } else { s.parse::<f32>() };
        match v {
            Ok(v) => {
                self.pos = p;
                Some(Ok(v))
            }
            Err(_) => Some(Err(())),
        }
    }

    /// Appends up to `n` numbers to `out`; stops early at the end or at a non-number.
    pub fn numbers(&mut self, n: usize, out: &mut Vec<f32>) -> Result<(), Stop> {
        let target = out.len() + n;
        while out.len() < target {
            match self.next_number() {
                Some(Ok(v)) => out.push(v),
                None => return Err(Stop::Eof),
                Some(Err(())) => return Err(Stop::NotANumber),
            }
        }
        Ok(())
    }

    /// Reads exactly `n` values of a data section called `what`, with errors that say how many
    /// were found and where the data stopped.
    pub fn data(&mut self, n: usize, what: &str) -> Result<Vec<f32>, LoadErrorKind> {
        // Every number takes at least two bytes (a digit and a separator or sign), so a header
        // that promises more values than the text can hold is not believed with memory.
        let room = (self.text.len() - self.pos.min(self.text.len())) / 2 + 1;
        let mut out = Vec::new();
        out.try_reserve_exact(n.min(room)).map_err(|_| LoadErrorKind::TooLarge(format!("cannot allocate {n} values")))?;
        match self.numbers(n, &mut out) {
            Ok(()) => Ok(out),
            Err(Stop::Eof) => Err(LoadErrorKind::Truncated(format!("{what}: expected {n} values, the file ends after {}", out.len()))),
            Err(Stop::NotANumber) => Err(LoadErrorKind::BadData(format!(
                "{what}: expected {n} values, found {} and then {:?} at line {}",
                out.len(),
                self.token_here(),
                self.line_of(self.pos)
            ))),
        }
    }
}

/// Parses a float with the scanner's syntax (one whole token).
pub(crate) fn parse_f64(s: &str) -> Option<f64> {
    let s = s.trim();
    s.parse::<f64>().ok().or_else(|| s.replace(['d', 'D'], "e").parse::<f64>().ok())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scan(s: &str) -> Vec<f32> {
        let mut sc = Scanner::new(s.as_bytes(), 0);
        let mut v = Vec::new();
        let _ = sc.numbers(usize::MAX / 2, &mut v);
        v
    }

    #[test]
    fn syntax() {
        assert_eq!(scan("1 1. .5 1.e-6 3e0 -1e1\t2,3\n4"), vec![1.0, 1.0, 0.5, 1e-6, 3.0, -10.0, 2.0, 3.0, 4.0]);
        assert_eq!(scan("-5.19709E-018-1.23E-01 1.0D-03+2"), vec![-5.19709e-18, -0.123, 1e-3, 2.0]);
        let v = scan("nan -inf Infinity");
        assert!(v[0].is_nan() && v[1] == f32::NEG_INFINITY && v[2] == f32::INFINITY);
        assert_eq!(scan("1 2 attribute 3"), vec![1.0, 2.0]);
        assert_eq!(scan("1 2x 3"), vec![1.0]);
        assert_eq!(scan("1 - 3"), vec![1.0]);
    }
}
