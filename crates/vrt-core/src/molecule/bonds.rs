//! Bonds from distances, and the policy that joins them with the file's bond records.
//!
//! Two atoms are bonded when `MIN_BOND_DISTANCE < d < r_a + r_b + tolerance`, with `r` the
//! covalent radii of [`Element::covalent_radius`] (Cordero et al. 2008) and a tolerance of
//! [`DEFAULT_TOLERANCE`] = 0.45 Å, the value OpenBabel's `ConnectTheDots` and Jmol's default
//! bonding tolerance use. Hydrogens never bond to each other (two H closer than the cut-off are
//! a modelling artefact or H₂, never what a viewer wants to draw). Alternate locations must be
//! resolved before (the readers keep one location per atom), or the two copies would bond.
//!
//! The search is a uniform grid whose cell is the longest possible bond among the elements
//! present (`2 r_max + tolerance`, with `r_max` capped at 1.2 Å), so every bonded pair lies in the
//! same or in adjacent cells; the rare atoms with a larger radius (metals, iodine) each search
//! the cells within their own longest bond.
//! Atoms are counting-sorted by cell; each cell is paired with itself and its 13 "forward"
//! neighbours, so every pair of atoms is tested exactly once. Slabs of the grid run in parallel
//! (rayon) from 20,000 atoms on; see `benches/molecule_read.rs` for timings.
//!
//! The search is bounded whatever the coordinates: coincident or near-coincident atoms (a pile
//! of copies at one place, stacks of atoms 1.5 Å apart) would otherwise pair every atom with
//! every other. Each atom tests at most [`MAX_PAIR_TESTS_PER_ATOM`] candidates and keeps at most
//! [`MAX_BONDS_PER_ATOM`] bonds (no covalent structure comes near either: an atom of a protein
//! has about 30 candidates within reach and at most 4 bonds, a metal at most 12); the
//! [`BondNotes`] say when either bound cut the search, and the readers turn them into warnings.

use glam::Vec3;
use rayon::prelude::*;

use super::{Atom, BondSource, Element};

/// Added to the sum of the covalent radii (Å).
pub const DEFAULT_TOLERANCE: f32 = 0.45;
/// Atoms closer than this (Å) are never bonded (overlapping or duplicated atoms).
pub const MIN_BOND_DISTANCE: f32 = 0.4;
/// Covalent radius (Å) above which an atom is searched on its own instead of sizing the grid:
/// Se and Br (1.20) are in the grid, Zn (1.22), Fe, Mg, Ca, I and the alkali metals are not.
const BIG_RADIUS: f32 = 1.2;
/// Most bonds one atom keeps (distance bonds and file records alike; see the module docs).
pub const MAX_BONDS_PER_ATOM: usize = 12;
/// Most candidate partners one atom tests in the distance search (see the module docs).
pub const MAX_PAIR_TESTS_PER_ATOM: u32 = 1024;

/// What bounded a bond search or the bonding policy (all zero for ordinary structures).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BondNotes {
    /// Atoms whose distance search stopped after [`MAX_PAIR_TESTS_PER_ATOM`] candidates.
    pub search_cut: usize,
    /// Atoms that had more than [`MAX_BONDS_PER_ATOM`] bonds (the rest were dropped).
    pub degree_cut: usize,
    /// Bonds dropped by the per-atom cap.
    pub bonds_dropped: usize,
}

impl BondNotes {
    /// One warning line per bound that cut (none for ordinary structures).
    pub fn warnings(&self) -> Vec<String> {
        let mut w = Vec::new();
        if self.search_cut > 0 {
            w.push(format!(
                "{} atoms have more than {MAX_PAIR_TESTS_PER_ATOM} atoms within bonding reach (coincident or overlapping atoms?); their bond search stopped there",
                self.search_cut
            ));
        }
        if self.degree_cut > 0 {
            w.push(format!(
                "{} atoms have more than {MAX_BONDS_PER_ATOM} bonds (coincident atoms or repeated CONECT records?); {} bonds beyond the first {MAX_BONDS_PER_ATOM} of each were dropped",
                self.degree_cut, self.bonds_dropped
            ));
        }
        w
    }
}

