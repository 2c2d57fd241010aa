//! Time in a movie: frame `i` of the movie shows time step `t(i)`, which is frame `t` of every
//! molecule with a trajectory and volume `t` of a numbered volume series (files such as
//! `map_000.mrc`, `map_001.mrc`, ... named by a list or a `*` / `?` pattern, sorted by name).
//!
//! `t(i)` is keyed where keyframes set `time` (interpolated with each segment's ease and rounded
//! to the nearest step), else `time_start + i * time_stride` with `time = "linear"`.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::{MovieError, MovieSpec};
use crate::molecule::Style;
use crate::Scene;

/// How the time step follows the movie frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TimeTrack {
    /// Time stays where the scene puts it (unless keyframes set `time`).
    #[default]
    None,
    /// Frame `i` shows step `time_start + i * time_stride`; without `frames` the movie has one
    /// frame per step from `time_start` to the last step.
    Linear,
}

/// A numbered volume series: a list of files or one pattern (`*` any run of characters, `?`
/// one character, in the file name only).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum SeriesSpec {
    Pattern(String),
    Files(Vec<String>),
}

impl SeriesSpec {
    /// The same series with every path resolved against `base` (relative paths only).
    pub fn resolved(&self, base: &Path) -> Self {
        let r = |s: &String| {
            let p = Path::new(s);
            if p.is_absolute() {
                s.clone()
            } else {
                base.join(p).to_string_lossy().into_owned()
            }
        };
        match self {
            Self::Pattern(p) => Self::Pattern(r(p)),
            Self::Files(f) => Self::Files(f.iter().map(r).collect()),
        }
    }

    /// The same series with every path made relative to `dir` (`f` maps one path).
    pub fn map_paths(&self, f: impl Fn(&str) -> String) -> Self {
        match self {
            Self::Pattern(p) => Self::Pattern(f(p)),
            Self::Files(v) => Self::Files(v.iter().map(|s| f(s)).collect()),
        }
    }

    /// The files of the series, in order (a pattern's matches sorted by name). Errors: no
    /// match, an unreadable folder, an empty list.
    pub fn files(&self) -> Result<Vec<PathBuf>, MovieError> {
        let err = |m: String| MovieError::Time(m);
        match self {
            Self::Files(v) if v.is_empty() => Err(err("series = [] names no volume files".into())),
            Self::Files(v) => Ok(v.iter().map(PathBuf::from).collect()),
            Self::Pattern(p) => {
                let path = Path::new(p);
                let name = path.file_name().and_then(|n| n.to_str()).ok_or_else(|| err(format!("series {p:?}: no file name")))?;
                if !name.contains(['*', '?']) {
                    return Ok(vec![path.to_path_buf()]);
                }
                let dir = match path.parent() {
                    Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
                    _ => PathBuf::from("."),
                };
                let rd = std::fs::read_dir(&dir).map_err(|e| err(format!("series {p:?}: cannot read folder {}: {e}", dir.display())))?;
                let mut out: Vec<PathBuf> = rd
                    .filter_map(|e| e.ok())
                    .filter(|e| e.file_name().to_str().is_some_and(|n| glob_match(name.as_bytes(), n.as_bytes())))
                    .map(|e| dir.join(e.file_name()))
                    .collect();
                out.sort();
                if out.is_empty() {
                    return Err(err(format!("series {p:?}: no file matches")));
                }
                Ok(out)
            }
        }
    }
}

/// `*` and `?` wildcards (no character classes).
fn glob_match(pat: &[u8], s: &[u8]) -> bool {
    match (pat.first(), s.first()) {
        (None, None) => true,
        (Some(b'*'), _) => glob_match(&pat[1..], s) || (!s.is_empty() && glob_match(pat, &s[1..])),
        (Some(b'?'), Some(_)) => glob_match(&pat[1..], &s[1..]),
        (Some(a), Some(b)) if a == b => glob_match(&pat[1..], &s[1..]),
        _ => false,
    }
}

/// What time moves in a scene: the molecules with more than one frame, and the series' volume.
#[derive(Clone, Debug, Default)]
pub struct TimePlan {
    /// Molecules (scene indices) with a trajectory, and the fewest frames among them.
    pub molecules: Vec<usize>,
    /// The series' files and the scene volume they replace.
    pub series: Vec<PathBuf>,
    pub volume: Option<usize>,
    /// Time steps the scene holds (the fewest of every moving thing).
    pub steps: usize,
}

