//! The input checks the illumination stage and the compositor share: both shade Gr through the
//! radiance transfer, so both need Gr as the camera's perspective buffer with its colour Ic,
//! valid intrinsics, and auxiliary buffers whose parts agree. One check, one error type, so the
//! two stages cannot drift apart in what they accept or how they say it.
use crate::camera::IntrinsicsError;
use crate::gbuffer::GBufferError;
use crate::{ColorImage, GBuffer, Intrinsics, Projection};

/// Why a Gr and its auxiliary buffers cannot be shaded.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ShadingInputError {
    #[error("Gr: {0}")]
    Gr(#[source] GBufferError),
    #[error("Gr `{view}` must be the camera's perspective buffer, not an orthographic one")]
    NotPerspective { view: String },
    /// `needs` says what the stage uses Ic for.
    #[error("Gr `{view}` carries no color image Ic: {needs}")]
    NoColor { view: String, needs: &'static str },
    #[error("camera intrinsics of Gr: {0}")]
    Intrinsics(#[from] IntrinsicsError),
    #[error("auxiliary buffer #{index} (`{view}`): {source}")]
    Aux {
        index: usize,
        view: String,
        source: GBufferError,
    },
}

/// Gr's intrinsics and colour when Gr and `aux` can be shaded; `needs` completes the error for a
/// Gr without colour (what the stage uses Ic for).
pub fn check_shading_inputs<'a>(
    gr: &'a GBuffer,
    aux: &[GBuffer],
    needs: &'static str,
) -> Result<(Intrinsics, &'a ColorImage), ShadingInputError> {
    let Projection::Perspective(k) = gr.projection else {
        return Err(ShadingInputError::NotPerspective {
            view: gr.view.clone(),
        });
    };
    k.validate()?;
    gr.validate().map_err(ShadingInputError::Gr)?;
    let Some(color) = &gr.color else {
        return Err(ShadingInputError::NoColor {
            view: gr.view.clone(),
            needs,
        });
    };
    for (index, a) in aux.iter().enumerate() {
        a.validate().map_err(|source| ShadingInputError::Aux {
            index,
            view: a.view.clone(),
            source,
        })?;
    }
    Ok((k, color))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Image, Se3};
    use glam::{Vec2, Vec3};

    fn buffer(view: &str, projection: Projection, color: bool) -> GBuffer {
        let (w, h) = projection.size();
        GBuffer {
            view: view.into(),
            projection,
            t_world_view: Se3::IDENTITY,
            depth: Image::filled(w, h, 1.0),
            normals: Image::filled(w, h, Vec3::Z),
            weights: None,
            color: color.then(|| Image::filled(w, h, [128; 3])),
            source: None,
        }
    }

    #[test]
    fn each_broken_input_is_named() {
        let k = Intrinsics::kinect_vga().downsampled(4);
        let gr = buffer("camera", Projection::Perspective(k), true);
        let (got, color) = check_shading_inputs(&gr, &[], "why").unwrap();
        assert_eq!((got, color.width()), (k, k.width));
        let dark = buffer("camera", Projection::Perspective(k), false);
        let err = check_shading_inputs(&dark, &[], "the fit needs Ic").unwrap_err();
        assert_eq!(
            err.to_string(),
            "Gr `camera` carries no color image Ic: the fit needs Ic"
        );
        let ortho = Projection::Orthographic {
            width: 4,
            height: 4,
            pixels_per_metre: Vec2::splat(100.0),
            cx: 2.0,
            cy: 2.0,
        };
        let top = buffer("top", ortho, true);
        assert!(matches!(
            check_shading_inputs(&top, &[], "why"),
            Err(ShadingInputError::NotPerspective { .. })
        ));
        let mut bad = top.clone();
        bad.depth = Image::filled(3, 3, 1.0);
        let err = check_shading_inputs(&gr, &[top, bad], "why").unwrap_err();
        assert!(
            matches!(err, ShadingInputError::Aux { index: 1, .. }),
            "{err}"
        );
        assert!(
            err.to_string().starts_with("auxiliary buffer #1 (`top`)"),
            "{err}"
        );
    }
}
