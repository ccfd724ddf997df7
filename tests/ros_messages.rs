//! Every message of the topic contract crosses r2r → r2r with its values intact: the arlight_msgs
//! types (fusion/status included), the wire-compatible tf2_msgs/TFMessage, and the
//! sensor/geometry types the stages use.
mod common;

use arlight_core::gbuffer::{GBuffer, PixelSource, Projection};
use arlight_core::{Image, Intrinsics, LightEstimate, LightValidity, Se3, Stamp};
use arlight_ros::{convert, qos, r2r};
use common::{next_message, node, spin_until, unique_topic};
use glam::{DQuat, DVec3, Vec2, Vec3};
use std::time::Duration;

const LIMIT: Duration = Duration::from_secs(20);

/// Publishes `msg` on a fresh topic from one node and returns what a second node received.
fn exchange<T>(msg: &T) -> T
where
    T: r2r::WrappedTypesupport + Clone + 'static,
{
    let topic = unique_topic(
        std::any::type_name::<T>()
            .rsplit("::")
            .next()
            .unwrap_or("msg"),
    );
    let mut publisher_node = node("pub");
    let mut subscriber_node = node("sub");
    let publisher = publisher_node
        .create_publisher::<T>(&topic, qos::stage_output())
        .unwrap();
    let mut sub = subscriber_node
        .subscribe::<T>(&topic, qos::stage_output())
        .unwrap();
    spin_until(
        &mut [&mut subscriber_node],
        LIMIT,
        "subscriber discovery",
        || {
            publisher
                .get_inter_process_subscription_count()
                .unwrap_or(0)
                > 0
        },
    );
    publisher.publish(msg).unwrap();
    next_message(&mut [&mut subscriber_node], &mut sub, LIMIT, &topic)
}

fn gbuffer(view: &str, projection: Projection) -> GBuffer {
    let (w, h) = projection.size();
    GBuffer {
        view: view.into(),
        projection,
        t_world_view: Se3::new(DQuat::from_rotation_z(0.4), DVec3::new(0.5, -0.2, 1.3)),
        depth: Image::from_fn(w, h, |u, v| {
            if (u + v) % 7 == 0 {
                f32::NAN
            } else {
                0.5 + 0.01 * (u * v) as f32
            }
        }),
        normals: Image::from_fn(w, h, |u, v| Vec3::new(u as f32, v as f32, 10.0).normalize()),
        weights: Some(Image::from_fn(w, h, |u, _| u as f32)),
        color: Some(Image::from_fn(w, h, |u, v| [u as u8, v as u8, 7])),
        source: Some(Image::from_fn(w, h, |u, _| {
            if u % 2 == 0 {
                PixelSource::Static
            } else {
                PixelSource::Dynamic
            }
        })),
    }
}

#[test]
fn gbuffer_crosses_with_every_attribute() {
    let k = Intrinsics {
        width: 64,
        height: 48,
        ..Intrinsics::kinect_vga().downsampled(0)
    };
    let g = gbuffer("camera", Projection::Perspective(k));
    let got = exchange(&convert::gbuffer_msg(
        &g,
        Stamp::from_secs_f64(1700000000.25),
        "camera_color_optical_frame",
    ));
    let (back, stamp) = convert::gbuffer_from_msg(&got).unwrap();
    assert_eq!(stamp, Stamp::from_secs_f64(1700000000.25));
    assert_eq!(got.header.frame_id, "camera_color_optical_frame");
    assert_eq!(back.normals, g.normals);
    assert_eq!(back.color, g.color);
    assert_eq!(back.source, g.source);
    assert_eq!(back.weights, g.weights);
    let same_depth = back
        .depth
        .as_slice()
        .iter()
        .zip(g.depth.as_slice())
        .all(|(a, b)| a == b || (a.is_nan() && b.is_nan()));
    assert!(same_depth);
}

