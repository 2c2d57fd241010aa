//! Text descriptions of volume and mesh files (what `vrt info FILE` prints).

use std::fmt::Write;
use std::path::Path;

use glam::Vec3;

use crate::io::{self, LoadOptions};
use crate::{LoadError, Mesh, Volume};

/// Loads a file (volume or mesh, by extension) and describes it.
pub fn describe_file(path: &Path) -> Result<String, LoadError> {
    describe_file_with(path, &LoadOptions::default())
}

/// [`describe_file`] with load options (a raw layout, forced cube units, a memory cap).
pub fn describe_file_with(path: &Path, opts: &LoadOptions) -> Result<String, LoadError> {
    if crate::molecule::is_molecule_path(path) {
        let m = crate::molecule::load_molecule(path)?;
        Ok(crate::molecule::describe::describe_molecule(&m))
    } else if io::is_mesh_path(path) {
        let m = io::load_mesh(path)?;
        Ok(describe_mesh(&m))
    } else if io::volume_format(path) == Some(io::VolumeFormat::Zarr) {
        io::zarr::describe_pyramid(path, opts)
    } else {
        let v = io::load_volume_with(path, opts)?;
        Ok(describe_volume(&v))
    }
}

fn v3(v: Vec3) -> String {
    format!("({}, {}, {})", g(v.x), g(v.y), g(v.z))
}

