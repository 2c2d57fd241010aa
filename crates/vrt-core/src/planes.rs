//! Planes: a volume representation showing slices of a volume placed in 3D with the other objects
//! (ChimeraX's "image" style orthoplanes; issue 29 item 1).
//!
//! A set of planes belongs to one volume instance: up to three axis-aligned planes (the grid's x,
//! y and z planes through a voxel position) and any number of arbitrary planes (a world point and
//! normal). Each plane is geometry the surface BVH already handles: the polygon where the plane
//! cuts the volume's box, as a triangle fan in the box's unit space, placed by the volume's
//! unit-to-world transform ([`add`] appends the meshes and instances to the scene and records them
//! in [`Scene::planes`]). The renderer gives these triangles a material "textured from volume
//! instance k": at the hit point it reads the volume (trilinear, f32 weights) and shows that value
//! through a colour map, unlit, with the planes' opacity. So the planes are depth-correct with
//! meshes, molecules, isosurfaces and DVR, translucent with `opacity` < 1, cast shadows, and are
//! clipped by scene clipping planes like every other surface.
//!
//! Thick slabs: `slab` samples one voxel apart along the plane's normal, centred on it, combined
//! by their maximum or mean.

use glam::{Mat4, Vec3};
use serde::{Deserialize, Serialize};

use crate::slice::SlabMode;
use crate::{ColorMap, Material, Mesh, MeshInstance, Scene, Volume};

/// Most samples in a slab.
pub const MAX_SLAB: u32 = 255;

/// An arbitrary plane: a world point on it and its normal.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlaneSpec {
    pub point: [f32; 3],
    pub normal: [f32; 3],
}

/// How plane values become colours.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PlaneColor {
    /// `colormap` over `range` (a grey window with the grey map).
    #[default]
    Map,
    /// The instance's transfer function's colours (its opacity is not applied).
    Transfer,
}

/// The planes of one volume instance.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Planes {
    /// Axis-aligned planes: any of the letters x, y, z (grid axes), e.g. "xyz" for orthoplanes.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub axes: String,
    /// Where the axis planes lie, in voxel index coordinates (x plane at `position[0]`, ...);
    /// default: the grid's centre.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position: Option<[f32; 3]>,
    /// Arbitrary planes (world point and normal).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub planes: Vec<PlaneSpec>,
    /// Colour source: a colour map over `range` (default) or the transfer function's colours.
    #[serde(default)]
    pub color: PlaneColor,
    /// Colour map (default grey).
    #[serde(default = "grey")]
    pub colormap: ColorMap,
    /// Value range mapped to the colour map's ends (data units); default: the volume's minimum
    /// and maximum.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range: Option<[f32; 2]>,
    /// Samples of a thick slab along the normal, one voxel apart (1: the plane alone).
    #[serde(default = "one_u32")]
    pub slab: u32,
    /// How the slab's samples combine.
    #[serde(default = "slab_max", with = "slab_mode_serde")]
    pub slab_mode: SlabMode,
    /// Opacity of the planes (1: opaque).
    #[serde(default = "one_f32")]
    pub opacity: f32,
}

fn grey() -> ColorMap {
    ColorMap::Grey
}
fn one_u32() -> u32 {
    1
}
fn one_f32() -> f32 {
    1.0
}
fn slab_max() -> SlabMode {
    SlabMode::Max
}

mod slab_mode_serde {
    use crate::slice::SlabMode;
    use serde::{Deserialize, Deserializer, Serializer};
    pub fn serialize<S: Serializer>(m: &SlabMode, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(match m {
            SlabMode::Max => "max",
            SlabMode::Mean => "mean",
        })
    }
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<SlabMode, D::Error> {
        let s = String::deserialize(d)?;
        super::parse_slab_mode(&s).map_err(serde::de::Error::custom)
    }
}

/// "max" or "mean".
pub fn parse_slab_mode(s: &str) -> Result<SlabMode, String> {
    match s.trim().to_ascii_lowercase().as_str() {
        "max" => Ok(SlabMode::Max),
        "mean" | "average" => Ok(SlabMode::Mean),
        o => Err(format!("unknown slab mode {o:?} (expected max or mean)")),
    }
}

impl Default for Planes {
    fn default() -> Self {
        Self {
            axes: String::new(),
            position: None,
            planes: Vec::new(),
            color: PlaneColor::Map,
            colormap: ColorMap::Grey,
            range: None,
            slab: 1,
            slab_mode: SlabMode::Max,
            opacity: 1.0,
        }
    }
}

