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
//! present (`2 r_max + tolerance`), so every bonded pair lies in the same or in adjacent cells.
//! Atoms are counting-sorted by cell; each cell is paired with itself and its 13 "forward"
//! neighbours, so every pair of atoms is tested exactly once.

use glam::Vec3;

use super::{Atom, BondSource, Element};

/// Added to the sum of the covalent radii (Å).
pub const DEFAULT_TOLERANCE: f32 = 0.45;
/// Atoms closer than this (Å) are never bonded (overlapping or duplicated atoms).
pub const MIN_BOND_DISTANCE: f32 = 0.4;

/// Distance bonds of a set of atoms with the default tolerance; pairs `a < b`, sorted.
pub fn distance_bonds(atoms: &[Atom]) -> Vec<[u32; 2]> {
    let pos: Vec<Vec3> = atoms.iter().map(|a| a.position).collect();
    let el: Vec<Element> = atoms.iter().map(|a| a.element).collect();
    distance_bonds_with(&pos, &el, DEFAULT_TOLERANCE)
}

/// Distance bonds of atoms given by positions and elements (same length; extra entries of the
/// longer slice are ignored); pairs `a < b`, sorted.
pub fn distance_bonds_with(positions: &[Vec3], elements: &[Element], tolerance: f32) -> Vec<[u32; 2]> {
    let n = positions.len().min(elements.len()).min(u32::MAX as usize);
    if n < 2 {
        return Vec::new();
    }
    let tolerance = if tolerance.is_finite() { tolerance.max(0.0) } else { DEFAULT_TOLERANCE };
    let radius: Vec<f32> = elements[..n].iter().map(|e| e.covalent_radius()).collect();
    let r_max = radius.iter().copied().fold(0.0f32, f32::max);
    let reach = 2.0 * r_max + tolerance;

    // Bounds of the finite positions; non-finite atoms are left out of the search.
    let finite = |p: Vec3| p.is_finite();
    let mut lo = Vec3::splat(f32::MAX);
    let mut hi = Vec3::splat(f32::MIN);
    for &p in positions[..n].iter().filter(|&&p| finite(p)) {
        lo = lo.min(p);
        hi = hi.max(p);
    }
    if lo.x > hi.x {
        return Vec::new();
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
    // Sorted copies: position, radius (negative for hydrogen), original index.
    let mut sp = vec![Vec3::ZERO; placed];
    let mut sr = vec![0.0f32; placed];
    let mut si = vec![0u32; placed];
    for i in 0..n {
        let c = cell_id[i];
        if c != u32::MAX {
            let k = fill[c as usize] as usize;
            fill[c as usize] += 1;
            sp[k] = positions[i];
            sr[k] = if elements[i] == Element::H { -radius[i] } else { radius[i] };
            si[k] = i as u32;
        }
    }
    drop(fill);
    drop(cell_id);

    let min2 = MIN_BOND_DISTANCE * MIN_BOND_DISTANCE;
    let mut out: Vec<[u32; 2]> = Vec::with_capacity(n + n / 4);
    let test = |a: usize, b: usize, out: &mut Vec<[u32; 2]>| {
        let (ra, rb) = (sr[a], sr[b]);
        if ra < 0.0 && rb < 0.0 {
            return; // H-H
        }
        let cut = ra.abs() + rb.abs() + tolerance;
        let d2 = sp[a].distance_squared(sp[b]);
        if d2 > min2 && d2 < cut * cut {
            let (i, j) = (si[a], si[b]);
            out.push(if i < j { [i, j] } else { [j, i] });
        }
    };
    // The 13 forward neighbours of a cell (half of the 26, so each cell pair is visited once).
    const FORWARD: [[isize; 3]; 13] = [
        [1, 0, 0], [-1, 1, 0], [0, 1, 0], [1, 1, 0],
        [-1, -1, 1], [0, -1, 1], [1, -1, 1], [-1, 0, 1], [0, 0, 1], [1, 0, 1], [-1, 1, 1], [0, 1, 1], [1, 1, 1],
    ];
    for z in 0..nz {
        for y in 0..ny {
            for x in 0..nx {
                let c = flat([x, y, z]);
                let (s0, s1) = (start[c] as usize, start[c + 1] as usize);
                if s0 == s1 {
                    continue;
                }
                for a in s0..s1 {
                    for b in a + 1..s1 {
                        test(a, b, &mut out);
                    }
                }
                for d in FORWARD {
                    let (qx, qy, qz) = (x as isize + d[0], y as isize + d[1], z as isize + d[2]);
                    if qx < 0 || qy < 0 || qz < 0 || qx >= nx as isize || qy >= ny as isize || qz >= nz as isize {
                        continue;
                    }
                    let q = flat([qx as usize, qy as usize, qz as usize]);
                    let (t0, t1) = (start[q] as usize, start[q + 1] as usize);
                    for a in s0..s1 {
                        for b in t0..t1 {
                            test(a, b, &mut out);
                        }
                    }
                }
            }
        }
    }
    out.sort_unstable();
    out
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
/// [`BondSource::None`] without records). Returns normalised pairs.
pub fn bond_policy(atoms: &[Atom], mut file_bonds: Vec<[u32; 2]>, distance: bool) -> (Vec<[u32; 2]>, BondSource) {
    normalize_bonds(&mut file_bonds, atoms.len());
    if distance {
        let mut all = distance_bonds(atoms);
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
    }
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
        let kinds = [Element::C, Element::N, Element::O, Element::H, Element::H, Element::S, Element(30), Element(0)];
        let mut pos = Vec::new();
        let mut el = Vec::new();
        for _ in 0..3000 {
            pos.push(Vec3::new(rnd(), rnd(), rnd()) * 25.0);
            el.push(kinds[(rnd() * kinds.len() as f32) as usize % kinds.len()]);
        }
        let got = distance_bonds_with(&pos, &el, DEFAULT_TOLERANCE);
        let want = brute(&pos, &el, DEFAULT_TOLERANCE);
        assert!(want.len() > 1000, "{}", want.len());
        assert_eq!(got, want);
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
}
