//! What the bag behaviour tests share: the recorder process, the messages they publish (known
//! bytes and stamps), and a helper that records them into a bag.
#![allow(dead_code)] // each test uses a different subset

use crate::common::{node, spin_until, unique_topic};
use arlight_ros::{qos, r2r};
use r2r::sensor_msgs::msg::Image;
use std::path::Path;
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

pub const STAMP0: i32 = 1_700_000_000;

pub fn arlight() -> Command {
    Command::new(env!("CARGO_BIN_EXE_arlight"))
}

/// A recorder process, killed when the test ends however it ends.
pub struct Recorder(pub Child);

impl Recorder {
    pub fn start(args: &[&str]) -> Self {
        let child = arlight()
            .arg("record")
            .args(args)
            .stdout(Stdio::null())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("start arlight record");
        Recorder(child)
    }

    pub fn signal(&self, sig: i32) {
        // SAFETY: kill(2) on our own child's pid.
        unsafe { libc::kill(self.0.id() as i32, sig) };
    }

    /// Waits for the recorder to exit by itself (or after a signal); panics after `limit`.
    pub fn wait(&mut self, limit: Duration) -> std::process::ExitStatus {
        let start = Instant::now();
        loop {
            if let Some(s) = self.0.try_wait().expect("wait for recorder") {
                return s;
            }
            assert!(
                start.elapsed() < limit,
                "recorder did not exit within {limit:?}"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// A 640×480 rgb8 image whose pixels depend on `i` and are not one repeated pattern.
pub fn image(i: u32) -> Image {
    let (w, h) = (640u32, 480u32);
    let mut data = Vec::with_capacity((w * h * 3) as usize);
    for v in 0..h {
        for u in 0..w {
            let x = (u.wrapping_mul(7) ^ v.wrapping_mul(13)).wrapping_add(i * 31);
            data.extend_from_slice(&[x as u8, (x >> 3) as u8 ^ u as u8, (v + i) as u8]);
        }
    }
    let mut m = Image {
        height: h,
        width: w,
        encoding: "rgb8".into(),
        step: w * 3,
        data,
        ..Default::default()
    };
    m.header.stamp.sec = STAMP0 + (i / 10) as i32;
    m.header.stamp.nanosec = (i % 10) * 100_000_000;
    m.header.frame_id = "camera_color_optical_frame".into();
    m
}

pub fn pose(i: u32) -> r2r::geometry_msgs::msg::PoseStamped {
    let mut m = r2r::geometry_msgs::msg::PoseStamped::default();
    m.header.stamp.sec = STAMP0 + (i / 10) as i32;
    m.header.stamp.nanosec = (i % 10) * 100_000_000;
    m.header.frame_id = "world".into();
    m.pose.position.x = f64::from(i) * 0.01;
    m.pose.orientation.w = 1.0;
    m
}

pub fn checksum(data: &[u8]) -> u64 {
    data.iter().map(|&b| u64::from(b)).sum::<u64>() % 1_000_003
}

/// Runs `arlight ARGS` to its end.
pub fn run_arlight(args: &[&str]) -> Output {
    arlight().args(args).output().expect("run arlight")
}

pub fn python() -> String {
    std::env::var("ARLIGHT_PREFIX")
        .map(|p| format!("{p}/bin/python"))
        .expect("ARLIGHT_PREFIX (run through `make test`)")
}

/// Waits until every publisher in `pubs` sees a subscriber (the recorder's).
pub fn wait_matched(pubs: &[&dyn Fn() -> usize], what: &str) {
    spin_until(&mut [], Duration::from_secs(30), what, || {
        pubs.iter().all(|count| count() > 0)
    });
}

/// Keep-all, so a sample published after the publisher saw the recorder's reader but before
/// that reader accepted the publisher is resent, not pushed out of a short history; and
/// transient-local, so the test sees a durability other than the images' stored.
fn latched_keep_all() -> r2r::QosProfile {
    qos::lossless().transient_local()
}

/// Records `n` images, `n` poses and `n` light estimates published 30 ms apart into `dir` with
/// `extra` options; the recorder stops by itself after 3n messages. Returns the three topics.
pub fn record_images_and_poses(dir: &Path, n: u32, extra: &[&str]) -> (String, String, String) {
    let (img_topic, pose_topic, light_topic) = (
        format!("/{}", unique_topic("image")),
        format!("/{}", unique_topic("pose")),
        format!("/{}", unique_topic("light")),
    );
    let total = (3 * n).to_string();
    let out = dir.to_str().unwrap();
    let mut args = vec![
        img_topic.as_str(),
        pose_topic.as_str(),
        light_topic.as_str(),
        "-o",
        out,
        "--max-messages",
    ];
    args.push(&total);
    args.extend_from_slice(extra);
    let mut n_ = node("bag_publisher");
    let img_pub = n_
        .create_publisher::<Image>(&img_topic, qos::lossless())
        .unwrap();
    let pose_pub = n_
        .create_publisher::<r2r::geometry_msgs::msg::PoseStamped>(&pose_topic, latched_keep_all())
        .unwrap();
    // One of our own interface types: its schema must carry arlight_msgs' definitions too.
    let light_pub = n_
        .create_publisher::<r2r::arlight_msgs::msg::LightEstimate>(&light_topic, latched_keep_all())
        .unwrap();
    let mut rec = Recorder::start(&args);
    wait_matched(
        &[
            &|| img_pub.get_inter_process_subscription_count().unwrap_or(0),
            &|| pose_pub.get_inter_process_subscription_count().unwrap_or(0),
            &|| {
                light_pub
                    .get_inter_process_subscription_count()
                    .unwrap_or(0)
            },
        ],
        "the recorder's subscriptions",
    );
    for i in 0..n {
        img_pub.publish(&image(i)).unwrap();
        pose_pub.publish(&pose(i)).unwrap();
        let light = r2r::arlight_msgs::msg::LightEstimate {
            header: pose(i).header,
            sh_bands: 3,
            sh_coefficients: vec![0.25; 27],
            ambient_sh_rgb: vec![0.5; 27],
            confidence: 0.75,
            sample_count: 1000 + i,
            ..Default::default()
        };
        light_pub.publish(&light).unwrap();
        std::thread::sleep(Duration::from_millis(30));
    }
    assert!(
        rec.wait(Duration::from_secs(60)).success(),
        "recorder failed"
    );
    (img_topic, pose_topic, light_topic)
}