/// A number with 6 significant digits, without trailing zeros.
fn g(x: f32) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let a = x.abs();
    if !(1e-4..1e7).contains(&a) {
        return format!("{x:.5e}");
    }
    let decimals = (5 - a.log10().floor() as i32).max(0) as usize;
    let s = format!("{x:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

fn g64(x: f64) -> String {
    g(x as f32)
}

/// Multi-line description of a volume: format, grid, placement and value statistics.
pub fn describe_volume(v: &Volume) -> String {
    let mut s = String::new();
    let w = &mut s;
    if let Some(p) = &v.source {
        let _ = writeln!(w, "file:        {}", p.display());
    }
    let _ = writeln!(w, "name:        {}", v.name);
    let _ = writeln!(w, "format:      {}", v.format);
    let [nx, ny, nz] = v.dims;
    let _ = writeln!(w, "dims:        {nx} x {ny} x {nz} ({} voxels)", v.voxel_count());
    let bytes = v.voxel_count() * v.data.voxel_type().size_bytes() as u64;
    let _ = writeln!(w, "type:        {} ({} in memory)", v.data.voxel_type().name(), io::human_bytes(bytes));
    let _ = match crate::precision::gpu_quantisation_error(v) {
        None => writeln!(w, "on the GPU:  8-bit atlas, exact ({})", io::human_bytes(v.voxel_count())),
        Some(e) => {
            let (_, range) = crate::precision::atlas_value_range(v);
            writeln!(
                w,
                "on the GPU:  16-bit atlas ({}), f16 of the range-normalised values: largest error {} ({:.2e} of the range)\n             precision f32 ({}, bricked): largest error {}",
                io::human_bytes(2 * v.voxel_count()),
                g(e),
                e / range,
                io::human_bytes(4 * v.voxel_count()),
                g(crate::precision::quantisation_error(v, crate::precision::Texels::Float).unwrap_or(0.0)),
            )
        }
    };
    let _ = writeln!(w, "voxel size:  {}", v3(v.voxel_size()));
    let _ = writeln!(w, "origin:      {} (centre of voxel 0,0,0)", v3(v.origin));
    if v.is_orthogonal() {
        let a = v.axes;
        let diag = [a.x_axis.y, a.x_axis.z, a.y_axis.x, a.y_axis.z, a.z_axis.x, a.z_axis.y].iter().all(|&c| c == 0.0);
        if diag {
            let flips: Vec<&str> = [("x", v.axes.x_axis.x), ("y", v.axes.y_axis.y), ("z", v.axes.z_axis.z)].iter().filter(|a| a.1 < 0.0).map(|a| a.0).collect();
            let f = if flips.is_empty() { String::new() } else { format!(", flipped along {}", flips.join(", ")) };
            let _ = writeln!(w, "axes:        orthogonal, aligned with x, y, z{f}");
        } else {
            let _ = writeln!(w, "axes:        orthogonal, rotated: steps {}, {}, {}", v3(v.axes.x_axis), v3(v.axes.y_axis), v3(v.axes.z_axis));
        }
    } else {
        let a = v.axes;
        let ang = |p: Vec3, q: Vec3| p.angle_between(q).to_degrees();
        let _ = writeln!(
            w,
            "axes:        NOT orthogonal (angles y^z {:.2}°, x^z {:.2}°, x^y {:.2}°)",
            ang(a.y_axis, a.z_axis),
            ang(a.x_axis, a.z_axis),
            ang(a.x_axis, a.y_axis)
        );
        let _ = writeln!(w, "             steps x {}, y {}, z {}", v3(a.x_axis), v3(a.y_axis), v3(a.z_axis));
    }
    let (lo, hi) = v.world_bounds();
    let _ = writeln!(w, "world box:   min {} max {} (size {})", v3(lo), v3(hi), v3(hi - lo));
    let st = &v.stats;
    let _ = writeln!(w, "values:      min {}, max {}, mean {}, rms {}, std {}", g(st.min), g(st.max), g64(st.mean), g64(st.rms), g64(st.std));
    let _ = writeln!(w, "non-finite:  {} NaN, {} Inf", st.nan_count, st.inf_count);
    s
}

/// Multi-line description of a mesh: triangles, vertices, materials and bounds.
pub fn describe_mesh(m: &Mesh) -> String {
    let mut s = String::new();
    let w = &mut s;
    if let Some(p) = &m.source {
        let _ = writeln!(w, "file:        {}", p.display());
    }
    let _ = writeln!(w, "name:        {}", m.name);
    let _ = writeln!(w, "format:      Wavefront OBJ");
    let _ = writeln!(w, "triangles:   {}", m.triangle_count());
    let _ = writeln!(w, "vertices:    {}{}", m.positions.len(), if m.uvs.is_empty() { "" } else { " (with texture coordinates)" });
    let mut used = vec![0usize; m.materials.len()];
    for &id in &m.material_ids {
        if let Some(u) = used.get_mut(id as usize) {
            *u += 1;
        }
    }
    let n_used = used.iter().filter(|&&u| u > 0).count();
    let _ = writeln!(w, "materials:   {} ({} used)", m.materials.len(), n_used);
    for (i, (mat, u)) in m.materials.iter().zip(&used).enumerate() {
        if *u == 0 {
            continue;
        }
        let d = mat.diffuse;
        let _ = writeln!(
            w,
            "  {i}: diffuse ({}, {}, {}), specular ({}, {}, {}), shininess {}, opacity {} ({u} triangles)",
            g(d[0]),
            g(d[1]),
            g(d[2]),
            g(mat.specular[0]),
            g(mat.specular[1]),
            g(mat.specular[2]),
            g(mat.shininess),
            g(mat.opacity)
        );
    }
    match m.bounds() {
        Some((lo, hi)) => {
            let _ = writeln!(w, "bounds:      min {} max {} (size {})", v3(lo), v3(hi), v3(hi - lo));
        }
        None => {
            let _ = writeln!(w, "bounds:      (empty)");
        }
    }
    s
}

/// What `vrt info --header` prints for an MRC / CCP4 map (also gzip-compressed) without reading
/// its voxels: the grid in file and in x, y, z order, the voxel type, the bytes the voxels take
/// in memory and on the GPU (8-bit types one byte a voxel, the others two: the 16-bit atlas),
/// the voxel size, origin and start, the header's statistics and labels. Errors for other
/// formats, whose headers are not read on their own.
pub fn describe_mrc_header(path: &Path) -> Result<String, LoadError> {
    if io::volume_format(path) != Some(io::VolumeFormat::Mrc) {
        return Err(LoadError::new(
            path,
            crate::error::LoadErrorKind::Unsupported("--header reads only MRC / CCP4 headers; leave it out to read the file".into()),
        ));
    }
    let h = io::mrc::read_header(path)?;
    let err = |k| LoadError::new(path, k);
    let ft = h.file_type().map_err(err)?;
    let map = h.axis_map().map_err(err)?;
    let mut xyz = [0i32; 3];
    for (file_axis, &crystal) in map.iter().enumerate() {
        xyz[crystal] = h.n[file_axis];
    }
    let voxels: u64 = h.n.iter().map(|&d| d.max(0) as u64).product();
    let vt = ft.voxel_type();
    let gpu_texel = if matches!(vt, crate::VoxelType::U8 | crate::VoxelType::I8) { 1 } else { 2 };
    let mut s = String::new();
    let _ = writeln!(s, "{} (header only)", path.display());
    let _ = writeln!(s, "  format: MRC/CCP4 mode {} ({:?} in the file, {} in memory), axes {},{},{}", h.mode, ft, vt.name(), h.axes[0], h.axes[1], h.axes[2]);
    let _ = writeln!(s, "  grid: {}x{}x{} (file order), {}x{}x{} (x, y, z): {voxels} voxels", h.n[0], h.n[1], h.n[2], xyz[0], xyz[1], xyz[2]);
    let _ = writeln!(
        s,
        "  bytes: {} in the file, {} in memory, {} on the GPU ({})",
        io::human_bytes(voxels * ft.size()),
        io::human_bytes(voxels * vt.size_bytes() as u64),
        io::human_bytes(voxels * gpu_texel),
        if gpu_texel == 1 { "8-bit atlas, exact" } else { "16-bit atlas" }
    );
    let vs: Vec<String> = (0..3).map(|a| g(if h.m[a] > 0 { h.cell[a] / h.m[a] as f32 } else { 0.0 })).collect();
    let _ = writeln!(
        s,
        "  cell: {} x {} x {} Å, angles {} {} {}; sampling {} {} {}: voxel {} x {} x {} Å",
        g(h.cell[0]),
        g(h.cell[1]),
        g(h.cell[2]),
        g(h.angles[0]),
        g(h.angles[1]),
        g(h.angles[2]),
        h.m[0],
        h.m[1],
        h.m[2],
        vs[0],
        vs[1],
        vs[2]
    );
    let _ = writeln!(s, "  start: {} {} {}; origin: {} {} {}", h.nstart[0], h.nstart[1], h.nstart[2], g(h.origin[0]), g(h.origin[1]), g(h.origin[2]));
    let _ = writeln!(s, "  header statistics: min {} max {} mean {} rms {}", g(h.dmin), g(h.dmax), g(h.dmean), g(h.rms));
    for l in h.labels.iter().filter(|l| !l.trim().is_empty()) {
        let _ = writeln!(s, "  label: {}", l.trim());
    }
    Ok(s.trim_end().to_string())
}
