//! Geometry derived from molecule representations that the molecule group cannot draw
//! (cartoons: triangles), added to the scene as meshes before it is uploaded. One call for
//! every front end: `vrt render` makes it after the scene is complete.

use super::cartoon::{scene::add_cartoon_meshes, CartoonParams};
use crate::Scene;

/// What [`add_derived_geometry`] added.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DerivedStats {
    pub cartoon: super::cartoon::scene::CartoonStats,
}

impl DerivedStats {
    pub fn is_empty(&self) -> bool {
        self.cartoon.meshes == 0
    }
}

/// Adds the meshes of every cartoon representation of the scene's visible molecule instances
/// (see [`super::cartoon::scene`]). Call it once per scene, before the upload.
pub fn add_derived_geometry(scene: &mut Scene) -> Result<DerivedStats, String> {
    let cartoon = add_cartoon_meshes(scene, &CartoonParams::default())?;
    Ok(DerivedStats { cartoon })
}
