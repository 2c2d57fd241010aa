//! Gaussian cube files (`.cube`, `.cub`).
//!
//! Layout: two comment lines; `natoms ox oy oz [nval]`; three lines `n_i vx vy vz`; |natoms|
//! atom lines `Z charge x y z`; when natoms < 0 an orbital line `m mo_1 .. mo_m` follows; then
//! the values, z fastest (reordered to x fastest), `m` (or `nval`) values per voxel of which
//! the first is kept. Numbers may touch (`-5.19709E-018-1.23E-01`) and lines may break
//! anywhere.
//!
//! Units: a positive count means bohr and a negative one Å (the cube convention); bohr lengths
//! are converted to Å (x 0.529177210903). [`LoadOptions::cube_units`] overrides the sign.
//!
//! No unit guessing. Some writers put atom lines in Å although the counts say bohr (the
//! `3ek3-2fofc.cub` of NGL's test data: its atoms equal those of `3ek3.cif`). That tells us
//! nothing about the grid: in that file the *grid* is in bohr. Read as bohr, the 2Fo-Fc
//! density at the atoms of `3ek3.cif` is 1.4 sigma, with a sharp peak at exactly the bohr
//! factor, against 0.02 sigma when read as Å, and NGL itself always scales cube grids by the
//! bohr factor. So the counts are trusted. When the atom lines look like Å (the median
//! nearest-neighbour distance of the heavy atoms, with at least three atoms, lies in
//! [0.85, 1.65] file units: bond lengths in Å, while real bonds in bohr are >= 1.73) and the
//! counts say bohr, the format string says so, as a hint for files that really are all in Å.

use std::io::BufRead;
use std::path::Path;

use glam::{Mat3, Vec3};

use super::text::{parse_f64, read_values, LineReader, Values};
use super::{checked_voxel_count, compress, finish, permute, LoadOptions, Units};
use crate::{LoadError, LoadErrorKind, Volume, VolumeFileFormat, VoxelData};

/// Bohr radius in Å (CODATA 2018).
pub const BOHR_IN_ANGSTROM: f64 = 0.529177210903;

/// Loads a Gaussian cube file, streaming it line by line (gzip decompressed on the fly):
/// memory is one capped line plus the voxels, which the header's counts must fit into
/// `LoadOptions::max_bytes` before they are read.
pub fn load_cube(path: &Path, opts: &LoadOptions) -> Result<Volume, LoadError> {
    let inp = compress::open(path).map_err(|k| LoadError::new(path, k))?;
    let room = (!inp.compressed).then_some(inp.file_len);
    parse(path, LineReader::new(inp.reader), inp.compressed, room, opts).map_err(|k| LoadError::new(path, k))
}

/// Parses cube text already in memory (`path` names the volume and its errors).
pub fn parse_cube(path: &Path, bytes: &[u8], opts: &LoadOptions) -> Result<Volume, LoadError> {
    parse(path, LineReader::new(bytes), false, Some(bytes.len() as u64), opts).map_err(|k| LoadError::new(path, k))
}

/// Median nearest-neighbour distance (file units) from heavy atoms to any other atom, or
/// `None` when the check does not apply (fewer than 3 atoms or no heavy atom).
pub fn heavy_atom_nn_median(atoms: &[(i32, Vec3)]) -> Option<f64> {
    if atoms.len() < 3 {
        return None;
    }
    let heavy: Vec<Vec3> = atoms.iter().filter(|a| a.0 > 1).map(|a| a.1).collect();
    if heavy.is_empty() {
        return None;
    }
    // At most 500 query atoms, evenly spread, against all atoms: O(500 n).
    let step = heavy.len().div_ceil(500);
    let mut nn: Vec<f64> = heavy
        .iter()
        .step_by(step)
        .filter_map(|&p| {
            atoms
                .iter()
                .map(|a| a.1.distance(p) as f64)
                .filter(|&d| d > 1e-3) // itself (and exact duplicates)
                .min_by(f64::total_cmp)
        })
        .collect();
    if nn.is_empty() {
        return None;
    }
    nn.sort_by(f64::total_cmp);
    Some(nn[nn.len() / 2])
}

