//! The scene file's `filters` key of a `[[volumes]]` entry: a list of filter texts applied in
//! order after the file is read and its placement overrides are applied, e.g.
//! `filters = ["gaussian:1.5", "invert"]`. Saving writes a filtered volume's chain back.

use super::{apply_all, Filter};
use crate::Volume;

/// Applies the entry's filter texts to `v` (an error names the filter that failed).
pub fn apply_entry(v: Volume, texts: &[String]) -> Result<Volume, String> {
    let filters: Vec<Filter> = texts.iter().map(|t| Filter::parse(t)).collect::<Result<_, _>>().map_err(|e| format!("filters: {e}"))?;
    if filters.is_empty() {
        return Ok(v);
    }
    apply_all(&v, &filters).map_err(|e| format!("filters: {e}"))
}

/// The `filters` value that reproduces `v` from its source file (`None` when unfiltered).
pub fn entry(v: &Volume) -> Option<Vec<String>> {
    (!v.filters.is_empty()).then(|| v.filters.iter().map(Filter::text).collect())
}
