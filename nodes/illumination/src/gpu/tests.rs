//! The shader's structs and constants against this module's.
use super::*;
use arlight_gpu::check_wgsl_layout;

#[test]
fn param_structs_match_their_wgsl_structs() {
    let source = transfer_wgsl();
    let params = check_wgsl_layout!(
        &source,
        TransferParams {
            width,
            height,
            grid_width,
            grid_height,
            stride,
            directions,
            views,
            visibility,
            sample_radius,
            bias,
            chi,
            listed,
            missing,
            _pad0,
            _pad1,
            _pad2,
        }
    );
    assert_eq!(params, Ok(()));
    let view = check_wgsl_layout!(
        &source,
        View {
            view_from_world,
            world_from_view,
            projection,
            width,
            height,
            offset,
            scale,
            centre,
        }
    );
    assert_eq!(view, Ok(()));
}

#[test]
fn shader_constants_are_the_rust_ones() {
    assert_eq!(COEFFS, 16, "transfer.wgsl holds T as four vec4 (struct Sh)");
    assert_eq!(ORTHOGRAPHIC, 1);
    assert_eq!(
        crate::directions::BLOCK,
        2,
        "transfer.wgsl indexes 2×2 offset blocks"
    );
}