impl TimePlan {
    /// What moves with time in `scene` under `spec` (`None` when nothing keys or tracks time).
    pub fn new(spec: &MovieSpec, scene: &Scene) -> Result<Option<Self>, MovieError> {
        let keyed = spec.keyframes.iter().any(|k| k.time.is_some());
        if spec.time == TimeTrack::None && !keyed {
            if spec.series.is_some() {
                return Err(MovieError::Time("a series needs time = \"linear\" or keyframes that set time".into()));
            }
            return Ok(None);
        }
        let molecules: Vec<usize> = scene.molecules.iter().enumerate().filter(|(_, m)| m.frame_count() > 1).map(|(k, _)| k).collect();
        // Cartoons and surfaces are built once per movie (`molecule::derived`), so they would
        // stand still while the atoms move: refused rather than drawn wrong.
        let derived = |mi: &crate::MoleculeInstance| mi.representations.iter().any(|r| matches!(r.style, Style::Cartoon | Style::Surface));
        if let Some(mi) = scene.molecule_instances.iter().find(|mi| molecules.contains(&mi.molecule) && derived(mi)) {
            return Err(MovieError::Time(format!(
                "molecule {} moves through its trajectory but is drawn as a cartoon or surface, which do not follow the frames in a movie yet: draw it space-filling, ball-and-stick or licorice",
                scene.molecules[mi.molecule].name
            )));
        }
        let mut steps = molecules.iter().map(|&k| scene.molecules[k].frame_count()).min();
        let (mut series, mut volume) = (Vec::new(), None);
        if let Some(s) = &spec.series {
            let vi = scene.volume_instances.get(spec.volume).ok_or_else(|| {
                MovieError::Time(format!(
                    "a series replaces volume instance {} but the scene has {} volume instances",
                    spec.volume,
                    scene.volume_instances.len()
                ))
            })?;
            let v = &scene.volumes[vi.volume];
            if !v.filters.is_empty() || v.zone.is_some() {
                return Err(MovieError::Time(format!("volume {} of the series has filters or a zone; a series replaces plain volumes only", v.name)));
            }
            series = s.files()?;
            volume = Some(vi.volume);
            steps = Some(steps.map_or(series.len(), |n| n.min(series.len())));
        }
        let Some(steps) = steps else {
            return Err(MovieError::Time("time is set but nothing moves: the scene has no molecule with a trajectory and [movie] no series".into()));
        };
        Ok(Some(Self { molecules, series, volume, steps }))
    }
}

/// Puts time step `t` into `scene`: every moving molecule's frame and the series' volume (read
/// only when it is another file than the one shown). The instance keeps its transfer function,
/// so every step is coloured alike.
pub fn apply_time(plan: &TimePlan, t: usize, scene: &mut Scene) -> Result<(), MovieError> {
    if t >= plan.steps {
        return Err(MovieError::Time(format!("time step {t} is past the last step {} of the scene", plan.steps.saturating_sub(1))));
    }
    for &k in &plan.molecules {
        let m = &mut scene.molecules[k];
        if m.frame != t {
            m.set_frame(t).map_err(|e| MovieError::Time(e.to_string()))?;
        }
    }
    if let Some(v) = plan.volume {
        let file = &plan.series[t];
        let old = &scene.volumes[v];
        if old.source.as_deref() != Some(file.as_path()) {
            let (raw, cube_units) = crate::io::reload_hints(old);
            let opts = crate::io::LoadOptions { raw, cube_units, ..Default::default() };
            let mut new = crate::io::load_volume_with(file, &opts).map_err(|e| MovieError::Time(format!("series step {t}: {e}")))?;
            if new.dims != old.dims {
                return Err(MovieError::Time(format!("series step {t}: {} is {:?} voxels, the series started with {:?}", file.display(), new.dims, old.dims)));
            }
            let p = old.placement_override;
            if p.origin.is_some() || p.voxel_size.is_some() {
                new.override_placement(p.origin, p.voxel_size).map_err(|e| MovieError::Time(format!("{}: {e}", file.display())))?;
            }
            new.precision = old.precision;
            new.name = old.name.clone();
            // The new volume is made before the old one goes, so its data has another address
            // (the renderer's snapshot compares data by identity and uploads it again).
            scene.volumes[v] = new;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::glob_match;

    #[test]
    fn wildcards_match_as_in_a_shell() {
        assert!(glob_match(b"map_*.mrc", b"map_000.mrc"));
        assert!(glob_match(b"map_???.mrc", b"map_010.mrc"));
        assert!(!glob_match(b"map_???.mrc", b"map_0100.mrc"));
        assert!(!glob_match(b"map_*.mrc", b"map_000.map"));
        assert!(glob_match(b"*", b""));
    }
}