#[test]
fn gbuffer_array_crosses_with_orthographic_projections() {
    let ortho = |view| {
        gbuffer(
            view,
            Projection::Orthographic {
                width: 32,
                height: 16,
                pixels_per_metre: Vec2::new(16.0, 8.0),
                cx: 15.5,
                cy: 7.5,
            },
        )
    };
    let buffers = vec![ortho("left"), ortho("right"), ortho("top"), ortho("light")];
    let got = exchange(&convert::gbuffer_array_msg(
        &buffers,
        Stamp::from_secs_f64(3.0),
        "world",
    ));
    let (back, _) = convert::gbuffer_array_from_msg(&got).unwrap();
    let views: Vec<&str> = back.iter().map(|b| b.view.as_str()).collect();
    assert_eq!(views, ["left", "right", "top", "light"]);
    assert_eq!(back[2].projection, buffers[2].projection);
    assert_eq!(back[3].normals, buffers[3].normals);
}

#[test]
fn light_estimate_crosses() {
    let l = LightEstimate {
        stamp: Stamp::from_secs_f64(12.5),
        sh_world: std::array::from_fn(|i| (i as f32 - 7.0) * 0.25),
        ambient_sh_rgb: std::array::from_fn(|i| i as f32 * 0.5),
        dominant_direction_world: Vec3::new(-0.454519, -0.454519, 0.766044),
        dominant_direction_camera: Vec3::new(-0.253736, -0.467312, -0.846899),
        intensity: 40.0,
        intensity_rgb: [48.0, 40.0, 25.0],
        ambient_sh_world: std::array::from_fn(|i| 0.3 - i as f32 * 0.02),
        residual: 0.013,
        confidence: 0.87,
        validity: LightValidity::Valid,
        sample_count: 4321,
    };
    let got = exchange(&convert::light_msg(
        &l,
        "world",
        "camera_color_optical_frame",
    ));
    assert_eq!(got.sh_bands, 4);
    let back = convert::light_from_msg(&got).unwrap();
    assert_eq!(back.sh_world, l.sh_world);
    assert_eq!(back.ambient_sh_rgb, l.ambient_sh_rgb);
    assert_eq!(back.ambient_sh_world, l.ambient_sh_world);
    assert_eq!(back.intensity_rgb, l.intensity_rgb);
    assert!(
        back.dominant_direction_world
            .distance(l.dominant_direction_world)
            < 1e-6
    );
    assert_eq!((back.confidence, back.sample_count), (0.87, 4321));
    assert_eq!(got.camera_frame_id, "camera_color_optical_frame");
}

#[test]
fn tf_pose_and_direction_cross() {
    let t = Se3::new(DQuat::from_rotation_x(-2.0), DVec3::new(-0.58, -1.46, 1.13));
    let tf = exchange(&convert::tf_message(
        &t,
        Stamp::from_secs_f64(1.5),
        "world",
        "camera_color_optical_frame",
    ));
    let back = convert::se3_from_transform(&tf.transforms[0].transform).unwrap();
    assert!(back.rotation_angle_to(&t) < 1e-9 && back.translation.distance(t.translation) < 1e-12);
    assert_eq!(
        tf.transforms[0].child_frame_id,
        "camera_color_optical_frame"
    );
    let pose = exchange(&convert::pose_stamped_msg(
        &t,
        Stamp::from_secs_f64(1.5),
        "world",
    ));
    assert!(
        convert::pose_from_msg(&pose.pose)
            .unwrap()
            .translation
            .distance(t.translation)
            < 1e-12
    );
    let l = LightEstimate {
        dominant_direction_world: Vec3::new(0.0, 0.6, 0.8),
        ..Default::default()
    };
    let d = exchange(&convert::dominant_direction_msg(&l, "world"));
    assert_eq!((d.vector.y, d.vector.z), (0.6f32 as f64, 0.8f32 as f64));
}

