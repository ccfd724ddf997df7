//! The compositor node from outside: it pairs `filter/gbuffer` with `illumination/light` by exact
//! stamp and publishes the AR frame with that stamp and the camera's frame id; a frame it cannot
//! composite (a Gr without color) is logged and skipped, and the node keeps serving. A viewer
//! subscribed to `compositor/image/compressed` gets the same frame as image_transport's
//! `compressed` plugin sends it: a JPEG with its stamp and frame id.
mod common;

use arlight_core::Stamp;
use arlight_ros::{convert, qos, r2r};
use common::{gr_and_light, next_message, node, start_node};
use futures::{FutureExt, StreamExt};
use std::time::Duration;

#[test]
fn composites_paired_frames_and_skips_a_gr_without_color() {
    let ns = format!("compositor_node_{}", std::process::id());
    let topic = |t: &str| format!("/{ns}/{t}");
    let mut n = node("compositor_feeder");
    let gr_pub = n
        .create_publisher::<r2r::arlight_msgs::msg::GBuffer>(
            &topic("filter/gbuffer"),
            qos::stage_output(),
        )
        .unwrap();
    let light_pub = n
        .create_publisher::<r2r::arlight_msgs::msg::LightEstimate>(
            &topic("illumination/light"),
            qos::stage_output(),
        )
        .unwrap();
    let mut ar = n
        .subscribe::<r2r::sensor_msgs::msg::Image>(&topic("compositor/image"), qos::lossless())
        .unwrap();
    let mut jpeg = n
        .subscribe::<r2r::sensor_msgs::msg::CompressedImage>(
            &topic("compositor/image/compressed"),
            qos::lossless(),
        )
        .unwrap();
    let mut mask = n
        .subscribe::<r2r::sensor_msgs::msg::Image>(
            &topic("compositor/virtual_mask"),
            qos::lossless(),
        )
        .unwrap();
    let _compositor = start_node(
        &ns,
        &["node", "compositor", "--ros-args", "-p", "mode:=fast"],
    );
    let (gr, light) = gr_and_light();
    let camera = arlight_core::frames::CAMERA_OPTICAL;
    // Stamp 1: Gr without color — the compositor cannot shade it and says so.
    let no_color = arlight_core::GBuffer {
        color: None,
        ..gr.clone()
    };
    // Stamp 2: a good frame.
    let send = |g: &arlight_core::GBuffer, stamp: Stamp| {
        let l = arlight_core::LightEstimate {
            stamp,
            ..light.clone()
        };
        light_pub
            .publish(&convert::light_msg(&l, arlight_core::frames::WORLD, camera))
            .unwrap();
        gr_pub
            .publish(&convert::gbuffer_msg(g, stamp, camera))
            .unwrap();
    };
    // The node's subscriptions match before anything is sent (transient-local history helps
    // too, but a frame published into the void would prove nothing).
    common::spin_until(
        &mut [&mut n],
        Duration::from_secs(60),
        "the compositor",
        || {
            gr_pub.get_inter_process_subscription_count().unwrap_or(0) > 0
                && light_pub
                    .get_inter_process_subscription_count()
                    .unwrap_or(0)
                    > 0
        },
    );
    send(&no_color, Stamp::from_sec_nanosec(1, 0));
    send(&gr, Stamp::from_sec_nanosec(2, 0));
    let frame = next_message(
        &mut [&mut n],
        &mut ar,
        Duration::from_secs(120),
        "an AR frame",
    );
    assert_eq!(
        (frame.header.stamp.sec, frame.header.stamp.nanosec),
        (2, 0),
        "the good frame's stamp (the frame without color was skipped)"
    );
    assert_eq!(frame.header.frame_id, camera);
    assert_eq!(
        (frame.width, frame.height, frame.encoding.as_str()),
        (640, 480, "rgb8")
    );
    // The compressed frame is encoded only for a subscriber the node has matched: until one
    // comes, the same good frame goes again under the next stamp.
    let (mut got, mut resent, mut last) = (None, 2, std::time::Instant::now());
    common::spin_until(
        &mut [&mut n],
        Duration::from_secs(60),
        "a compressed AR frame",
        || {
            got = got.take().or_else(|| jpeg.next().now_or_never().flatten());
            if got.is_none() && last.elapsed() > Duration::from_secs(2) {
                resent += 1;
                send(&gr, Stamp::from_sec_nanosec(resent, 0));
                last = std::time::Instant::now();
            }
            got.is_some()
        },
    );
    let c = got.unwrap();
    assert_eq!(c.format, "rgb8; jpeg compressed bgr8");
    assert!((2..=resent).contains(&c.header.stamp.sec), "{:?}", c.header);
    assert_eq!(
        (c.header.stamp.nanosec, c.header.frame_id.as_str()),
        (0, camera)
    );
    let decoded = image::load_from_memory_with_format(&c.data, image::ImageFormat::Jpeg)
        .expect("a JPEG")
        .into_rgb8();
    assert_eq!(decoded.dimensions(), (640, 480));
    assert!(
        c.data.len() * 4 < frame.data.len(),
        "{} bytes",
        c.data.len()
    );
    let mean_error = decoded
        .as_raw()
        .iter()
        .zip(&frame.data)
        .map(|(a, b)| (*a as f64 - *b as f64).abs())
        .sum::<f64>()
        / frame.data.len() as f64;
    assert!(mean_error < 2.0, "JPEG mean error {mean_error} levels");
    let m = next_message(&mut [&mut n], &mut mask, Duration::from_secs(10), "a mask");
    assert_eq!(m.encoding, "mono8");
    let virtual_pixels = m.data.iter().filter(|&&v| v == 255).count();
    // The default 6 cm sphere on the table top, ~1.3 m away: a disc of a few thousand pixels.
    assert!(
        (500..20_000).contains(&virtual_pixels),
        "{virtual_pixels} virtual pixels"
    );
    assert!(m.data.iter().all(|&v| v == 0 || v == 255));
    // Outside the object and its neighbourhood the camera image is unchanged.
    let ic = gr.color.as_ref().unwrap();
    let same = frame
        .data
        .chunks(3)
        .zip(ic.as_slice())
        .filter(|(a, b)| a == &&b[..])
        .count();
    assert!(
        same * 10 >= ic.len() * 8,
        "only {same} of {} pixels unchanged",
        ic.len()
    );
}
