//! One definition for every struct and constant that the GPU shares with the CPU.
//!
//! [`gpu_struct!`](crate::gpu_struct) declares a `#[repr(C)]` Pod Rust struct and, from the same
//! token list, its WGSL declaration ([`GpuStruct::wgsl`]) and member table
//! ([`GpuStruct::members`]: name, WGSL type, byte offset and size as the Rust compiler laid it
//! out). `vrt-gpu` writes the WGSL declarations of all shared structs and constants into the
//! shaders' generated prelude, so no WGSL struct is written by hand twice; its layout test asks
//! naga's layouter for every member's offset and size in that WGSL and compares them with the
//! Rust table (WGSL aligns a `vec3` to 16 bytes and rounds struct sizes up, Rust does neither,
//! so a field moved on the Rust side shows up there).
//!
//! Field doc comments become WGSL comments; a field's Rust type maps to its WGSL type through
//! [`WgslType`] (`[f32; 3]` is `vec3<f32>`, `[[f32; 4]; 3]` is `array<vec4<f32>, 3>`).

/// One member of a shared struct, as laid out by the Rust compiler.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Member {
    pub name: &'static str,
    pub wgsl_type: &'static str,
    pub offset: usize,
    pub size: usize,
    pub doc: &'static str,
}

/// A Rust type with a WGSL twin of the same size.
pub trait WgslType {
    const WGSL: &'static str;
}

