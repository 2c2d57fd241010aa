//! Byte sizes as people write and read them: `"1.5 MiB"` out ([`human_bytes`]) and `2GiB`,
//! `512M`, `64K`, `4096` in ([`parse_bytes`]), one rule for the CLI's flags, the viewer's flags
//! and Python's keyword arguments.

/// "1.5 MiB" style sizes.
pub fn human_bytes(b: u64) -> String {
    const U: [&str; 5] = ["bytes", "KiB", "MiB", "GiB", "TiB"];
    let mut v = b as f64;
    let mut i = 0;
    while v >= 1024.0 && i + 1 < U.len() {
        v /= 1024.0;
        i += 1;
    }
    if i == 0 {
        format!("{b} bytes")
    } else {
        format!("{v:.1} {}", U[i])
    }
}

/// Parses a byte size: a number (`4096`, `1.5`) and an optional unit, K, M, G or T (powers of
/// 1024), each with an optional `B` or `iB` (`2GiB`, `512 MB`, `64k`, `6G`); `B` or nothing is
/// bytes. At least one byte; the error quotes the text.
pub fn parse_bytes(s: &str) -> Result<u64, String> {
    let t = s.trim();
    let split = t.find(|c: char| !(c.is_ascii_digit() || c == '.')).unwrap_or(t.len());
    let (num, unit) = t.split_at(split);
    let n: f64 = num.parse().map_err(|_| format!("{s:?} is not a size (e.g. 512MiB, 2GiB, 6G, or a number of bytes)"))?;
    let u = unit.trim().to_ascii_lowercase();
    let u = u.strip_suffix("ib").or_else(|| u.strip_suffix('b')).unwrap_or(&u);
    let k = match u {
        "" => 1u64,
        "k" => 1 << 10,
        "m" => 1 << 20,
        "g" => 1 << 30,
        "t" => 1 << 40,
        _ => return Err(format!("{s:?}: unknown unit {:?} (B, KiB, MiB, GiB, TiB)", unit.trim())),
    };
    let b = n * k as f64;
    if !b.is_finite() || b < 1.0 || b > u64::MAX as f64 {
        return Err(format!("{s:?}: a size must be at least 1 byte"));
    }
    Ok(b as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_in_binary_units_and_bad_ones_name_themselves() {
        assert_eq!(parse_bytes("2GiB"), Ok(2 << 30));
        assert_eq!(parse_bytes("512 MiB"), Ok(512 << 20));
        assert_eq!(parse_bytes("512M"), Ok(512 << 20));
        assert_eq!(parse_bytes("64kb"), Ok(64 << 10));
        assert_eq!(parse_bytes("1.5G"), Ok(3 << 29));
        assert_eq!(parse_bytes("6T"), Ok(6 << 40));
        assert_eq!(parse_bytes("4096"), Ok(4096));
        assert_eq!(parse_bytes(" 10 B "), Ok(10));
        assert!(parse_bytes("lots").unwrap_err().contains("\"lots\""));
        assert!(parse_bytes("3 parsecs").unwrap_err().contains("unknown unit"));
        assert!(parse_bytes("0").is_err());
        assert!(parse_bytes("0.5").is_err());
        assert!(parse_bytes("-5").is_err());
        assert!(parse_bytes("99999999999T").is_err());
    }

    #[test]
    fn human_sizes() {
        assert_eq!(human_bytes(512), "512 bytes");
        assert_eq!(human_bytes(3 << 29), "1.5 GiB");
    }
}