/// Distance bonds of a set of atoms with the default tolerance; pairs `a < b`, sorted.
pub fn distance_bonds(atoms: &[Atom]) -> Vec<[u32; 2]> {
    let pos: Vec<Vec3> = atoms.iter().map(|a| a.position).collect();
    let el: Vec<Element> = atoms.iter().map(|a| a.element).collect();
    distance_bonds_with(&pos, &el, DEFAULT_TOLERANCE)
}

/// Distance bonds of atoms given by positions and elements (same length; extra entries of the
/// longer slice are ignored); pairs `a < b`, sorted.
pub fn distance_bonds_with(positions: &[Vec3], elements: &[Element], tolerance: f32) -> Vec<[u32; 2]> {
    grid_bonds(positions, elements, tolerance, true).0
}

/// [`distance_bonds_with`] plus what bounded the search (see the module docs).
pub fn distance_bonds_noted(positions: &[Vec3], elements: &[Element], tolerance: f32) -> (Vec<[u32; 2]>, BondNotes) {
    grid_bonds(positions, elements, tolerance, true)
}

/// [`distance_bonds_with`] on the calling thread only (the reference for the parallel search).
pub fn distance_bonds_serial(positions: &[Vec3], elements: &[Element], tolerance: f32) -> Vec<[u32; 2]> {
    grid_bonds(positions, elements, tolerance, false).0
}

