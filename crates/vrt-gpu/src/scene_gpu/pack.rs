//! The scene's read-only tables packed into two storage bindings, so that every pipeline fits
//! WebGPU's default of 8 storage buffers per shader stage (see [`super::budget`]).
//!
//! Each table (a [`Part`]: BVH nodes, triangles, materials, LUTs, pages, ...) lives in one
//! of two `array<vec4<u32>>` bindings ([`Packed`]): `scene_geometry` (what grows with meshes
//! and molecules) and `scene_tables` (instances, materials, lights and what grows with
//! volumes). A part starts on a storage-offset boundary (so a pass can bind it alone, as the
//! macrocell pass does), holds at least one (zeroed) element like a buffer of its own did, and
//! its first row (or word, for `u32` parts) is `frame.<part>_base`. The shaders read a part
//! only through its generated accessor (`material_at(i) -> Material`, `lut_at(i) -> vec4<f32>`,
//! `page_at(i) -> u32`, ...; [`wgsl`]), which decodes the struct from its rows with bitcasts
//! (exact: the same bits as the typed array held). Writes go through a [`Slot`] (the part's
//! range of the packed buffer).

use vrt_core::gpu_layout::{GpuStruct, Member};

use crate::error::GpuError;
use crate::layout::{GpuFrame, GpuLight, GpuMaterial, GpuVolumeInfo};

/// One of the two packed bindings.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Packed {
    Geometry,
    Tables,
}

impl Packed {
    pub const ALL: [Packed; 2] = [Packed::Geometry, Packed::Tables];
    /// The WGSL variable (in `SCENE_BINDINGS`).
    pub fn wgsl_name(self) -> &'static str {
        match self {
            Packed::Geometry => "scene_geometry",
            Packed::Tables => "scene_tables",
        }
    }
    fn advice(self) -> &'static str {
        match self {
            Packed::Geometry => "use a smaller mesh or molecule (or a coarser representation), or fewer instances",
            Packed::Tables => "use fewer or smaller volumes (or bricked storage with larger bricks), or fewer instances",
        }
    }
}

/// What one element of a part is in WGSL.
#[derive(Clone, Copy)]
enum Element {
    /// A `vec4<u32>` row.
    Row,
    /// A `vec4<f32>` (bitcast from its row).
    F4,
    /// A `u32` (four to a row).
    Word,
    /// A shared struct of `bytes / 16` rows, decoded member by member.
    Record { name: &'static str, bytes: usize, members: fn() -> Vec<Member> },
}

fn record<T: GpuStruct>() -> Element {
    Element::Record { name: T::WGSL_NAME, bytes: std::mem::size_of::<T>(), members: T::members }
}

/// A scene table inside a packed binding.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Part {
    Nodes,
    TriAttrs,
    Triangles,
    Spheres,
    Cylinders,
    PrimRefs,
    SurfaceInstances,
    VolumeInstances,
    Materials,
    Lights,
    Volumes,
    Isos,
    Luts,
    Clips,
    PreintSums,
    Macrocells,
    Pages,
}

impl Part {
    /// Every part, in packing order.
    pub const ALL: [Part; 17] = [
        Part::Nodes,
        Part::TriAttrs,
        Part::Triangles,
        Part::Spheres,
        Part::Cylinders,
        Part::PrimRefs,
        Part::SurfaceInstances,
        Part::VolumeInstances,
        Part::Materials,
        Part::Lights,
        Part::Volumes,
        Part::Isos,
        Part::Luts,
        Part::Clips,
        Part::PreintSums,
        Part::Macrocells,
        Part::Pages,
    ];