/// `room`: size of the input in bytes when known (bounds the first allocation of the values).
fn parse<R: BufRead>(path: &Path, mut lines: LineReader<R>, gz: bool, room: Option<u64>, opts: &LoadOptions) -> Result<Volume, LoadErrorKind> {
    let mut next_line = |what: &str| -> Result<(usize, String), LoadErrorKind> {
        let got = lines.next_line()?.map(|(ln, l)| (ln, String::from_utf8_lossy(l).into_owned()));
        match got {
            Some(l) => Ok(l),
            None if !lines.saw_text => Err(LoadErrorKind::BadHeader("the file is empty".into())),
            None => Err(LoadErrorKind::Truncated(format!("the file ends before the {what} line"))),
        }
    };
    let title = next_line("first comment")?.1;
    next_line("second comment")?;
    let nums = |line_no: usize, l: &str, min: usize, what: &str| -> Result<Vec<f64>, LoadErrorKind> {
        let v: Option<Vec<f64>> = l.split_whitespace().map(parse_f64).collect();
        match v {
            Some(v) if v.len() >= min => Ok(v),
            _ => Err(LoadErrorKind::BadHeader(format!("line {line_no}: expected {what}, found {:?}", l.trim().chars().take(60).collect::<String>()))),
        }
    };
    let int = |x: f64, line_no: usize, what: &str| -> Result<i64, LoadErrorKind> {
        if x.fract() == 0.0 && x.abs() < 1e15 {
            Ok(x as i64)
        } else {
            Err(LoadErrorKind::BadHeader(format!("line {line_no}: {what} {x} is not an integer")))
        }
    };
    let (ln, l) = next_line("atom count and origin")?;
    let v = nums(ln, &l, 4, "`natoms ox oy oz`")?;
    let natoms = int(v[0], ln, "atom count")?;
    let mut origin = Vec3::new(v[1] as f32, v[2] as f32, v[3] as f32);
    let nval_header = if v.len() >= 5 { int(v[4], ln, "values per voxel")? } else { 1 };
    let mut counts = [0i64; 3];
    let mut axes = [Vec3::ZERO; 3];
    for i in 0..3 {
        let (ln, l) = next_line("grid axis")?;
        let v = nums(ln, &l, 4, "`n vx vy vz`")?;
        counts[i] = int(v[0], ln, "grid count")?;
        axes[i] = Vec3::new(v[1] as f32, v[2] as f32, v[3] as f32);
    }
    if natoms.unsigned_abs() > 10_000_000 {
        return Err(LoadErrorKind::BadHeader(format!("atom count {natoms} is implausible")));
    }
    let mut atoms = Vec::with_capacity(natoms.unsigned_abs().min(100_000) as usize);
    for _ in 0..natoms.unsigned_abs() {
        let (ln, l) = next_line("atom")?;
        let v = nums(ln, &l, 5, "an atom line `Z charge x y z`")?;
        atoms.push((v[0] as i32, Vec3::new(v[2] as f32, v[3] as f32, v[4] as f32)));
    }
    let mut nval = nval_header.max(1);
    let mut mo_note = String::new();
    if natoms < 0 {
        // `m mo_1 ... mo_m`, possibly wrapped over several lines.
        let (ln, l) = next_line("orbital")?;
        let mut v = nums(ln, &l, 1, "the orbital line `m mo_1 ...`")?;
        let m = int(v[0], ln, "orbital count")?;
        if !(1..=100_000).contains(&m) {
            return Err(LoadErrorKind::BadHeader(format!("line {ln}: orbital count {m} must be at least 1")));
        }
        while (v.len() as i64) < m + 1 {
            let (ln, l) = next_line("orbital")?;
            v.extend(nums(ln, &l, 1, "orbital numbers")?);
        }
        nval = m;
        mo_note = if m == 1 { format!(", MO {}", v[1]) } else { format!(", {m} MOs (first, {}, kept)", v[1]) };
    } else if nval > 1 {
        mo_note = format!(", {nval} values per voxel (first kept)");
    }
    if counts.contains(&0) {
        return Err(LoadErrorKind::BadHeader(format!("grid counts {}x{}x{} contain 0", counts[0], counts[1], counts[2])));
    }
    let n_abs = counts.map(|c| c.unsigned_abs());
    let n = checked_voxel_count(n_abs, 4, opts.max_bytes)?;
    let total = (n as u64).checked_mul(nval as u64).filter(|&t| t.saturating_mul(4) <= opts.max_bytes).ok_or_else(|| {
        LoadErrorKind::TooLarge(format!("{n} voxels x {nval} values per voxel pass the memory limit of {}", super::human_bytes(opts.max_bytes)))
    })? as usize;

    // Units.
    let claims_bohr = counts.iter().all(|&c| c > 0);
    let mixed = !claims_bohr && counts.iter().any(|&c| c > 0);
    let nn = heavy_atom_nn_median(&atoms);
    let atoms_look_angstrom = matches!(nn, Some(d) if (0.85..=1.65).contains(&d));
    let (units, why) = match opts.cube_units {
        Some(Units::Bohr) => (Units::Bohr, "units bohr (forced)".to_string()),
        Some(Units::Angstrom) => (Units::Angstrom, "units Å (forced)".to_string()),
        None if claims_bohr && atoms_look_angstrom => (
            Units::Bohr,
            format!(
                "units bohr (converted to Å) as the counts say; note: the atom lines look like Å (median heavy-atom nearest-neighbour distance {:.2})",
                nn.unwrap_or(0.0)
            ),
        ),
        None if claims_bohr => (Units::Bohr, "units bohr (converted to Å)".to_string()),
        None if mixed => (Units::Angstrom, "units Å (mixed count signs; read as Å)".to_string()),
        None => (Units::Angstrom, "units Å (negative counts)".to_string()),
    };
    if units == Units::Bohr {
        let s = BOHR_IN_ANGSTROM as f32;
        origin *= s;
        for a in &mut axes {
            *a *= s;
        }
    }

    let room = room.map(|r| r.saturating_sub(lines.consumed));
    let Values { values, extra_at } = read_values(&mut lines, total, "cube data", room, &opts.progress)?;
    if let Some(line) = extra_at {
        return Err(LoadErrorKind::BadData(format!(
            "more values than the {}x{}x{} grid{} holds (line {})",
            n_abs[0],
            n_abs[1],
            n_abs[2],
            if nval > 1 { format!(" x {nval}") } else { String::new() },
            line
        )));
    }
    let values = if nval > 1 { values.chunks_exact(nval as usize).map(|c| c[0]).collect() } else { values };
    let dims = [n_abs[0] as u32, n_abs[1] as u32, n_abs[2] as u32];
    let values = permute(&values, [dims[2] as usize, dims[1] as usize, dims[0] as usize], [2, 1, 0]);
    let title = title.trim();
    let title = if title.is_empty() { String::new() } else { format!(", \"{}\"", title.chars().take(60).collect::<String>()) };
    let format = format!("Gaussian cube, {} atoms{mo_note}, {why}{}{title}", atoms.len(), if gz { ", gzip" } else { "" });
    finish(
        path,
        dims,
        VoxelData::F32(values),
        origin,
        Mat3::from_cols(axes[0], axes[1], axes[2]),
        format,
        VolumeFileFormat::Cube { forced_units: opts.cube_units },
    )
}