fn grid_bonds(positions: &[Vec3], elements: &[Element], tolerance: f32, parallel: bool) -> (Vec<[u32; 2]>, BondNotes) {
    let n = positions.len().min(elements.len()).min(u32::MAX as usize);
    if n < 2 {
        return (Vec::new(), BondNotes::default());
    }
    let tolerance = if tolerance.is_finite() { tolerance.max(0.0) } else { DEFAULT_TOLERANCE };
    let radius: Vec<f32> = elements[..n].iter().map(|e| e.covalent_radius()).collect();
    let r_max = radius.iter().copied().fold(0.0f32, f32::max);
    // The grid is sized for the common atoms (r <= BIG_RADIUS); the few larger ones (metal ions,
    // iodine) search a wider neighbourhood of their own, so one Mg does not double the cell volume.
    let r_grid = r_max.min(BIG_RADIUS);
    let reach = 2.0 * r_grid + tolerance;
    let big_reach = r_max + r_max.max(r_grid) + tolerance;

    // Bounds of the finite positions; non-finite atoms are left out of the search.
    let finite = |p: Vec3| p.is_finite();
    let mut lo = Vec3::splat(f32::MAX);
    let mut hi = Vec3::splat(f32::MIN);
    for &p in positions[..n].iter().filter(|&&p| finite(p)) {
        lo = lo.min(p);
        hi = hi.max(p);
    }
    if lo.x > hi.x {
        return (Vec::new(), BondNotes::default());
    }

    // Grid dimensions: cell >= reach, and at most ~8 cells per atom (a sparse box with far-apart
    // atoms gets larger cells instead of a huge grid).
    let extent = (hi - lo).max(Vec3::splat(1e-3));
    let max_cells = (8 * n as u64).clamp(64, 1 << 26) as f64;
    let mut cell = reach.max(1e-3) as f64;
    let cells_for = |c: f64| -> [u64; 3] { [0, 1, 2].map(|k| ((extent[k] as f64 / c).floor() as u64).saturating_add(1)) };
    let mut dims = cells_for(cell);
    while (dims[0] as f64) * (dims[1] as f64) * (dims[2] as f64) > max_cells {
        let total = (dims[0] as f64) * (dims[1] as f64) * (dims[2] as f64);
        cell *= (total / max_cells).cbrt().max(1.01);
        dims = cells_for(cell);
    }
    let [nx, ny, nz] = dims.map(|d| d as usize);
    let inv = 1.0 / cell;
    let cell_of = |p: Vec3| -> [usize; 3] {
        let q = (p - lo).as_dvec3() * inv;
        [(q.x as usize).min(nx - 1), (q.y as usize).min(ny - 1), (q.z as usize).min(nz - 1)]
    };
    let flat = |c: [usize; 3]| (c[2] * ny + c[1]) * nx + c[0];

    // Counting sort of the atoms by cell.
    let ncells = nx * ny * nz;
    let mut start = vec![0u32; ncells + 1];
    let mut cell_id = vec![u32::MAX; n];
    for i in 0..n {
        if finite(positions[i]) {
            let c = flat(cell_of(positions[i]));
            cell_id[i] = c as u32;
            start[c + 1] += 1;
        }
    }
    for c in 0..ncells {
        start[c + 1] += start[c];
    }
    let placed = start[ncells] as usize;
    let mut fill = start.clone();
    // Sorted copies, one 16-byte record per atom: x, y, z and the radius (negative for hydrogen),
    // plus the original index.
    let mut sp = vec![[0.0f32; 4]; placed];
    let mut si = vec![0u32; placed];
    for i in 0..n {
        let c = cell_id[i];
        if c != u32::MAX {
            let k = fill[c as usize] as usize;
            fill[c as usize] += 1;
            let p = positions[i];
            sp[k] = [p.x, p.y, p.z, if elements[i] == Element::H { -radius[i] } else { radius[i] }];
            si[k] = i as u32;
        }
    }
    drop(fill);
    drop(cell_id);

    let reach2 = reach * reach;
    // The 13 "forward" neighbours of a cell (half of the 26, so each pair of cells is visited
    // once): x+1 in the same row, and x-1..=x+1 in the rows (y+1, z), (y-1, z+1), (y, z+1) and
    // (y+1, z+1). Three cells of a row are contiguous in the sorted order, so they are one range
    // (5 ranges instead of 13 lookups). Slabs of z planes run in parallel (each cell's pairs are
    // found by the slab that holds the cell).
    const ROWS: [[isize; 2]; 4] = [[1, 0], [-1, 1], [0, 1], [1, 1]];
    // Each atom's candidates are its own cell after it and the forward rows; it stops after
    // MAX_PAIR_TESTS_PER_ATOM tests or twice MAX_BONDS_PER_ATOM forward bonds (so the pairs
    // held before `cap_degree` stay linear in the atoms; module docs).
    let slab = |zs: std::ops::Range<usize>| -> (Vec<[u32; 2]>, usize) {
        let mut out = Vec::new();
        let mut cut = 0usize;
        let mut ranges: [(usize, usize); 4] = [(0, 0); 4];
        for z in zs {
            for y in 0..ny {
                let row = flat([0, y, z]);
                for x in 0..nx {
                    let c = row + x;
                    let (s0, s1) = (start[c] as usize, start[c + 1] as usize);
                    if s0 == s1 {
                        continue;
                    }
                    // Own cell and the next one in the row: pairs after `a` in the sorted order.
                    let own_end = if x + 1 < nx { start[c + 2] as usize } else { s1 };
                    let (x0, x1) = (x.saturating_sub(1), (x + 1).min(nx - 1));
                    let mut nr = 0;
                    for [dy, dz] in ROWS {
                        let (qy, qz) = (y as isize + dy, z as isize + dz);
                        if qy < 0 || qy >= ny as isize || qz >= nz as isize {
                            continue;
                        }
                        let r = flat([0, qy as usize, qz as usize]);
                        let (t0, t1) = (start[r + x0] as usize, start[r + x1 + 1] as usize);
                        if t0 < t1 {
                            ranges[nr] = (t0, t1);
                            nr += 1;
                        }
                    }
                    for a in s0..s1 {
                        let mut budget = Budget { tests: MAX_PAIR_TESTS_PER_ATOM, bonds: 2 * MAX_BONDS_PER_ATOM as u32 };
                        pair_block(&sp, &si, a, a + 1..own_end, reach2, tolerance, &mut budget, &mut out);
                        for &(t0, t1) in &ranges[..nr] {
                            pair_block(&sp, &si, a, t0..t1, reach2, tolerance, &mut budget, &mut out);
                        }
                        cut += usize::from(budget.tests == 0);
                    }
                }
            }
        }
        (out, cut)
    };
    let (mut out, mut search_cut): (Vec<[u32; 2]>, usize) = if !parallel || n < 20_000 {
        slab(0..nz)
    } else {
        let chunks = (rayon::current_num_threads() * 4).clamp(1, nz);
        let per = nz.div_ceil(chunks);
        let parts: Vec<(Vec<[u32; 2]>, usize)> = (0..chunks).into_par_iter().map(|k| slab((k * per).min(nz)..((k + 1) * per).min(nz))).collect();
        let mut all = Vec::with_capacity(parts.iter().map(|p| p.0.len()).sum::<usize>() + n / 64);
        let mut cut = 0;
        for (p, c) in parts {
            all.extend_from_slice(&p);
            cut += c;
        }
        (all, cut)
    };
    if r_max > BIG_RADIUS {
        // Pairs with a large atom: all cells within `big_reach` of it (every pair once: a large
        // atom pairs with small ones, and with large ones of a higher sorted index).
        let k = (big_reach as f64 / cell).ceil() as isize;
        let min2 = MIN_BOND_DISTANCE * MIN_BOND_DISTANCE;
        for a in 0..placed {
            let [ax, ay, az, ra] = sp[a];
            if ra <= BIG_RADIUS {
                continue;
            }
            let ca = cell_of(Vec3::new(ax, ay, az)).map(|v| v as isize);
            let mut tests = MAX_PAIR_TESTS_PER_ATOM * 4;
            'search: for qz in (ca[2] - k).max(0)..=(ca[2] + k).min(nz as isize - 1) {
                for qy in (ca[1] - k).max(0)..=(ca[1] + k).min(ny as isize - 1) {
                    let r = flat([0, qy as usize, qz as usize]);
                    let (x0, x1) = ((ca[0] - k).max(0) as usize, (ca[0] + k).min(nx as isize - 1) as usize);
                    for b in start[r + x0] as usize..start[r + x1 + 1] as usize {
                        let [bx, by, bz, rb] = sp[b];
                        if b == a || (rb > BIG_RADIUS && b < a) {
                            continue;
                        }
                        if tests == 0 {
                            search_cut += 1;
                            break 'search;
                        }
                        tests -= 1;
                        let d2 = (ax - bx) * (ax - bx) + (ay - by) * (ay - by) + (az - bz) * (az - bz);
                        let cut = ra + rb.abs() + tolerance;
                        if d2 > min2 && d2 < cut * cut {
                            let (i, j) = (si[a], si[b]);
                            out.push(if i < j { [i, j] } else { [j, i] });
                        }
                    }
                }
            }
        }
    }
    if parallel && out.len() > 100_000 {
        out.par_sort_unstable();
    } else {
        out.sort_unstable();
    }
    // Two large atoms may have found the same pair from either side.
    out.dedup();
    let mut notes = BondNotes { search_cut, ..Default::default() };
    cap_degree(&mut out, n, &mut notes);
    (out, notes)
}

