//! A tolerant scanner for whitespace-separated numbers in text grid formats.
//!
//! Handles the usual float syntax (`1`, `1.`, `.5`, `1.e-6`, `3e0`, Fortran `1.0D-03`),
//! `nan`/`inf`, tabs, commas and line breaks anywhere, and fixed-width fields that touch, such
//! as `-5.19709E-018-1.23E-01` (a sign right after a digit starts a new number).
//!
//! Text grid files (DX, cube, NRRD text data) are streamed through a [`LineReader`] that holds
//! one line at a time and refuses a line longer than [`MAX_LINE_BYTES`] and any NUL byte, so a
//! file of one endless line or of binary zeros costs at most one capped line of memory, and
//! [`read_values`] allocates no more than the header's value count (checked against
//! `LoadOptions::max_bytes` by the caller) and what the data can still hold.

use std::io::BufRead;

use crate::LoadErrorKind;

/// Longest line the DX and cube readers accept: 1 MiB (their writers wrap data at 3 and 6
/// values a line; a header line is under 200 bytes).
pub(crate) const MAX_LINE_BYTES: usize = 1 << 20;

/// Longest line of NRRD text data: 64 MiB. Writers put any number of values on a line (teem
/// one row of the first axis, `numpy.savetxt` of a flat array all of them), so the cap is only
/// a bound on the memory of one line (about 6M values).
pub(crate) const MAX_NRRD_TEXT_LINE_BYTES: usize = 64 << 20;

/// Lines of a text stream, one at a time, at most `cap` bytes each.
pub(crate) struct LineReader<R: BufRead> {
    r: R,
    cap: usize,
    buf: Vec<u8>,
    /// 1-based number of the line last returned (0 before the first).
    pub line: usize,
    /// Bytes consumed so far (of the decompressed stream).
    pub consumed: u64,
    /// Whether any byte other than whitespace was seen.
    pub saw_text: bool,
}

impl<R: BufRead> LineReader<R> {
    pub fn new(r: R) -> Self {
        Self::with_cap(r, MAX_LINE_BYTES)
    }

    pub fn with_cap(r: R, cap: usize) -> Self {
        Self { r, cap, buf: Vec::new(), line: 0, consumed: 0, saw_text: false }
    }

    /// The next line's number and text without its `\n` (or `\r\n`); `None` at the end. A line longer than the
    /// cap is refused after reading at most the cap (plus one buffer) of it, a line with a NUL
    /// byte as soon as it is read.
    pub fn next_line(&mut self) -> Result<Option<(usize, &[u8])>, LoadErrorKind> {
        self.buf.clear();
        loop {
            let avail = match self.r.fill_buf() {
                Ok(a) => a,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(super::compress::map_read_error(e)),
            };
            if avail.is_empty() {
                if self.buf.is_empty() {
                    return Ok(None);
                }
                break;
            }
            let (take, done) = match avail.iter().position(|&c| c == b'\n') {
                Some(k) => (k + 1, true),
                None => (avail.len(), false),
            };
            // A NUL byte ends a text file's credibility at once (a file of zeros has no line ends).
            if avail[..take].contains(&0) {
                return Err(LoadErrorKind::BadData(format!("line {}: NUL bytes: binary data, not a text file", self.line + 1)));
            }
            if self.buf.len() + take > self.cap + 1 {
                return Err(LoadErrorKind::TooLarge(format!(
                    "line {} is longer than {} (the limit for a line of a text grid file): not a text grid, or a broken one",
                    self.line + 1,
                    super::human_bytes(self.cap as u64)
                )));
            }
            self.buf.extend_from_slice(&avail[..take]);
            self.r.consume(take);
            self.consumed += take as u64;
            if done {
                break;
            }
        }
        self.line += 1;
        if self.buf.last() == Some(&b'\n') {
            self.buf.pop();
        }
        if self.buf.last() == Some(&b'\r') {
            self.buf.pop();
        }
        if !self.saw_text && self.buf.iter().any(|c| !c.is_ascii_whitespace()) {
            self.saw_text = true;
        }
        Ok(Some((self.line, &self.buf)))
    }
}

/// How [`read_values`] ended.
pub(crate) struct Values {
    pub values: Vec<f32>,
    /// Line of another number after the last value, when there is one (more values than the
    /// header declares).
    pub extra_at: Option<usize>,
}

/// Reads exactly `n` numbers from the lines that follow, then looks whether another number
/// follows. `room` bounds what the rest of the input can hold (its size in bytes when known),
/// so a header that promises more values than the file holds costs no memory for them.
/// `what` names the data section in messages. `progress` hears of the values parsed as voxel
/// bytes (4 a value) about every 256 Ki values.
pub(crate) fn read_values<R: BufRead>(
    lines: &mut LineReader<R>,
    n: usize,
    what: &str,
    room: Option<u64>,
    progress: &super::Progress,
) -> Result<Values, LoadErrorKind> {
    let mut reported = 0usize;
    // Every number takes at least two bytes (a digit and a separator or sign).
    let first = room.map(|r| (r / 2 + 1).min(n as u64) as usize).unwrap_or(n.min(1 << 20));
    let mut out: Vec<f32> = Vec::new();
    out.try_reserve_exact(first).map_err(|_| LoadErrorKind::TooLarge(format!("cannot allocate {n} values")))?;
    loop {
        let Some((ln, line)) = lines.next_line()? else {
            return Err(LoadErrorKind::Truncated(format!("{what}: expected {n} values, the file ends after {}", out.len())));
        };
        let mut sc = Scanner::new(line, 0);
        while out.len() < n {
            match sc.next_number() {
                Some(Ok(v)) => {
                    if out.len() == out.capacity() {
                        // Grow by doubling, but never past `n`.
                        let more = out.len().max(1 << 16).min(n - out.len());
                        out.try_reserve_exact(more).map_err(|_| LoadErrorKind::TooLarge(format!("cannot allocate {n} values")))?;
                    }
                    out.push(v)
                }
                None => break,
                Some(Err(())) => {
                    return Err(LoadErrorKind::BadData(format!(
                        "{what}: expected {n} values, found {} and then {:?} at line {}",
                        out.len(),
                        sc.token_here(),
                        ln
                    )))
                }
            }
        }
        if out.len() >= reported + (1 << 18) || out.len() == n {
            reported = out.len();
            progress.report(4 * reported as u64, 4 * n as u64);
        }
        if out.len() == n {
            // Another number on the same line, or first on the next line that is not blank?
            if sc.number_follows() {
                return Ok(Values { values: out, extra_at: Some(ln) });
            }
            sc.skip_space();
            if sc.pos < line.len() {
                return Ok(Values { values: out, extra_at: None });
            }
            while let Some((ln, next)) = lines.next_line()? {
                let mut sc = Scanner::new(next, 0);
                sc.skip_space();
                if sc.pos < next.len() {
                    let extra = sc.number_follows().then_some(ln);
                    return Ok(Values { values: out, extra_at: extra });
                }
            }
            return Ok(Values { values: out, extra_at: None });
        }
    }
}

pub(crate) struct Scanner<'a> {
    text: &'a [u8],
    pub pos: usize,
}

impl<'a> Scanner<'a> {
    pub fn new(text: &'a [u8], pos: usize) -> Self {
        Self { text, pos }
    }

    pub fn skip_space(&mut self) {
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
        while let Some(Ok(x)) = sc.next_number() {
            v.push(x);
        }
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