/// The planes of a volume instance as placed in a scene: the meshes and mesh instances that
/// [`add`] made for them.
#[derive(Clone, Debug, PartialEq)]
pub struct VolumePlanes {
    pub volume_instance: usize,
    pub planes: Planes,
    /// Per plane (axis planes in x, y, z order, then the arbitrary ones): its mesh instance.
    pub mesh_instances: Vec<usize>,
    /// The unit-space step of one slab sample (along the plane's normal), per mesh instance.
    pub slab_steps: Vec<Vec3>,
}

/// Why planes cannot be made.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum PlaneError {
    #[error("planes: volume instance {instance} does not exist (the scene has {count})")]
    NoInstance { instance: usize, count: usize },
    #[error("planes: axes {0:?} may hold only the letters x, y and z, each once")]
    BadAxes(String),
    #[error("planes: {0}")]
    Invalid(String),
}

impl Planes {
    /// Axis planes along the letters of `axes` at the grid's centre, grey over the data range.
    pub fn axes(axes: &str) -> Self {
        Self { axes: axes.to_string(), ..Default::default() }
    }

    /// The grid axes of `axes`, in x, y, z order.
    pub fn axis_list(&self) -> Result<Vec<usize>, PlaneError> {
        let mut seen = [false; 3];
        for c in self.axes.chars().filter(|c| !c.is_whitespace() && *c != ',') {
            let a = match c.to_ascii_lowercase() {
                'x' => 0,
                'y' => 1,
                'z' => 2,
                _ => return Err(PlaneError::BadAxes(self.axes.clone())),
            };
            if seen[a] {
                return Err(PlaneError::BadAxes(self.axes.clone()));
            }
            seen[a] = true;
        }
        Ok((0..3).filter(|&a| seen[a]).collect())
    }

    pub fn validate(&self) -> Result<(), PlaneError> {
        self.axis_list()?;
        let bad = |m: String| Err(PlaneError::Invalid(m));
        if let Some(p) = self.position {
            if !p.iter().all(|x| x.is_finite()) {
                return bad(format!("position {p:?} must be finite"));
            }
        }
        for p in &self.planes {
            let n = Vec3::from(p.normal);
            if !(p.point.iter().all(|x| x.is_finite()) && n.is_finite() && n.length() > 1e-12) {
                return bad(format!("plane (point {:?}, normal {:?}) needs a finite point and a finite, non-zero normal", p.point, p.normal));
            }
        }
        if let Some([lo, hi]) = self.range {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return bad(format!("range [{lo}, {hi}] needs finite low < high"));
            }
        }
        if !(1..=MAX_SLAB).contains(&self.slab) {
            return bad(format!("slab {} must be in 1..={MAX_SLAB} samples", self.slab));
        }
        if !(self.opacity.is_finite() && (0.0..=1.0).contains(&self.opacity)) {
            return bad(format!("opacity {} must be in [0, 1]", self.opacity));
        }
        Ok(())
    }

    /// The value range shown (data units).
    pub fn value_range(&self, v: &Volume) -> [f32; 2] {
        self.range.unwrap_or([v.stats.min, v.stats.max.max(v.stats.min + f32::EPSILON.max(v.stats.min.abs() * 1e-6))])
    }
}

