//! arlight_msgs/GBuffer ↔ core GBuffer. Planar arrays travel as they are in memory, so the
//! conversion is one copy per attribute; every length is checked against the projection's size.
use super::{check_len, header, pose_from_msg, pose_msg, stamp_from_time, ConvertError};
use arlight_core::gbuffer::{GBuffer, PixelSource, Projection};
use arlight_core::Stamp;
use arlight_core::{Image, Intrinsics};
use glam::{Vec2, Vec3};
use r2r::arlight_msgs::msg::{
    GBuffer as GBufferMsg, GBufferArray as GBufferArrayMsg, Projection as ProjectionMsg,
};

const TYPE: &str = "arlight_msgs/GBuffer";
const PERSPECTIVE: u8 = 0;
const ORTHOGRAPHIC: u8 = 1;

fn projection_msg(g: &GBuffer) -> ProjectionMsg {
    let (model, w, h, fx, fy, cx, cy) = match g.projection {
        Projection::Perspective(k) => (PERSPECTIVE, k.width, k.height, k.fx, k.fy, k.cx, k.cy),
        Projection::Orthographic {
            width,
            height,
            pixels_per_metre: s,
            cx,
            cy,
        } => (ORTHOGRAPHIC, width, height, s.x, s.y, cx, cy),
    };
    ProjectionMsg {
        model,
        width: w,
        height: h,
        fx: fx as f64,
        fy: fy as f64,
        cx: cx as f64,
        cy: cy as f64,
        t_world_view: pose_msg(&g.t_world_view),
    }
}

/// The message of a G-buffer with this stamp and frame id.
pub fn gbuffer_msg(g: &GBuffer, stamp: Stamp, frame_id: &str) -> GBufferMsg {
    GBufferMsg {
        header: header(stamp, frame_id),
        view: g.view.clone(),
        projection: projection_msg(g),
        depth: g.depth.as_slice().to_vec(),
        normals: g
            .normals
            .as_slice()
            .iter()
            .flat_map(|n| n.to_array())
            .collect(),
        weights: g
            .weights
            .as_ref()
            .map(|w| w.as_slice().to_vec())
            .unwrap_or_default(),
        color: g
            .color
            .as_ref()
            .map(|c| c.as_slice().iter().flatten().copied().collect())
            .unwrap_or_default(),
        mask: g
            .source
            .as_ref()
            .map(|m| m.as_slice().iter().map(|&s| s as u8).collect())
            .unwrap_or_default(),
    }
}

fn projection_from_msg(p: &ProjectionMsg) -> Result<Projection, ConvertError> {
    let bad = |field, value: String, fix| ConvertError::Value {
        topic_type: TYPE,
        field,
        value,
        fix,
    };
    if p.width == 0 || p.height == 0 {
        return Err(bad(
            "projection.width",
            format!("{}x{}", p.width, p.height),
            "a G-buffer needs at least one pixel",
        ));
    }
    match p.model {
        PERSPECTIVE => {
            let k = Intrinsics {
                width: p.width,
                height: p.height,
                fx: p.fx as f32,
                fy: p.fy as f32,
                cx: p.cx as f32,
                cy: p.cy as f32,
            };
            k.validate().map_err(|e| {
                bad(
                    "projection.fx",
                    e.to_string(),
                    "publish calibrated intrinsics",
                )
            })?;
            Ok(Projection::Perspective(k))
        }
        ORTHOGRAPHIC => {
            let s = Vec2::new(p.fx as f32, p.fy as f32);
            if !(s.is_finite() && s.min_element() > 0.0 && p.cx.is_finite() && p.cy.is_finite()) {
                return Err(bad(
                    "projection.fx",
                    format!("{s}"),
                    "pixels per metre must be finite and positive",
                ));
            }
            Ok(Projection::Orthographic {
                width: p.width,
                height: p.height,
                pixels_per_metre: s,
                cx: p.cx as f32,
                cy: p.cy as f32,
            })
        }
        other => Err(bad(
            "projection.model",
            other.to_string(),
            "0 = PERSPECTIVE, 1 = ORTHOGRAPHIC",
        )),
    }
}

/// The G-buffer and its stamp; refuses arrays whose lengths disagree with the projection.
pub fn gbuffer_from_msg(m: &GBufferMsg) -> Result<(GBuffer, Stamp), ConvertError> {
    let projection = projection_from_msg(&m.projection)?;
    let (w, h) = projection.size();
    check_len(TYPE, "depth", w, h, 1, m.depth.len())?;
    check_len(TYPE, "normals", w, h, 3, m.normals.len())?;
    let optional = |field, len: usize, per_pixel| {
        if len == 0 {
            Ok(false)
        } else {
            check_len(TYPE, field, w, h, per_pixel, len).map(|_| true)
        }
    };
    let has_weights = optional("weights", m.weights.len(), 1)?;
    let has_color = optional("color", m.color.len(), 3)?;
    let has_mask = optional("mask", m.mask.len(), 1)?;
    let sized = |v| Image::from_vec(w, h, v).expect("length checked above");
    let depth = sized(
        m.depth
            .iter()
            .map(|&z| {
                if z.is_finite() && z > 0.0 {
                    z
                } else {
                    f32::NAN
                }
            })
            .collect(),
    );
    let normals = sized_vec3(w, h, &m.normals);
    let source = if has_mask {
        let decoded: Option<Vec<PixelSource>> =
            m.mask.iter().map(|&v| PixelSource::from_u8(v)).collect();
        let decoded = decoded.ok_or(ConvertError::Value {
            topic_type: TYPE,
            field: "mask",
            value: "a value other than 0, 1, 2".into(),
            fix: "mask is MASK_INVALID, MASK_STATIC or MASK_DYNAMIC",
        })?;
        Some(Image::from_vec(w, h, decoded).expect("length checked above"))
    } else {
        None
    };
    let g = GBuffer {
        view: m.view.clone(),
        projection,
        t_world_view: pose_from_msg(&m.projection.t_world_view)?,
        depth,
        normals,
        weights: has_weights.then(|| sized(m.weights.clone())),
        color: has_color.then(|| {
            Image::from_vec(
                w,
                h,
                m.color
                    .chunks_exact(3)
                    .map(|c| [c[0], c[1], c[2]])
                    .collect(),
            )
            .expect("length checked above")
        }),
        source,
    };
    Ok((g, stamp_from_time(&m.header.stamp)))
}

