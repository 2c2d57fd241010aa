//! Wavefront OBJ meshes through tobj, with `.mtl` colours.

use std::io::BufReader;
use std::path::Path;

use glam::{Vec2, Vec3};

use crate::{LoadError, LoadErrorKind, Material, Mesh};

/// Largest OBJ (or `.mtl`) file read: tobj holds the whole text plus its parsed arrays.
pub const MAX_OBJ_BYTES: u64 = 4 << 30;
/// Longest line accepted in an OBJ file: a face of about 100,000 vertices. tobj reads a line
/// into one string and splits it; a longer line is not a mesh a person made.
pub const MAX_OBJ_LINE: usize = 1 << 20;

/// Loads an OBJ file (and the `.mtl` files it names, relative to it).
pub fn load_obj(path: &Path) -> Result<Mesh, LoadError> {
    let err = |k| LoadError::new(path, k);
    let text = read_lines_capped(path, MAX_OBJ_BYTES, "OBJ file").map_err(err)?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let name = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    parse_obj(&name, &text, |mtl| {
        let p = dir.join(mtl);
        let bytes = read_lines_capped(&p, MAX_OBJ_BYTES, "MTL file").map_err(|_| tobj::LoadError::OpenFileFailed)?;
        tobj::load_mtl_buf(&mut BufReader::new(bytes.as_slice()))
    })
    .map(|mut m| {
        m.source = Some(path.to_path_buf());
        m
    })
    .map_err(err)
}

/// Reads a regular text file of at most `limit` bytes in 1 MiB pieces, refusing it as soon as a
/// line grows past [`MAX_OBJ_LINE`]: a file that is one 1 GiB line costs one piece of reading,
/// not the whole gigabyte.
fn read_lines_capped(path: &Path, limit: u64, what: &str) -> Result<Vec<u8>, LoadErrorKind> {
    use std::io::Read;
    let (f, len) = super::compress::open_regular(path)?;
    if len > limit {
        return Err(LoadErrorKind::TooLarge(format!("{what} of {}, more than the limit of {}", super::human_bytes(len), super::human_bytes(limit))));
    }
    let mut f = f.take(limit.saturating_add(1));
    let mut buf: Vec<u8> = Vec::new();
    let (mut line, mut run) = (1usize, 0usize);
    let mut piece = vec![0u8; 1 << 20];
    loop {
        let n = f.read(&mut piece)?;
        if n == 0 {
            break;
        }
        for &c in &piece[..n] {
            if c == b'\n' {
                line += 1;
                run = 0;
            } else {
                run += 1;
                if run > MAX_OBJ_LINE {
                    return Err(LoadErrorKind::TooLarge(format!(
                        "line {line} is longer than the {MAX_OBJ_LINE} characters accepted in an {what} (stopped reading there)"
                    )));
                }
            }
        }
        if buf.len() as u64 + n as u64 > limit {
            return Err(LoadErrorKind::TooLarge(format!("{what} grew past the limit of {} while it was read", super::human_bytes(limit))));
        }
        if buf.is_empty() {
            buf.try_reserve_exact(len as usize).map_err(|_| LoadErrorKind::TooLarge(format!("cannot allocate {} for the {what}", super::human_bytes(len))))?;
        }
        buf.extend_from_slice(&piece[..n]);
    }
    Ok(buf)
}

/// Refuses text with a line longer than [`MAX_OBJ_LINE`], before tobj sees it.
fn check_lines(bytes: &[u8]) -> Result<(), LoadErrorKind> {
    for (i, l) in bytes.split(|&c| c == b'\n').enumerate() {
        if l.len() > MAX_OBJ_LINE {
            return Err(LoadErrorKind::TooLarge(format!("line {} has {} characters, more than the {} accepted in an OBJ file", i + 1, l.len(), MAX_OBJ_LINE)));
        }
    }
    Ok(())
}

/// Parses OBJ bytes already in memory (`.mtl` references are ignored); for tools and fuzzing.
pub fn parse_obj_bytes(name: &str, bytes: &[u8]) -> Result<Mesh, LoadErrorKind> {
    parse_obj(name, bytes, |_| Err(tobj::LoadError::OpenFileFailed))
}