/// What one atom may still spend in the distance search.
struct Budget {
    tests: u32,
    bonds: u32,
}

/// Drops, in order, every pair of sorted `bonds` that would give one of its atoms more than
/// [`MAX_BONDS_PER_ATOM`] bonds, and counts what it dropped in `notes`.
fn cap_degree(bonds: &mut Vec<[u32; 2]>, n_atoms: usize, notes: &mut BondNotes) {
    if bonds.len() <= MAX_BONDS_PER_ATOM {
        return;
    }
    let mut degree = vec![0u16; n_atoms];
    let mut over = vec![false; n_atoms];
    let before = bonds.len();
    bonds.retain(|&[a, b]| {
        let (a, b) = (a as usize, b as usize);
        if (degree[a] as usize) < MAX_BONDS_PER_ATOM && (degree[b] as usize) < MAX_BONDS_PER_ATOM {
            degree[a] += 1;
            degree[b] += 1;
            true
        } else {
            for k in [a, b] {
                if degree[k] as usize >= MAX_BONDS_PER_ATOM {
                    over[k] = true;
                }
            }
            false
        }
    });
    notes.bonds_dropped += before - bonds.len();
    notes.degree_cut += over.iter().filter(|&&o| o).count();
}

/// Tests sorted atom `a` against the sorted atoms `bs` and records the bonded pairs, within the
/// atom's budget.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn pair_block(sp: &[[f32; 4]], si: &[u32], a: usize, bs: std::ops::Range<usize>, reach2: f32, tolerance: f32, budget: &mut Budget, out: &mut Vec<[u32; 2]>) {
    let [ax, ay, az, ra] = sp[a];
    let min2 = MIN_BOND_DISTANCE * MIN_BOND_DISTANCE;
    if budget.tests == 0 || budget.bonds == 0 {
        return;
    }
    let bs = bs.start..bs.end.min(bs.start + budget.tests as usize);
    budget.tests -= bs.len() as u32;
    for b in bs {
        let [bx, by, bz, rb] = sp[b];
        let d2 = (ax - bx) * (ax - bx) + (ay - by) * (ay - by) + (az - bz) * (az - bz);
        if d2 >= reach2 || d2 <= min2 {
            continue; // the common case: too far for any pair of the elements present
        }
        if (ra < 0.0 && rb < 0.0) || ra > BIG_RADIUS || rb > BIG_RADIUS {
            continue; // H-H, or a large atom (searched separately)
        }
        let cut = ra.abs() + rb.abs() + tolerance;
        if d2 < cut * cut {
            let (i, j) = (si[a], si[b]);
            out.push(if i < j { [i, j] } else { [j, i] });
            budget.bonds -= 1;
            if budget.bonds == 0 {
                return;
            }
        }
    }
}