fn sized_vec3(w: u32, h: u32, flat: &[f32]) -> Image<Vec3> {
    Image::from_vec(w, h, flat.chunks_exact(3).map(Vec3::from_slice).collect())
        .expect("length checked by caller")
}

/// The auxiliary buffers of one instant (`fusion/aux_gbuffers`).
pub fn gbuffer_array_msg(buffers: &[GBuffer], stamp: Stamp, world_frame: &str) -> GBufferArrayMsg {
    GBufferArrayMsg {
        header: header(stamp, world_frame),
        buffers: buffers
            .iter()
            .map(|g| gbuffer_msg(g, stamp, world_frame))
            .collect(),
    }
}

pub fn gbuffer_array_from_msg(m: &GBufferArrayMsg) -> Result<(Vec<GBuffer>, Stamp), ConvertError> {
    let buffers = m
        .buffers
        .iter()
        .map(|b| gbuffer_from_msg(b).map(|(g, _)| g))
        .collect::<Result<_, _>>()?;
    Ok((buffers, stamp_from_time(&m.header.stamp)))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use arlight_core::Se3;

    pub(crate) fn sample() -> GBuffer {
        let k = Intrinsics {
            width: 4,
            height: 3,
            ..Intrinsics::kinect_vga()
        };
        GBuffer {
            view: "camera".into(),
            projection: Projection::Perspective(k),
            t_world_view: Se3::new(
                glam::DQuat::from_rotation_x(0.3),
                glam::DVec3::new(0.1, 0.2, 1.5),
            ),
            depth: Image::from_fn(4, 3, |u, v| {
                if u == 0 {
                    f32::NAN
                } else {
                    1.0 + (u + v) as f32 * 0.1
                }
            }),
            normals: Image::from_fn(4, 3, |u, _| Vec3::new(0.0, u as f32 * 0.1, 1.0).normalize()),
            weights: Some(Image::from_fn(4, 3, |u, v| (u * v) as f32)),
            color: Some(Image::from_fn(4, 3, |u, v| [u as u8, v as u8, 200])),
            source: Some(Image::from_fn(4, 3, |u, _| {
                if u == 0 {
                    PixelSource::Invalid
                } else {
                    PixelSource::Dynamic
                }
            })),
        }
    }

    #[test]
    fn round_trip_keeps_every_attribute() {
        let g = sample();
        let (back, stamp) =
            gbuffer_from_msg(&gbuffer_msg(&g, Stamp::from_secs_f64(5.5), "cam")).unwrap();
        assert_eq!(stamp, Stamp::from_secs_f64(5.5));
        assert_eq!(back.normals, g.normals);
        assert_eq!(back.weights, g.weights);
        assert_eq!(back.color, g.color);
        assert_eq!(back.source, g.source);
        assert!(back.depth.get(0, 0).is_nan());
        assert_eq!(back.depth.get(2, 1), g.depth.get(2, 1));
        assert!(
            back.t_world_view
                .translation
                .distance(g.t_world_view.translation)
                < 1e-12
        );
    }

    #[test]
    fn orthographic_round_trip_and_malformed_buffers() {
        let mut g = sample();
        g.projection = Projection::Orthographic {
            width: 4,
            height: 3,
            pixels_per_metre: Vec2::new(2.0, 3.0),
            cx: 1.5,
            cy: 1.0,
        };
        let (back, _) =
            gbuffer_from_msg(&gbuffer_msg(&g, Stamp::from_secs_f64(0.0), "world")).unwrap();
        assert_eq!(back.projection, g.projection);
        let mut m = gbuffer_msg(&g, Stamp::from_secs_f64(0.0), "world");
        m.normals.pop();
        let e = gbuffer_from_msg(&m).unwrap_err().to_string();
        assert!(e.contains("normals") && e.contains("36"), "{e}");
        let mut m = gbuffer_msg(&g, Stamp::from_secs_f64(0.0), "world");
        m.mask[1] = 9;
        assert!(gbuffer_from_msg(&m)
            .unwrap_err()
            .to_string()
            .contains("mask"));
        let mut m = gbuffer_msg(&g, Stamp::from_secs_f64(0.0), "world");
        m.projection.model = 5;
        assert!(gbuffer_from_msg(&m).is_err());
    }
}
