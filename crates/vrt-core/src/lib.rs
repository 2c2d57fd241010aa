//! vrt-core: the GPU-free half of vrt. Scene model, camera, transfer functions, volume and mesh
//! loaders, and the two-level BVH (triangle meshes and volume boxes as separate top levels).

pub mod accel;
pub mod bucky;
pub mod camera;
pub mod colormap;
pub mod default_scene;
pub mod display;
pub mod error;
pub mod figure;
pub mod figure_tables;
pub mod filters;
pub mod first_picture;
pub mod first_picture_molecule;
pub mod gpu_layout;
pub mod info;
pub mod io;
pub mod mesh;
pub mod molecule;
pub mod movie;
pub mod placement;
pub mod precision;
pub mod scene;
pub mod scene_file;
pub mod scene_warnings;
pub mod settings;
pub mod slice;
pub mod synthetic;
pub mod transfer;
pub mod volume;
pub mod volume_ops;

pub use camera::{Camera, Projection, RayBasis};
pub use colormap::{ColorMap, COLOR_LUT_SIZE};
pub use default_scene::default_scene;
pub use display::{ClipBox, ClipPlane, ColorByVolume, Isosurface, SceneClipPlane, VolumeDisplay, MAX_CLIP_PLANES, MAX_SCENE_CLIP_PLANES};
pub use error::{LoadError, LoadErrorKind, SceneError};
pub use filters::{Filter, FilterError, SigmaUnit};
pub use first_picture::{auto_representation, AutoRepresentation};
pub use mesh::{Material, Mesh};
pub use molecule::{Molecule, Representation};
pub use scene::{MeshInstance, MoleculeInstance, Scene, VolumeInstance};
pub use settings::{AoSettings, Light, RenderSettings, SkipWalk};
pub use transfer::{ControlPoint, Preset, TransferFunction};
pub use volume::{PlacementOverride, Volume, VolumeFileFormat, VolumeStats, VoxelData, VoxelType};
pub use volume_ops::Region;