/// Normalises bond pairs in place: `a < b`, no self-bonds, no pair naming an atom `>= n_atoms`,
/// sorted, each pair once.
pub fn normalize_bonds(bonds: &mut Vec<[u32; 2]>, n_atoms: usize) {
    bonds.retain(|&[a, b]| a != b && (a as usize) < n_atoms && (b as usize) < n_atoms);
    for p in bonds.iter_mut() {
        if p[0] > p[1] {
            p.swap(0, 1);
        }
    }
    bonds.sort_unstable();
    bonds.dedup();
}

/// The bonding policy: with `distance` on, the distance bonds united with the file's records
/// ([`BondSource::Distance`]); off, the file's records alone ([`BondSource::File`], or
/// [`BondSource::None`] without records). Returns normalised pairs, at most
/// [`MAX_BONDS_PER_ATOM`] per atom (a CONECT storm is cut there), and what bounded them.
pub fn bond_policy(atoms: &[Atom], mut file_bonds: Vec<[u32; 2]>, distance: bool) -> (Vec<[u32; 2]>, BondSource, BondNotes) {
    normalize_bonds(&mut file_bonds, atoms.len());
    let mut notes = BondNotes::default();
    let (mut all, source) = if distance {
        let pos: Vec<Vec3> = atoms.iter().map(|a| a.position).collect();
        let el: Vec<Element> = atoms.iter().map(|a| a.element).collect();
        let (mut all, n) = grid_bonds(&pos, &el, DEFAULT_TOLERANCE, true);
        notes = n;
        if !file_bonds.is_empty() {
            all.extend_from_slice(&file_bonds);
            all.sort_unstable();
            all.dedup();
        }
        (all, BondSource::Distance)
    } else if file_bonds.is_empty() {
        (file_bonds, BondSource::None)
    } else {
        (file_bonds, BondSource::File)
    };
    cap_degree(&mut all, atoms.len(), &mut notes);
    (all, source, notes)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute(pos: &[Vec3], el: &[Element], tol: f32) -> Vec<[u32; 2]> {
        let mut out = Vec::new();
        for i in 0..pos.len() {
            for j in i + 1..pos.len() {
                if el[i] == Element::H && el[j] == Element::H {
                    continue;
                }
                let d = pos[i].distance(pos[j]);
                if d > MIN_BOND_DISTANCE && d < el[i].covalent_radius() + el[j].covalent_radius() + tol {
                    out.push([i as u32, j as u32]);
                }
            }
        }
        out
    }

    #[test]
    fn grid_matches_brute_force() {
        // A pseudo-random cloud (xorshift) at roughly liquid density, with some H and metals.
        let mut s = 0x2545F4914F6CDD1Du64;
        let mut rnd = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 40) as f32 / (1u64 << 24) as f32
        };
        let kinds = [Element::C, Element::N, Element::O, Element::H, Element::H, Element::S, Element(30), Element(0), Element(55), Element(12)];
        let mut pos = Vec::new();
        let mut el = Vec::new();
        for _ in 0..3000 {
            pos.push(Vec3::new(rnd(), rnd(), rnd()) * 25.0);
            el.push(kinds[(rnd() * kinds.len() as f32) as usize % kinds.len()]);
        }
        let got = distance_bonds_with(&pos, &el, DEFAULT_TOLERANCE);
        let mut want = brute(&pos, &el, DEFAULT_TOLERANCE);
        cap_degree(&mut want, pos.len(), &mut BondNotes::default());
        assert!(want.len() > 1000, "{}", want.len());
        assert_eq!(got, want);
    }

    #[test]
    fn parallel_equals_serial() {
        // 80k atoms in a 100 Å box (parallel from 20k on), with H and metals.
        let mut s = 0x853c49e6748fea9bu64;
        let mut rnd = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 40) as f32 / (1u64 << 24) as f32
        };
        let kinds = [Element::C, Element::N, Element::O, Element::H, Element(15), Element(26), Element(11)];
        let (mut pos, mut el) = (Vec::new(), Vec::new());
        for _ in 0..80_000 {
            pos.push(Vec3::new(rnd(), rnd(), rnd()) * 100.0);
            el.push(kinds[(rnd() * kinds.len() as f32) as usize % kinds.len()]);
        }
        let par = distance_bonds_with(&pos, &el, DEFAULT_TOLERANCE);
        assert!(par.len() > 5_000, "{}", par.len());
        assert_eq!(par, distance_bonds_serial(&pos, &el, DEFAULT_TOLERANCE));
    }

    #[test]
    fn degenerate_inputs() {
        assert!(distance_bonds_with(&[], &[], 0.45).is_empty());
        assert!(distance_bonds_with(&[Vec3::ZERO], &[Element::C], 0.45).is_empty());
        // Far-apart atoms (a huge sparse box) and non-finite coordinates must not blow up.
        let pos = [Vec3::ZERO, Vec3::new(1.5, 0.0, 0.0), Vec3::splat(1e30), Vec3::splat(f32::NAN), Vec3::new(f32::INFINITY, 0.0, 0.0)];
        let el = [Element::C; 5];
        assert_eq!(distance_bonds_with(&pos, &el, 0.45), vec![[0, 1]]);
        // Too close and H-H.
        let pos = [Vec3::ZERO, Vec3::new(0.3, 0.0, 0.0), Vec3::new(5.0, 0.0, 0.0), Vec3::new(5.7, 0.0, 0.0)];
        let el = [Element::C, Element::C, Element::H, Element::H];
        assert!(distance_bonds_with(&pos, &el, 0.45).is_empty());
    }

    /// 33 stacks of 366 coincident carbons 1.5 Å apart (issue 32: 4.4 M bonds before): every
    /// atom keeps at most MAX_BONDS_PER_ATOM bonds, and the notes say so.
    #[test]
    fn coincident_stacks_are_capped() {
        let (mut pos, mut el) = (Vec::new(), Vec::new());
        for s in 0..33 {
            for _ in 0..366 {
                pos.push(Vec3::new(1.5 * s as f32, 0.0, 0.0));
                el.push(Element::C);
            }
        }
        let t = web_time::Instant::now();
        let (b, notes) = distance_bonds_noted(&pos, &el, DEFAULT_TOLERANCE);
        assert!(t.elapsed().as_secs_f64() < 2.0, "{:?}", t.elapsed());
        let mut degree = vec![0usize; pos.len()];
        for &[a, c] in &b {
            degree[a as usize] += 1;
            degree[c as usize] += 1;
            assert!((pos[a as usize].x - pos[c as usize].x).abs() > 1.0, "only neighbouring stacks bond");
        }
        assert!(degree.iter().all(|&d| d <= MAX_BONDS_PER_ATOM), "max degree {}", degree.iter().max().unwrap());
        // Neighbouring stacks still bond (each atom finds at most 2 x MAX_BONDS_PER_ATOM partners,
        // so the first atoms of each stack take the bonds): 32 stack pairs x 24 partners x 12.
        assert_eq!(b.len(), 32 * 2 * MAX_BONDS_PER_ATOM * MAX_BONDS_PER_ATOM, "{} bonds", b.len());
        assert!(notes.degree_cut > 0 && !notes.warnings().is_empty(), "{notes:?}");
        // A pile of coincident atoms costs at most MAX_PAIR_TESTS_PER_ATOM tests an atom.
        let pile = vec![Vec3::ZERO; 200_000];
        let t = web_time::Instant::now();
        let (b, notes) = distance_bonds_noted(&pile, &vec![Element::C; pile.len()], DEFAULT_TOLERANCE);
        assert!(b.is_empty() && notes.search_cut > 0, "{notes:?}");
        assert!(t.elapsed().as_secs_f64() < 2.0, "{:?}", t.elapsed());
    }
}
