//! Bags as evaluation input: a rosbag2 folder recorded from the graph (`arlight record`) holds the
//! sensor's topics — color, depth, camera_info — and, for datasets, `ground_truth/pose` and
//! `ground_truth/light`. The frames are rebuilt from the CDR bytes with the same conversions the
//! nodes use (arlight-ros `convert`), paired by header stamp as the nodes pair them, and then go
//! through the pipeline like a folder's frames.
use anyhow::{bail, Result};
use arlight_bag::BagReader;
use arlight_core::Stamp;
use arlight_core::{ColorImage, DepthImage, Intrinsics, LightEstimate, Se3};
use arlight_ros::convert::{self, stamp_from_time};
use arlight_ros::r2r::{self, WrappedTypesupport};
use arlight_sensor::{GroundTruth, RgbdFrame};
use std::collections::{BTreeMap, HashSet};
use std::path::Path;

/// The topics read, relative (a recording's namespace prefix is ignored).
const COLOR: &str = "camera/color/image_raw";
/// Depth in metres; the 16UC1 millimetre topic is used when a bag has only that one.
const DEPTH_M: &str = "camera/depth/image";
const DEPTH_MM: &str = "camera/depth/image_raw";
const INFO: &str = "camera/color/camera_info";
const TRUE_POSE: &str = "ground_truth/pose";
const TRUE_LIGHT: &str = "ground_truth/light";

/// Whether `dir` is a bag folder rather than a TUM folder.
pub fn is_bag(dir: &Path) -> bool {
    dir.join("metadata.yaml").is_file() && !dir.join("rgb.txt").is_file()
}

/// The relative name of a recorded topic if it is `wanted` under any namespace.
fn matches(recorded: &str, wanted: &str) -> bool {
    let r = recorded.trim_start_matches('/');
    r == wanted || r.ends_with(&format!("/{wanted}"))
}

#[derive(Default)]
struct Parts {
    color: Option<ColorImage>,
    depth_m: Option<DepthImage>,
    depth_mm: Option<DepthImage>,
    pose: Option<Se3>,
    light: Option<LightEstimate>,
}

fn decode<T: WrappedTypesupport>(data: &[u8], bag: &Path, topic: &str) -> Result<T> {
    T::from_serialized_bytes(data).map_err(|e| {
        anyhow::anyhow!(
            "{}: a `{topic}` message does not decode: {e}",
            bag.display()
        )
    })
}

/// The camera and every frame of the bag that has a color and a depth image of the same stamp,
/// in stamp order, with the ground truth of that stamp where the bag has it.
pub fn read_frames(dir: &Path) -> Result<(Intrinsics, Vec<RgbdFrame>)> {
    let reader = BagReader::open(dir)?;
    let wanted = [COLOR, DEPTH_M, DEPTH_MM, INFO, TRUE_POSE, TRUE_LIGHT];
    let topics: HashSet<String> = reader
        .metadata()
        .topics_with_message_count
        .iter()
        .map(|t| t.topic_metadata.name.clone())
        .filter(|t| wanted.iter().any(|w| matches(t, w)))
        .collect();
    let mut intrinsics = None;
    let mut by_stamp: BTreeMap<Stamp, Parts> = BTreeMap::new();
    for message in reader.messages(Some(topics)) {
        let m = message?;
        let topic = m.topic.as_str();
        let bad = |e: convert::ConvertError| anyhow::anyhow!("{}: `{topic}`: {e}", dir.display());
        if matches(topic, INFO) {
            let msg: r2r::sensor_msgs::msg::CameraInfo = decode(&m.data, dir, topic)?;
            intrinsics.get_or_insert(convert::camera_info_from_msg(&msg).map_err(bad)?);
        } else if matches(topic, COLOR) || matches(topic, DEPTH_M) || matches(topic, DEPTH_MM) {
            let msg: r2r::sensor_msgs::msg::Image = decode(&m.data, dir, topic)?;
            let parts = by_stamp
                .entry(stamp_from_time(&msg.header.stamp))
                .or_default();
            if matches(topic, COLOR) {
                parts.color = Some(convert::color_from_msg(&msg).map_err(bad)?);
            } else if matches(topic, DEPTH_M) {
                parts.depth_m = Some(convert::depth_from_msg(&msg).map_err(bad)?);
            } else {
                parts.depth_mm = Some(convert::depth_from_msg(&msg).map_err(bad)?);
            }
        } else if matches(topic, TRUE_POSE) {
            let msg: r2r::geometry_msgs::msg::PoseStamped = decode(&m.data, dir, topic)?;
            let pose = convert::pose_from_msg(&msg.pose).map_err(bad)?;
            by_stamp
                .entry(stamp_from_time(&msg.header.stamp))
                .or_default()
                .pose = Some(pose);
        } else if matches(topic, TRUE_LIGHT) {
            let msg: r2r::arlight_msgs::msg::LightEstimate = decode(&m.data, dir, topic)?;
            let light = convert::light_from_msg(&msg).map_err(bad)?;
            by_stamp
                .entry(stamp_from_time(&msg.header.stamp))
                .or_default()
                .light = Some(light);
        }
    }
    let Some(intrinsics) = intrinsics else {
        bail!(
            "{}: no `{INFO}` message, so the camera is unknown; record the sensor's camera_info with the images",
            dir.display()
        );
    };
    let frames: Vec<RgbdFrame> = by_stamp
        .into_iter()
        .filter_map(|(stamp, p)| {
            let depth = p.depth_m.or(p.depth_mm)?;
            Some(RgbdFrame {
                stamp,
                color: p.color?,
                depth,
                ground_truth: p.pose.map(|t_world_camera| GroundTruth {
                    t_world_camera,
                    light: p.light,
                }),
            })
        })
        .collect();
    if frames.is_empty() {
        bail!(
            "{}: no stamp has both `{COLOR}` and `{DEPTH_M}` (or `{DEPTH_MM}`); record the sensor's camera topics",
            dir.display()
        );
    }
    Ok((intrinsics, frames))
}