    /// (the table's name as the shaders knew it, accessor, packed binding, what it holds).
    fn info(self) -> (&'static str, &'static str, Packed, &'static str) {
        use Packed::*;
        match self {
            Part::Nodes => ("nodes", "node_row", Geometry, "obvhs CwBvhNode, 5 rows each: every BLAS, then the mesh, volume and molecule TLAS"),
            Part::TriAttrs => ("tri_attrs", "tri_attr_at", Geometry, "per triangle: oct-encoded vertex normals n0, n1, n2; material"),
            Part::Triangles => ("triangles", "triangle_at", Geometry, "object-space triangles in BLAS primitive order"),
            Part::Spheres => ("spheres", "sphere_at", Geometry, "molecule spheres, each BLAS's block in its primitive order"),
            Part::Cylinders => ("cylinders", "cylinder_at", Geometry, "molecule cylinders"),
            Part::PrimRefs => ("prim_refs", "prim_ref_at", Geometry, "molecule BLAS leaves: PRIM_CYLINDER | index, or a sphere index"),
            Part::SurfaceInstances => ("surface_instances", "surface_instance_at", Tables, "mesh instances, then molecule instances (TLAS order)"),
            Part::VolumeInstances => ("volume_instances", "volume_instance_at", Tables, "volume boxes in volume-TLAS order"),
            Part::Materials => ("materials", "material_at", Tables, "mesh materials, overrides, molecule representations, isosurfaces"),
            Part::Lights => ("lights", "light_at", Tables, "the scene's lights"),
            Part::Volumes => ("volumes", "volume_at", Tables, "one per scene volume instance"),
            Part::Isos => ("isos", "iso_at", Tables, "isosurfaces of every volume instance (VolumeInfo.iso_first)"),
            Part::Luts => ("luts", "lut_at", Tables, "transfer-function LUTs (rgb, extinction per reference length), then colour-map LUTs"),
            Part::Clips => ("clips", "clip_at", Tables, "clipping half-spaces n.x + d >= 0 (world): the scene planes, then VolumeInfo.clip_first"),
            Part::PreintSums => ("preint_sums", "preint_sum_at", Tables, "pre-integration prefix sums per transfer-function LUT entry"),
            Part::Macrocells => ("macrocells", "macrocell_at", Tables, "per macrocell: the largest extinction in its value range (f32 bits, 0 = empty)"),
            Part::Pages => ("pages", "page_at", Tables, "page tables of bricked volumes (VolumeInfo.page_first)"),
        }
    }
    /// The name the table had as a binding of its own (`materials`).
    pub fn name(self) -> &'static str {
        self.info().0
    }
    /// Its WGSL accessor (`material_at`).
    pub fn accessor(self) -> &'static str {
        self.info().1
    }
    pub fn packed(self) -> Packed {
        self.info().2
    }
    /// The `Frame` member holding its first row (word for `u32` parts).
    pub fn base_member(self) -> String {
        format!("{}_base", self.accessor().trim_end_matches("_at").trim_end_matches("_row"))
    }
    fn element(self) -> Element {
        use vrt_core::accel::{GpuCylinder, GpuInstance, GpuSphere, GpuTriangle};
        match self {
            Part::Nodes | Part::TriAttrs => Element::Row,
            Part::Triangles => record::<GpuTriangle>(),
            Part::Spheres => record::<GpuSphere>(),
            Part::Cylinders => record::<GpuCylinder>(),
            Part::PrimRefs | Part::Macrocells | Part::Pages => Element::Word,
            Part::SurfaceInstances | Part::VolumeInstances => record::<GpuInstance>(),
            Part::Materials => record::<GpuMaterial>(),
            Part::Lights => record::<GpuLight>(),
            Part::Volumes => record::<GpuVolumeInfo>(),
            Part::Isos => record::<crate::layout::GpuIsoLevel>(),
            Part::Luts | Part::Clips | Part::PreintSums => Element::F4,
        }
    }
    /// Bytes of one element.
    pub fn element_bytes(self) -> u64 {
        match self.element() {
            Element::Row | Element::F4 => 16,
            Element::Word => 4,
            Element::Record { bytes, .. } => bytes as u64,
        }
    }
}

/// Where one part lies in its packed buffer (bytes).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Range {
    pub offset: u64,
    pub size: u64,
}

/// Every part's range and each packed buffer's size: decided from the element counts before
/// anything is uploaded.
#[derive(Clone, Debug)]
pub struct PackLayout {
    ranges: Vec<(Part, Range)>,
    /// Bytes of `scene_geometry`, `scene_tables`.
    pub sizes: [u64; 2],
}

impl PackLayout {
    /// The layout of parts of `counts` elements (every part once), each part's start aligned to
    /// `align` bytes (the adapter's storage-offset alignment) and holding at least one element.
    pub fn new(counts: &[(Part, usize)], align: u64) -> Self {
        let align = align.max(16);
        let mut sizes = [0u64; 2];
        let mut ranges = Vec::with_capacity(Part::ALL.len());
        for p in Part::ALL {
            let n = counts.iter().find(|c| c.0 == p).map_or(0, |c| c.1) as u64;
            let k = Packed::ALL.iter().position(|&b| b == p.packed()).expect("two bindings");
            let offset = sizes[k].div_ceil(align) * align;
            let size = (n.max(1) * p.element_bytes()).div_ceil(16) * 16;
            ranges.push((p, Range { offset, size }));
            sizes[k] = offset + size;
        }
        Self { ranges, sizes }
    }

    pub fn range(&self, part: Part) -> Range {
        self.ranges.iter().find(|r| r.0 == part).expect("every part is laid out").1
    }

