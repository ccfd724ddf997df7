//! The layout WGSL gives a struct (size, member offsets; WGSL's alignment rules, computed by
//! naga), so a test can hold a `#[repr(C)]` bytemuck struct to it field by field: a uniform
//! whose Rust and WGSL layouts disagree reads the wrong parameters without any error.
use crate::error::GpuError;

/// A struct as WGSL lays it out.
#[derive(Debug, Clone, PartialEq)]
pub struct WgslStruct {
    pub name: String,
    /// Size in bytes, including the trailing padding (`SizeOf` in the WGSL spec).
    pub size: u32,
    /// Member names and byte offsets, in declaration order.
    pub members: Vec<(String, u32)>,
}

/// The layout of struct `name` in the WGSL `source`.
pub fn wgsl_struct_layout(source: &str, name: &str) -> Result<WgslStruct, GpuError> {
    let error = |reason: String| GpuError::Layout {
        name: name.into(),
        reason,
    };
    let module =
        naga::front::wgsl::parse_str(source).map_err(|e| error(e.emit_to_string(source)))?;
    let ty = module
        .types
        .iter()
        .map(|(_, ty)| ty)
        .find(|ty| ty.name.as_deref() == Some(name))
        .ok_or_else(|| error("not declared in this source".into()))?;
    match &ty.inner {
        naga::TypeInner::Struct { members, span } => Ok(WgslStruct {
            name: name.into(),
            size: *span,
            members: members
                .iter()
                .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
                .collect(),
        }),
        other => Err(error(format!("is not a struct but {other:?}"))),
    }
}

impl WgslStruct {
    /// Errors unless the Rust struct of `size` bytes with `members` (name, offset — from
    /// `std::mem::offset_of!`) has exactly this layout: same members in the same order at the
    /// same offsets, and the same size.
    pub fn check(&self, size: usize, members: &[(&str, usize)]) -> Result<(), GpuError> {
        let rust: Vec<(String, u32)> = members
            .iter()
            .map(|&(n, o)| (n.to_owned(), o as u32))
            .collect();
        if self.size as usize == size && self.members == rust {
            return Ok(());
        }
        Err(GpuError::Layout {
            name: self.name.clone(),
            reason: format!(
                "WGSL has size {} and members {:?}, the Rust struct size {size} and members {rust:?}: make the #[repr(C)] struct list the same fields in the same order (pad to 16 bytes for uniforms)",
                self.size, self.members
            ),
        })
    }
}

/// Checks a `#[repr(C)]` struct against the WGSL struct of the same name in `source`:
/// `check_wgsl_layout!(source, MergeParams { width, height, k })` (all fields, in order).
#[macro_export]
macro_rules! check_wgsl_layout {
    ($source:expr, $ty:ident { $($field:ident),* $(,)? }) => {
        $crate::wgsl_struct_layout($source, stringify!($ty)).and_then(|wgsl| {
            wgsl.check(
                ::std::mem::size_of::<$ty>(),
                &[$((stringify!($field), ::std::mem::offset_of!($ty, $field))),*],
            )
        })
    };
}

#[cfg(test)]
mod tests {
    use super::*;
    use bytemuck::{Pod, Zeroable};

    const SOURCE: &str = "
        struct Params { width: u32, height: u32, lambda: f32, count: u32, }
        struct Padded { a: vec3<f32>, b: f32, c: vec2<u32>, }
        @group(0) @binding(0) var<uniform> params: Params;
        @group(0) @binding(1) var<uniform> padded: Padded;
        @compute @workgroup_size(1) fn main() { _ = params.width + padded.c.x; }
    ";

    #[repr(C)]
    #[derive(Clone, Copy, Pod, Zeroable)]
    struct Params {
        width: u32,
        height: u32,
        lambda: f32,
        count: u32,
    }

    #[repr(C)]
    #[derive(Clone, Copy, Pod, Zeroable)]
    struct Padded {
        a: [f32; 3],
        b: f32,
        c: [u32; 2],
        _pad: [u32; 2],
    }

    #[test]
    fn a_matching_struct_passes_and_offsets_follow_wgsl_alignment() {
        assert_eq!(
            check_wgsl_layout!(
                SOURCE,
                Params {
                    width,
                    height,
                    lambda,
                    count
                }
            ),
            Ok(())
        );
        let padded = wgsl_struct_layout(SOURCE, "Padded").unwrap();
        // vec3 aligns to 16, vec2<u32> to 8; the struct rounds up to its 16-byte alignment.
        assert_eq!(
            padded.members,
            vec![("a".into(), 0), ("b".into(), 12), ("c".into(), 16)]
        );
        assert_eq!(padded.size, 32);
        assert_eq!(std::mem::size_of::<Padded>(), 32);
    }

    #[test]
    fn a_reordered_or_missing_field_is_an_error_naming_the_struct() {
        let err = wgsl_struct_layout(SOURCE, "Params")
            .unwrap()
            .check(12, &[("width", 0), ("height", 4), ("lambda", 8)])
            .unwrap_err();
        assert!(
            err.to_string()
                .starts_with("WGSL struct `Params`: WGSL has size 16"),
            "{err}"
        );
        let err = wgsl_struct_layout(SOURCE, "Nope").unwrap_err();
        assert_eq!(
            err.to_string(),
            "WGSL struct `Nope`: not declared in this source"
        );
    }
}