/// The polygon where the plane through `p0` with normal `n` cuts the unit cube, in order around
/// it (empty when it misses the cube or only touches an edge or corner).
pub fn cube_section(p0: Vec3, n: Vec3) -> Vec<Vec3> {
    let n = n.normalize();
    let corner = |i: usize| Vec3::new((i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32);
    let mut pts: Vec<Vec3> = Vec::new();
    let push = |p: Vec3, pts: &mut Vec<Vec3>| {
        if !pts.iter().any(|q| q.distance_squared(p) < 1e-12) {
            pts.push(p);
        }
    };
    for i in 0..8 {
        for bit in [1, 2, 4] {
            let j = i | bit;
            if j == i {
                continue;
            }
            let (a, b) = (corner(i), corner(j));
            let (da, db) = (n.dot(a - p0), n.dot(b - p0));
            if da.abs() < 1e-7 {
                push(a, &mut pts);
            }
            if db.abs() < 1e-7 {
                push(b, &mut pts);
            }
            if (da < -1e-7 && db > 1e-7) || (da > 1e-7 && db < -1e-7) {
                push(a + (b - a) * (da / (da - db)), &mut pts);
            }
        }
    }
    if pts.len() < 3 {
        return Vec::new();
    }
    let c = pts.iter().copied().sum::<Vec3>() / pts.len() as f32;
    let e1 = n.any_orthonormal_vector();
    let e2 = n.cross(e1);
    pts.sort_by(|p, q| {
        let ap = (p - c).dot(e2).atan2((p - c).dot(e1));
        let aq = (q - c).dot(e2).atan2((q - c).dot(e1));
        ap.total_cmp(&aq)
    });
    pts
}

/// A triangle fan over a convex polygon (unit space), one material.
fn fan_mesh(name: String, poly: Vec<Vec3>, opacity: f32) -> Mesh {
    let indices = (1..poly.len().saturating_sub(1) as u32).map(|i| [0, i, i + 1]).collect();
    Mesh::from_triangles(name, poly, indices, Material { diffuse: [1.0; 3], specular: [0.0; 3], shininess: 1.0, opacity, ..Default::default() })
}

/// The unit-space planes of `planes` for volume `v` placed by `to_world` (instance transform):
/// per plane its polygon and the unit-space step of one slab sample along its normal.
pub fn sections(v: &Volume, to_world: Mat4, planes: &Planes) -> Result<Vec<(Vec<Vec3>, Vec3)>, PlaneError> {
    planes.validate()?;
    let dims = Vec3::new(v.dims[0] as f32, v.dims[1] as f32, v.dims[2] as f32);
    let centre = (dims - 1.0) * 0.5;
    let pos = planes.position.map_or(centre, Vec3::from);
    let mut out = Vec::new();
    for a in planes.axis_list()? {
        let mut p0 = Vec3::splat(0.5);
        p0[a] = (pos[a] + 0.5) / dims[a];
        let n = Vec3::AXES[a];
        out.push((cube_section(p0, n), n / dims[a]));
    }
    let unit_to_world = to_world * v.unit_to_world();
    let world_to_unit = unit_to_world.inverse();
    let vs = v.voxel_size();
    let step_world = vs.min_element() * to_world.transform_vector3(Vec3::X).length().max(f32::MIN_POSITIVE);
    for p in &planes.planes {
        let p0 = world_to_unit.transform_point3(Vec3::from(p.point));
        let nw = Vec3::from(p.normal).normalize();
        // Normals transform by the inverse transpose.
        let n = unit_to_world.transpose().transform_vector3(nw);
        out.push((cube_section(p0, n), world_to_unit.transform_vector3(nw * step_world)));
    }
    Ok(out)
}

/// Adds the planes of volume instance `k` to `scene`: one mesh and mesh instance per plane,
/// recorded in [`Scene::planes`] (replacing any planes `k` had). Returns their index there.
pub fn add(scene: &mut Scene, k: usize, planes: Planes) -> Result<usize, PlaneError> {
    remove(scene, k);
    let count = scene.volume_instances.len();
    let vi = scene.volume_instances.get(k).ok_or(PlaneError::NoInstance { instance: k, count })?;
    let v = &scene.volumes[vi.volume];
    let secs = sections(v, vi.transform, &planes)?;
    let transform = vi.transform * v.unit_to_world();
    let (visible, name) = (vi.visible, v.name.clone());
    let mut mesh_instances = Vec::new();
    let mut slab_steps = Vec::new();
    for (i, (poly, step)) in secs.into_iter().enumerate() {
        scene.meshes.push(fan_mesh(format!("{name} plane {i}"), poly, planes.opacity));
        scene.mesh_instances.push(MeshInstance { mesh: scene.meshes.len() - 1, transform, material_override: None, visible });
        mesh_instances.push(scene.mesh_instances.len() - 1);
        slab_steps.push(step);
    }
    scene.planes.push(VolumePlanes { volume_instance: k, planes, mesh_instances, slab_steps });
    Ok(scene.planes.len() - 1)
}

/// Removes the planes of volume instance `k` (their meshes and mesh instances too; the indices
/// of later meshes and mesh instances shift down).
pub fn remove(scene: &mut Scene, k: usize) {
    while let Some(i) = scene.planes.iter().position(|p| p.volume_instance == k) {
        let vp = scene.planes.remove(i);
        let mut gone: Vec<usize> = vp.mesh_instances.clone();
        gone.sort_unstable();
        for &mi in gone.iter().rev() {
            let mesh = scene.mesh_instances.remove(mi).mesh;
            scene.meshes.remove(mesh);
            for m in &mut scene.mesh_instances {
                if m.mesh > mesh {
                    m.mesh -= 1;
                }
            }
            for p in &mut scene.planes {
                for x in &mut p.mesh_instances {
                    if *x > mi {
                        *x -= 1;
                    }
                }
            }
        }
    }
}

/// Whether mesh instance `mi` draws planes (scene files save planes as the `planes` key of their
/// volume, not as meshes).
pub fn is_plane_instance(scene: &Scene, mi: usize) -> bool {
    scene.planes.iter().any(|p| p.mesh_instances.contains(&mi))
}