    /// The first row (word, for `u32` parts) of every part, as the `Frame` block carries them.
    pub fn bases(&self) -> Vec<(Part, u32)> {
        self.ranges
            .iter()
            .map(|&(p, r)| {
                let unit = if matches!(p.element(), Element::Word) { 4 } else { 16 };
                (p, (r.offset / unit) as u32)
            })
            .collect()
    }

    /// Writes the bases into `frame`'s `*_base` members.
    pub fn set_bases(&self, frame: &mut GpuFrame) {
        let members = GpuFrame::members();
        let words: &mut [u32] = bytemuck::cast_slice_mut(std::slice::from_mut(frame));
        for (p, base) in self.bases() {
            let name = p.base_member();
            let m = members.iter().find(|m| m.name == name).expect("Frame has a base member per part (tests/gpu_layout.rs)");
            words[m.offset / 4] = base;
        }
    }

    /// Refuses a packed buffer larger than the device binds (`max_storage_buffer_binding_size`,
    /// 128 MiB by default on the web) or creates (`max_buffer_size`), naming its parts' sizes.
    pub fn check(&self, max_binding: u64, max_buffer: u64) -> Result<(), GpuError> {
        for (k, b) in Packed::ALL.into_iter().enumerate() {
            let limit = max_binding.min(max_buffer);
            if self.sizes[k] <= limit {
                continue;
            }
            let mut parts: Vec<(Part, u64)> = self.ranges.iter().filter(|r| r.0.packed() == b).map(|r| (r.0, r.1.size)).collect();
            parts.sort_by_key(|p| std::cmp::Reverse(p.1));
            let list: Vec<String> = parts.iter().take(4).map(|(p, s)| format!("{} {}", p.name(), vrt_core::io::human_bytes(*s))).collect();
            return Err(GpuError::Limits(format!(
                "the scene's {} binding needs {} ({}), above this GPU's {} per storage binding: {}",
                b.wgsl_name(),
                vrt_core::io::human_bytes(self.sizes[k]),
                list.join(", "),
                vrt_core::io::human_bytes(limit),
                b.advice()
            )));
        }
        Ok(())
    }
}

/// A part's range of a packed buffer: where its owner writes, and what a pass binds when it
/// needs the part alone.
#[derive(Clone, Debug)]
pub struct Slot {
    pub buffer: wgpu::Buffer,
    pub offset: u64,
    pub size: u64,
}

impl Slot {
    pub fn new(buffer: &wgpu::Buffer, range: Range) -> Self {
        Self { buffer: buffer.clone(), offset: range.offset, size: range.size }
    }
    /// A whole buffer as a slot.
    pub fn whole(buffer: &wgpu::Buffer) -> Self {
        Self { buffer: buffer.clone(), offset: 0, size: buffer.size() }
    }
    /// Queues `bytes` at byte `at` of the part.
    pub fn write(&self, queue: &wgpu::Queue, at: u64, bytes: &[u8]) {
        assert!(at + bytes.len() as u64 <= self.size, "a write past its part: {at} + {} > {}", bytes.len(), self.size);
        if !bytes.is_empty() {
            queue.write_buffer(&self.buffer, self.offset + at, bytes);
        }
    }
    pub fn binding(&self) -> wgpu::BindingResource<'_> {
        wgpu::BindingResource::Buffer(wgpu::BufferBinding { buffer: &self.buffer, offset: self.offset, size: std::num::NonZeroU64::new(self.size) })
    }
    /// Reads the part back (tests).
    pub fn read(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<Vec<u8>, GpuError> {
        crate::util::read_buffer_range(device, queue, &self.buffer, self.offset, self.size, false)
    }
}

/// The packed buffers of a prepared scene.
pub struct ScenePack {
    pub layout: PackLayout,
    /// `scene_geometry`, `scene_tables`.
    pub buffers: [wgpu::Buffer; 2],
}

impl ScenePack {
    /// Checks `layout` against `device`'s limits and creates its (zeroed) buffers.
    pub fn new(device: &wgpu::Device, layout: PackLayout) -> Result<Self, GpuError> {
        let l = device.limits();
        layout.check(l.max_storage_buffer_binding_size, l.max_buffer_size)?;
        let buffers = [0, 1].map(|k| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(Packed::ALL[k].wgsl_name()),
                size: layout.sizes[k].max(16),
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            })
        });
        Ok(Self { layout, buffers })
    }
    pub fn slot(&self, part: Part) -> Slot {
        let k = Packed::ALL.iter().position(|&b| b == part.packed()).expect("two bindings");
        Slot::new(&self.buffers[k], self.layout.range(part))
    }
    pub fn buffer(&self, b: Packed) -> &wgpu::Buffer {
        &self.buffers[Packed::ALL.iter().position(|&x| x == b).expect("two bindings")]
    }
}