macro_rules! wgsl_types {
    ($($t:ty => $w:literal),* $(,)?) => { $(impl WgslType for $t { const WGSL: &'static str = $w; })* };
}
wgsl_types! {
    f32 => "f32", u32 => "u32", i32 => "i32",
    [f32; 2] => "vec2<f32>", [f32; 3] => "vec3<f32>", [f32; 4] => "vec4<f32>",
    [u32; 2] => "vec2<u32>", [u32; 3] => "vec3<u32>", [u32; 4] => "vec4<u32>",
    [i32; 3] => "vec3<i32>", [i32; 4] => "vec4<i32>",
    [[f32; 4]; 2] => "array<vec4<f32>, 2>", [[f32; 4]; 3] => "array<vec4<f32>, 3>",
}

/// A struct shared with WGSL (implemented by [`gpu_struct!`](crate::gpu_struct)).
pub trait GpuStruct: bytemuck::Pod {
    /// The struct's WGSL name.
    const WGSL_NAME: &'static str;
    /// Doc comment of the struct.
    const DOC: &'static str;
    /// Members in declaration order.
    fn members() -> Vec<Member>;
    /// The WGSL declaration, with the doc comments as `//` comments.
    fn wgsl() -> String {
        let mut s = String::new();
        for line in Self::DOC.lines() {
            s.push_str(&format!("//{line}\n"));
        }
        s.push_str(&format!("// {} bytes (Rust: {})\n", std::mem::size_of::<Self>(), std::any::type_name::<Self>()));
        s.push_str(&format!("struct {} {{\n", Self::WGSL_NAME));
        for m in Self::members() {
            let doc: Vec<&str> = m.doc.lines().map(str::trim).filter(|l| !l.is_empty()).collect();
            if doc.is_empty() {
                s.push_str(&format!("    {}: {},\n", m.name, m.wgsl_type));
            } else {
                s.push_str(&format!("    {}: {}, // {}\n", m.name, m.wgsl_type, doc.join(" ")));
            }
        }
        s.push_str("};\n");
        s
    }
}

/// Declares a struct shared with WGSL: the Rust struct (`#[repr(C)]`, Pod, Zeroable, Clone,
/// Copy, Debug, PartialEq, Default) and its [`GpuStruct`](crate::gpu_layout::GpuStruct) impl.
///
/// ```
/// vrt_core::gpu_struct! {
///     /// A light.
///     pub struct GpuLightExample as "LightExample" {
///         /// Unit direction towards the light.
///         pub direction: [f32; 3],
///         pub intensity: f32,
///     }
/// }
/// use vrt_core::gpu_layout::GpuStruct;
/// assert!(GpuLightExample::wgsl().contains("direction: vec3<f32>, // Unit direction towards the light."));
/// assert_eq!(GpuLightExample::members()[1].offset, 12);
/// ```
#[macro_export]
macro_rules! gpu_struct {
    (
        $(#[doc = $doc:literal])*
        $vis:vis struct $name:ident as $wgsl:literal {
            $( $(#[doc = $fdoc:literal])* $fvis:vis $field:ident : $ty:ty ),* $(,)?
        }
    ) => {
        $(#[doc = $doc])*
        #[repr(C)]
        #[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
        $vis struct $name {
            $( $(#[doc = $fdoc])* $fvis $field: $ty, )*
        }

        impl $crate::gpu_layout::GpuStruct for $name {
            const WGSL_NAME: &'static str = $wgsl;
            const DOC: &'static str = concat!($($doc, "\n",)* "");
            fn members() -> Vec<$crate::gpu_layout::Member> {
                vec![$($crate::gpu_layout::Member {
                    name: stringify!($field),
                    wgsl_type: <$ty as $crate::gpu_layout::WgslType>::WGSL,
                    offset: std::mem::offset_of!($name, $field),
                    size: std::mem::size_of::<$ty>(),
                    doc: concat!($($fdoc, "\n",)* ""),
                }),*]
            }
        }
    };
}

/// A constant shared with WGSL.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ConstValue {
    U32(u32),
    F32(f32),
}

/// A named constant shared with WGSL.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SharedConst {
    pub name: &'static str,
    pub value: ConstValue,
    pub doc: &'static str,
}

impl SharedConst {
    pub const fn u32(name: &'static str, value: u32, doc: &'static str) -> Self {
        Self { name, value: ConstValue::U32(value), doc }
    }
    pub const fn f32(name: &'static str, value: f32, doc: &'static str) -> Self {
        Self { name, value: ConstValue::F32(value), doc }
    }
    /// `const NAME: u32 = 0x..u;` (exact: u32 in hex, f32 through its shortest round-trip decimal).
    pub fn wgsl(&self) -> String {
        let v = match self.value {
            ConstValue::U32(v) => format!("u32 = {v:#x}u"),
            // `{:e}` prints the shortest decimal that reads back to the same f32.
            ConstValue::F32(v) => format!("f32 = {v:e}f"),
        };
        if self.doc.is_empty() {
            format!("const {}: {v};\n", self.name)
        } else {
            format!("const {}: {v}; // {}\n", self.name, self.doc)
        }
    }
}

/// The constants of the BVH layout and traversal that the WGSL traversal uses.
pub fn accel_constants() -> Vec<SharedConst> {
    use crate::accel::*;
    vec![
        SharedConst::u32("STACK_SIZE", TRAVERSAL_STACK_SIZE as u32, "traversal stack entries (vrt_core::accel::TRAVERSAL_STACK_SIZE)"),
        SharedConst::u32("INVALID", INVALID, "no node / no root (vrt_core::accel::INVALID)"),
        SharedConst::f32("NODE_PAD", NODE_PAD, "relative widening of quantised child boxes (vrt_core::accel::NODE_PAD)"),
        SharedConst::f32("RCP_CLAMP", RCP_CLAMP, "direction components below this are clamped before 1/x (vrt_core::accel::RCP_CLAMP)"),
        SharedConst::f32("DET_EPSILON", DET_EPSILON, "triangle determinant threshold (vrt_core::accel::DET_EPSILON)"),
        SharedConst::u32("MOLECULE_INSTANCE", MOLECULE_INSTANCE_FLAG, "Instance.flags bit of molecule instances"),
        SharedConst::u32("PRIM_CYLINDER", PRIM_CYLINDER, "prim_refs bit of cylinders; the other bits index the array"),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    crate::gpu_struct! {
        /// Test struct.
        struct T as "T" {
            /// a vector
            a: [f32; 3],
            b: u32,
            c: [[f32; 4]; 2],
        }
    }

    #[test]
    fn members_follow_the_rust_layout() {
        let m = T::members();
        assert_eq!(m.iter().map(|m| (m.name, m.offset, m.size)).collect::<Vec<_>>(), vec![("a", 0, 12), ("b", 12, 4), ("c", 16, 32)]);
        let w = T::wgsl();
        assert!(w.contains("struct T {\n    a: vec3<f32>, // a vector\n    b: u32,\n    c: array<vec4<f32>, 2>,\n};"), "{w}");
    }

    #[test]
    fn constants_print_exactly() {
        assert_eq!(SharedConst::u32("X", 0x8000_0000, "").wgsl(), "const X: u32 = 0x80000000u;\n");
        let f = SharedConst::f32("Y", 1.0 / 65536.0, "").wgsl();
        let v: f32 = f.trim_start_matches("const Y: f32 = ").trim_end_matches("f;\n").parse().unwrap();
        assert_eq!(v, 1.0 / 65536.0);
        let f = SharedConst::f32("Z", 1e-20, "").wgsl();
        assert_eq!(f, "const Z: f32 = 1e-20f;\n");
    }
}
