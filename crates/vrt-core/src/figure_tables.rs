//! The scene file's `[figure]` and `[movie]` tables (kept out of `scene_file`, which only
//! declares them, and out of `figure`, which `scene_file` imports).

/// The `[figure]` and `[movie]` tables of a scene file (each `None` where absent), checked
/// (unknown keys, values out of range, keyframes out of order) with errors naming the file.
pub fn load_figure_tables(path: &std::path::Path) -> Result<(Option<crate::figure::FigureSettings>, Option<crate::movie::MovieSpec>), crate::SceneError> {
    let fail = |msg: String| crate::SceneError::SceneFile { path: path.to_path_buf(), msg };
    let bytes =
        crate::io::compress::read_text_file(path, crate::scene_file::MAX_SCENE_FILE_BYTES, "scene file").map_err(|k| fail(format!("cannot read: {k}")))?;
    let text = String::from_utf8(bytes).map_err(|_| fail("cannot read: not UTF-8 text".into()))?;
    let file: crate::scene_file::SceneFile = toml::from_str(&text).map_err(|e| fail(e.to_string().trim_end().to_string()))?;
    if let Some(f) = &file.figure {
        f.validate().map_err(|e| fail(format!("[figure]: {e}")))?;
    }
    let mut movie = file.movie;
    if let Some(m) = &mut movie {
        m.validate().map_err(|e| fail(format!("[movie]: {e}")))?;
        // A series' paths are relative to the scene file (as its volumes' are).
        let base = path.parent().unwrap_or(std::path::Path::new(""));
        m.series = m.series.as_ref().map(|s| s.resolved(base));
    }
    Ok((file.figure, movie))
}

/// [`load_figure_tables`] as the [`crate::scene_file::SceneTables`] that
/// `scene_file::save_scene_with` writes.
pub fn load_scene_tables(path: &std::path::Path) -> Result<crate::scene_file::SceneTables, crate::SceneError> {
    let (figure, movie) = load_figure_tables(path)?;
    Ok(crate::scene_file::SceneTables { figure, movie })
}