/// The WGSL of one member of a record decoded from rows `r0`, `r1`, ... (its byte offset in
/// the struct: WGSL's alignment keeps a vector inside one row).
fn member_expr(m: &Member) -> String {
    const C: [&str; 4] = ["x", "y", "z", "w"];
    let (row, col) = (m.offset / 16, (m.offset % 16) / 4);
    let swz = |n: usize| C[col..col + n].concat();
    let t = m.wgsl_type;
    if let Some(inner) = t.strip_prefix("array<vec4<f32>, ").and_then(|s| s.strip_suffix('>')) {
        let n: usize = inner.trim().parse().expect("array length");
        let rows: Vec<String> = (0..n).map(|k| format!("bitcast<vec4<f32>>(r{})", row + k)).collect();
        return format!("{t}({})", rows.join(", "));
    }
    let (n, scalar) = match t {
        "u32" | "f32" | "i32" => (1, t),
        _ => {
            let n: usize = t[3..4].parse().expect("vecN");
            (n, &t[5..8])
        }
    };
    let raw = format!("r{row}.{}", swz(n));
    if scalar == "u32" {
        raw
    } else {
        format!("bitcast<{t}>({raw})")
    }
}

/// The accessor functions of every part (the generated `gen/scene_bindings.wgsl` appends them
/// to the declarations).
pub fn wgsl() -> String {
    let mut s = String::from("\n// Accessors of the packed scene tables (crates/vrt-gpu/src/scene_gpu/pack.rs).\n");
    for p in Part::ALL {
        let (name, acc, packed, doc) = p.info();
        let (arr, base) = (packed.wgsl_name(), p.base_member());
        s.push_str(&format!("// {name}: {doc}\n"));
        match p.element() {
            Element::Row => s.push_str(&format!("fn {acc}(i: u32) -> vec4<u32> {{\n    return {arr}[frame.{base} + i];\n}}\n")),
            Element::F4 => s.push_str(&format!("fn {acc}(i: u32) -> vec4<f32> {{\n    return bitcast<vec4<f32>>({arr}[frame.{base} + i]);\n}}\n")),
            Element::Word => s.push_str(&format!("fn {acc}(i: u32) -> u32 {{\n    let w = frame.{base} + i;\n    return {arr}[w >> 2u][w & 3u];\n}}\n")),
            Element::Record { name: ty, bytes, members } => {
                let rows = bytes / 16;
                s.push_str(&format!("fn {acc}(i: u32) -> {ty} {{\n    let b = frame.{base} + i * {rows}u;\n"));
                for r in 0..rows {
                    s.push_str(&format!("    let r{r} = {arr}[b + {r}u];\n"));
                }
                let fields: Vec<String> = members().iter().map(member_expr).collect();
                s.push_str(&format!("    return {ty}({});\n}}\n", fields.join(", ")));
            }
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parts_align_and_hold_one_element_at_least() {
        let l = PackLayout::new(&[(Part::Nodes, 3 * 5), (Part::Luts, 10), (Part::Pages, 5)], 256);
        let nodes = l.range(Part::Nodes);
        assert_eq!((nodes.offset, nodes.size), (0, 3 * 80), "three nodes of five rows");
        let tri = l.range(Part::TriAttrs);
        assert_eq!((tri.offset, tri.size), (256, 16), "an empty part keeps one element");
        for p in Part::ALL {
            assert_eq!(l.range(p).offset % 256, 0, "{p:?}");
        }
        let pages = l.range(Part::Pages);
        assert_eq!(pages.size, 32, "5 words round up to two rows");
        assert_eq!(l.sizes[1], pages.offset + pages.size);
        let base = l.bases().into_iter().find(|b| b.0 == Part::Pages).unwrap().1;
        assert_eq!(base as u64 * 4, pages.offset, "word parts count their base in words");
    }

    #[test]
    fn too_large_a_binding_is_refused_with_its_parts() {
        let l = PackLayout::new(&[(Part::Triangles, 3_000_000)], 256);
        let e = l.check(128 << 20, u64::MAX).unwrap_err().to_string();
        assert!(e.contains("scene_geometry") && e.contains("triangles") && e.contains("128"), "{e}");
        assert!(l.check(1 << 30, u64::MAX).is_ok());
    }

    #[test]
    fn every_record_is_whole_rows() {
        for p in Part::ALL {
            assert_eq!(p.element_bytes() % 4, 0);
            if let Element::Record { name, bytes, .. } = p.element() {
                assert_eq!(bytes % 16, 0, "{name} is {bytes} bytes: pack it to whole rows");
            }
        }
    }
}
