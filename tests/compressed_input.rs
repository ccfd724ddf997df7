//! Camera topics as robots record them: the depth filter and fusion take image_transport's
//! `compressed` colour (JPEG) and `compressedDepth` depth (16-bit PNG) when only those are
//! published — here by an rclpy node whose images Pillow encoded — and their G-buffers hold the
//! scene's depths: the wall at 1.5 m, the box at 1.2 m, and Ic's colours within JPEG's error.
mod common;

use arlight_ros::r2r::arlight_msgs::msg::GBuffer;
use common::{next_message, node, start_fusion, start_node};
use std::process::Command;
use std::time::Duration;

#[test]
fn stages_take_compressed_camera_topics() {
    let ns = format!("compressed_{}", std::process::id());
    let _fusion = start_fusion(&ns);
    let _filter = start_node(&ns, &["node", "depth_filter", "--ros-args"]);
    let mut n = node("compressed_observer");
    let [mut gv, mut gr] = common::g_buffer_streams(&mut n, &ns);
    let script = format!(
        "{}/../../tests/python/publish_compressed.py",
        env!("CARGO_MANIFEST_DIR")
    );
    let _camera = common::NodeProc::spawn(
        Command::new(common::rclpy::python())
            .arg(script)
            .args([&ns, "4", "2", "2"]),
    );
    let limit = Duration::from_secs(120);
    let gv = next_message(&mut [&mut n], &mut gv, limit, "Gv from compressed depth");
    let gr = next_message(&mut [&mut n], &mut gr, limit, "Gr from compressed images");
    let at = |m: &GBuffer, x: usize, y: usize| m.depth[y * m.projection.width as usize + x];
    // The box covers x 240..400, y 160..320; the wall is everywhere else below the top rows.
    for (what, m) in [("Gv", &gv), ("Gr", &gr)] {
        assert_eq!(
            (m.projection.width, m.projection.height),
            (640, 480),
            "{what}"
        );
        assert!(
            (at(m, 320, 240) - 1.2).abs() < 0.02,
            "{what} box: {}",
            at(m, 320, 240)
        );
        assert!(
            (at(m, 320, 400) - 1.5).abs() < 0.02,
            "{what} wall: {}",
            at(m, 320, 400)
        );
    }
    // Gr carries Ic: the box's red, decoded from the JPEG.
    let i = 3 * (240 * 640 + 320);
    let rgb = &gr.color[i..i + 3];
    for (got, want) in rgb.iter().zip([200u8, 60, 40]) {
        assert!(
            (*got as i32 - want as i32).abs() <= 6,
            "Ic at the box {rgb:?}"
        );
    }
}