/// Parses OBJ text already in memory; `.mtl` references are ignored.
pub fn parse_obj_str(name: &str, text: &str) -> Result<Mesh, LoadErrorKind> {
    parse_obj(name, text.as_bytes(), |_| Err(tobj::LoadError::OpenFileFailed))
}

fn parse_obj(name: &str, bytes: &[u8], mtl: impl Fn(&Path) -> tobj::MTLLoadResult) -> Result<Mesh, LoadErrorKind> {
    check_lines(bytes)?;
    let opts = tobj::LoadOptions { triangulate: true, single_index: true, ignore_points: true, ignore_lines: true };
    let (models, mats) =
        tobj::load_obj_buf(&mut BufReader::new(bytes), &opts, |p| mtl(p)).map_err(|e| LoadErrorKind::BadData(format!("OBJ parse error: {e}")))?;
    // A missing or broken .mtl is not fatal: the mesh keeps a default material.
    let mats = mats.unwrap_or_default();
    let mut materials: Vec<Material> = mats
        .iter()
        .map(|m| {
            let mut out = Material::default();
            if let Some(kd) = m.diffuse {
                out.diffuse = kd;
            }
            if let Some(ks) = m.specular {
                out.specular = ks;
            }
            if let Some(ns) = m.shininess {
                out.shininess = ns.max(0.0);
            }
            // `d` is opacity. `Tr` is ambiguous (Jmol writes `Tr 1` meaning opaque), so only `d` counts.
            if let Some(d) = m.dissolve {
                out.opacity = d.clamp(0.0, 1.0);
            }
            out
        })
        .collect();
    let default_mat = materials.len() as u32;
    materials.push(Material::default());

    let mut mesh = Mesh { name: name.to_string(), materials, ..Default::default() };
    let mut any_missing_normals = false;
    let mut all_have_uvs = true;
    for m in &models {
        let mm = &m.mesh;
        if mm.positions.len() % 3 != 0 || mm.indices.len() % 3 != 0 {
            return Err(LoadErrorKind::BadData(format!("model {}: positions or indices not a multiple of 3", m.name)));
        }
        let base = mesh.positions.len() as u32;
        let nv = mm.positions.len() / 3;
        for i in 0..nv {
            mesh.positions.push(Vec3::from_slice(&mm.positions[3 * i..3 * i + 3]));
        }
        if mm.normals.len() == mm.positions.len() {
            for i in 0..nv {
                mesh.normals.push(Vec3::from_slice(&mm.normals[3 * i..3 * i + 3]).normalize_or(Vec3::Z));
            }
        } else {
            any_missing_normals = true;
            mesh.normals.extend(std::iter::repeat_n(Vec3::ZERO, nv));
        }
        if mm.texcoords.len() / 2 == nv {
            for i in 0..nv {
                mesh.uvs.push(Vec2::new(mm.texcoords[2 * i], mm.texcoords[2 * i + 1]));
            }
        } else {
            all_have_uvs = false;
            mesh.uvs.extend(std::iter::repeat_n(Vec2::ZERO, nv));
        }
        let mat = mm.material_id.map(|i| i as u32).filter(|&i| i < default_mat).unwrap_or(default_mat);
        for t in mm.indices.chunks_exact(3) {
            if t.iter().any(|&i| i as usize >= nv) {
                return Err(LoadErrorKind::BadData(format!("model {}: face index past its {nv} vertices", m.name)));
            }
            mesh.indices.push([base + t[0], base + t[1], base + t[2]]);
            mesh.material_ids.push(mat);
        }
    }
    if mesh.indices.is_empty() {
        return Err(LoadErrorKind::BadData("OBJ has no faces".into()));
    }
    if mesh.positions.iter().any(|p| !p.is_finite()) {
        return Err(LoadErrorKind::BadData("OBJ has a NaN or infinite vertex position".into()));
    }
    if any_missing_normals {
        mesh.compute_normals();
    }
    if !all_have_uvs {
        mesh.uvs.clear();
    }
    Ok(mesh)
}
