//! Input quoted in messages: one line, at most a few hundred characters, whatever the input
//! (a 1 MB garbage selection must not make a 2 MB error).

/// Most characters of an input quoted in one message.
pub const MAX_QUOTED_CHARS: usize = 80;

/// `text` cut to at most `max` characters on a character boundary, with `…(N more characters)`
/// appended when cut; line breaks and other control characters become spaces, so the result is
/// always one line.
pub fn truncated(text: &str, max: usize) -> String {
    let mut out = String::with_capacity(text.len().min(max + 32));
    let mut chars = text.chars();
    for (count, c) in chars.by_ref().enumerate() {
        if count == max {
            let rest = 1 + chars.count();
            out.push_str(&format!("…({rest} more characters)"));
            return out;
        }
        out.push(if c.is_control() { ' ' } else { c });
    }
    out
}

/// `text` in double quotes (Rust debug escaping), cut as [`truncated`] does before quoting.
pub fn quoted(text: &str, max: usize) -> String {
    let n = text.chars().count();
    if n <= max {
        format!("{text:?}")
    } else {
        let head: String = text.chars().take(max).collect();
        format!("{head:?}…({} more characters)", n - max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_inputs_are_cut() {
        assert_eq!(truncated("abc", 5), "abc");
        assert_eq!(truncated("a\nb", 5), "a b");
        assert_eq!(truncated("abcdef", 3), "abc…(3 more characters)");
        assert_eq!(quoted("ab", 5), "\"ab\"");
        assert_eq!(quoted("äöüß", 2), "\"äö\"…(2 more characters)");
        let big = "x".repeat(1 << 20);
        assert!(quoted(&big, MAX_QUOTED_CHARS).len() < 120);
    }
}