#[test]
fn camera_topics_cross() {
    let k = Intrinsics::kinect_vga();
    let depth = Image::from_fn(k.width, k.height, |u, v| {
        if u < 10 {
            f32::NAN
        } else {
            0.5 + (u + v) as f32 * 0.001
        }
    });
    let color = Image::from_fn(k.width, k.height, |u, v| {
        [(u % 256) as u8, (v % 256) as u8, 42]
    });
    let mm = convert::depth_from_msg(&exchange(&convert::depth_mm_msg(
        &depth,
        Stamp::from_secs_f64(2.0),
        "cam",
    )))
    .unwrap();
    let m = convert::depth_from_msg(&exchange(&convert::depth_m_msg(
        &depth,
        Stamp::from_secs_f64(2.0),
        "cam",
    )))
    .unwrap();
    assert!(mm.get(5, 5).is_nan() && m.get(5, 5).is_nan());
    assert!((mm.get(300, 200) - depth.get(300, 200)).abs() <= 5e-4);
    assert_eq!(m.get(300, 200), depth.get(300, 200));
    assert_eq!(
        convert::color_from_msg(&exchange(&convert::color_msg(
            &color,
            Stamp::from_secs_f64(2.0),
            "cam"
        )))
        .unwrap(),
        color
    );
    let info = exchange(&convert::camera_info_msg(
        &k,
        Stamp::from_secs_f64(2.0),
        "cam",
    ));
    assert_eq!(convert::camera_info_from_msg(&info).unwrap(), k);
}

#[test]
fn tracking_status_crosses_with_its_alignment() {
    use arlight_fusion::{IcpOutcome, IcpResult, TrackingStatus};
    use r2r::arlight_msgs::msg::TrackingStatus as Msg;
    let icp = IcpResult {
        outcome: IcpOutcome::TooFewPairs,
        t_world_camera: Se3::new(DQuat::from_rotation_y(0.3), DVec3::new(0.1, 0.2, 1.4)),
        rmse: 0.0123,
        inliers: 812,
        inlier_ratio: 0.0042,
        // A singular system: ∞ must survive the wire.
        condition: f64::INFINITY,
        degenerate_directions: 0,
    };
    let stamp = r2r::builtin_interfaces::msg::Time {
        sec: 1_700_000_000,
        nanosec: 33_333_333,
    };
    let lost = exchange(&convert::tracking_status_msg(
        TrackingStatus::Lost,
        Some(&icp),
        true,
        stamp.clone(),
        "world",
    ));
    assert_eq!(
        lost.header.stamp, stamp,
        "the depth frame's stamp, to the ns"
    );
    assert_eq!(lost.header.frame_id, "world");
    assert_eq!(lost.status, Msg::LOST as u8);
    assert_eq!((lost.rmse, lost.inlier_ratio), (0.0123, 0.0042));
    assert_eq!(lost.condition, f64::INFINITY);
    assert!(!lost.integrated, "a lost frame is not fused into V");
    assert!(lost.aux_updated, "the auxiliary set of this stamp follows");

    let relocalised = exchange(&convert::tracking_status_msg(
        TrackingStatus::Relocalised,
        Some(&IcpResult {
            condition: 57.5,
            ..icp
        }),
        false,
        stamp.clone(),
        "world",
    ));
    assert_eq!(relocalised.status, Msg::RELOCALISED as u8);
    assert_eq!(relocalised.condition, 57.5);
    assert!(relocalised.integrated && !relocalised.aux_updated);

    let bootstrapped = exchange(&convert::tracking_status_msg(
        TrackingStatus::Bootstrapped,
        None,
        false,
        stamp,
        "world",
    ));
    assert_eq!(bootstrapped.status, Msg::BOOTSTRAPPED as u8);
    let alignment = (
        bootstrapped.rmse,
        bootstrapped.inlier_ratio,
        bootstrapped.condition,
    );
    assert_eq!(alignment, (0.0, 0.0, 0.0), "zeros when bootstrapped");
    assert!(bootstrapped.integrated);
}
