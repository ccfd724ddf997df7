//! The five stages as a graph of processes on the Mitsuba reference sequence (a path tracer no one
//! here wrote, with exact ground truth): sensor → fusion → depth_filter → illumination →
//! compositor. Checked from outside like a user's node would: every frame yields a tracked pose
//! close to the truth, a Gr marked static where the volume supports it, a light estimate
//! pointing near the true lamp and an AR frame. Then the same input through the one-process mode
//! (`arlight-pipeline`, no DDS) must give the same light estimates and AR frames frame for frame.
mod common;

use arlight_core::Stamp;
use arlight_ros::{convert, qos, r2r};
use common::{node, spin_until, start_estimation_stages, start_node as start};
use futures::{FutureExt, StreamExt};
use std::collections::BTreeMap;
use std::time::Duration;

fn angle_deg(a: glam::Vec3, b: glam::Vec3) -> f32 {
    a.normalize()
        .dot(b.normalize())
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees()
}

#[test]
fn five_stage_graph_tracks_filters_estimates_the_light_and_composites() {
    let ns = format!("pipeline_test_{}", std::process::id());
    let topic = |t: &str| format!("/{ns}/{t}");
    let mut n = node("pipeline_observer");
    // Every sample, including the history a stage keeps for subscribers that match late.
    let q = qos::lossless().transient_local();
    let mut truth_pose = n
        .subscribe::<r2r::geometry_msgs::msg::PoseStamped>(&topic("ground_truth/pose"), q.clone())
        .unwrap();
    let mut truth_light = n
        .subscribe::<r2r::arlight_msgs::msg::LightEstimate>(&topic("ground_truth/light"), q.clone())
        .unwrap();
    let mut status = n
        .subscribe::<r2r::arlight_msgs::msg::TrackingStatus>(&topic("fusion/status"), q.clone())
        .unwrap();
    let mut pose = n
        .subscribe::<r2r::geometry_msgs::msg::PoseStamped>(&topic("fusion/pose"), q.clone())
        .unwrap();
    let mut gr = n
        .subscribe::<r2r::arlight_msgs::msg::GBuffer>(&topic("filter/gbuffer"), q.clone())
        .unwrap();
    let mut light = n
        .subscribe::<r2r::arlight_msgs::msg::LightEstimate>(&topic("illumination/light"), q.clone())
        .unwrap();
    let mut env = n
        .subscribe::<r2r::sensor_msgs::msg::Image>(&topic("illumination/environment"), q.clone())
        .unwrap();
    let mut ar = n
        .subscribe::<r2r::sensor_msgs::msg::Image>(&topic("compositor/image"), q)
        .unwrap();

    let [fusion, filter, illumination] = start_estimation_stages(&ns);
    // OursFast (4×4 grid, upsampled): a full-frame composite costs more than the light estimate.
    let _compositor = start(
        &ns,
        &["node", "compositor", "--ros-args", "-p", "mode:=fast"],
    );
    // Start the sensor only once this observer sees every stage's publisher, so no stage output
    // of the first frame goes out before our subscriptions match.
    let outputs = [
        "fusion/status",
        "fusion/pose",
        "filter/gbuffer",
        "illumination/light",
        "illumination/environment",
        "compositor/image",
    ];
    let visible = |n: &r2r::Node| {
        outputs.iter().all(|t| {
            n.get_publishers_info_by_topic(&topic(t), false)
                .is_ok_and(|p| !p.is_empty())
        })
    };
    let mut seen = false;
    spin_until(
        &mut [],
        Duration::from_secs(60),
        "the stages' publishers",
        || {
            seen = seen || visible(&n);
            seen
        },
    );
    // Paced by the AR frames, as the demo is: the stages drop what arrives while they are busy
    // (sensor-data QoS), and on a loaded 2-core machine fusion fell behind a 5 Hz sensor and lost
    // frames, so the test waited for 30 that never came.
    let sensor_args = common::sensor_args(common::MITSUBA, 5.0, 2, &["pace_on:=compositor/image"]);
    let _sensor = start(
        &ns,
        &sensor_args.iter().map(String::as_str).collect::<Vec<_>>(),
    );

    let s = |t: &r2r::builtin_interfaces::msg::Time| arlight_ros::convert::stamp_from_time(t);
    let (mut truth_t, mut est_t) = (
        BTreeMap::<Stamp, glam::DVec3>::new(),
        BTreeMap::<Stamp, glam::DVec3>::new(),
    );
    let (mut truth_l, mut est_l) = (
        BTreeMap::<Stamp, glam::Vec3>::new(),
        BTreeMap::<Stamp, arlight_core::LightEstimate>::new(),
    );
    let (mut statuses, mut static_fraction, mut envs) = (Vec::new(), Vec::new(), 0usize);
    let mut composites = BTreeMap::<Stamp, arlight_core::ColorImage>::new();
    let mut last_counts = (0, 0, 0, 0);
    spin_until(
        &mut [&mut n],
        Duration::from_secs(300),
        "light estimates and AR frames for all 30 frames",
        || {
            while let Some(Some(m)) = truth_pose.next().now_or_never() {
                truth_t.insert(
                    s(&m.header.stamp),
                    convert::pose_from_msg(&m.pose).unwrap().translation,
                );
            }
            while let Some(Some(m)) = pose.next().now_or_never() {
                assert_eq!(m.header.frame_id, "world");
                est_t.insert(
                    s(&m.header.stamp),
                    convert::pose_from_msg(&m.pose).unwrap().translation,
                );
            }
            while let Some(Some(m)) = status.next().now_or_never() {
                statuses.push(m.status);
            }
            while let Some(Some(m)) = truth_light.next().now_or_never() {
                truth_l.insert(
                    s(&m.header.stamp),
                    convert::light_from_msg(&m)
                        .unwrap()
                        .dominant_direction_world,
                );
            }
            while let Some(Some(m)) = gr.next().now_or_never() {
                let (g, _) = convert::gbuffer_from_msg(&m).unwrap();
                let mask = g.source.unwrap();
                let valid = mask
                    .as_slice()
                    .iter()
                    .filter(|p| **p != arlight_core::PixelSource::Invalid)
                    .count();
                let stat = mask
                    .as_slice()
                    .iter()
                    .filter(|p| **p == arlight_core::PixelSource::Static)
                    .count();
                static_fraction.push(stat as f64 / valid.max(1) as f64);
            }
            while let Some(Some(m)) = light.next().now_or_never() {
                let l = convert::light_from_msg(&m).expect("a well-formed, finite estimate");
                est_l.insert(s(&m.header.stamp), l);
            }
            while let Some(Some(m)) = env.next().now_or_never() {
                assert_eq!((m.width, m.height, m.encoding.as_str()), (128, 64, "rgb8"));
                envs += 1;
            }
            while let Some(Some(m)) = ar.next().now_or_never() {
                assert_eq!(m.header.frame_id, "camera_color_optical_frame");
                composites.insert(s(&m.header.stamp), convert::color_from_msg(&m).unwrap());
            }
            let counts = (statuses.len(), est_l.len(), envs, composites.len());
            if counts != last_counts {
                eprintln!("statuses, estimates, environments, AR frames: {counts:?}");
                last_counts = counts;
            }
            est_l.len() >= 30 && envs >= 30 && statuses.len() >= 30 && composites.len() >= 30
        },
    );

    // DDS stays on loopback (config/fastdds.xml): no socket of the graph, nor of this
    // observer, is bound to an address another host could reach.
    for (name, pid) in [
        ("fusion", fusion.pid()),
        ("depth_filter", filter.pid()),
        ("illumination", illumination.pid()),
        ("compositor", _compositor.pid()),
        ("sensor", _sensor.pid()),
        ("the test's observer", std::process::id()),
    ] {
        let exposed = common::exposed_sockets(pid);
        assert!(
            exposed.is_empty(),
            "{name} listens beyond loopback: {exposed:?}"
        );
    }

    // The RViz view shipped for the graph (config/arlight.rviz) shows topics this graph
    // publishes, with the types its displays read, in the frame fusion poses the camera in.
    let rviz_file = concat!(env!("CARGO_MANIFEST_DIR"), "/../../config/arlight.rviz");
    let rviz: serde_yaml::Value =
        serde_yaml::from_str(&std::fs::read_to_string(rviz_file).unwrap()).unwrap();
    let view = &rviz["Visualization Manager"];
    assert_eq!(
        view["Global Options"]["Fixed Frame"].as_str(),
        Some(arlight_core::frames::WORLD)
    );
    let graph = n.get_topic_names_and_types().unwrap();
    let mut shown = Vec::new();
    for display in view["Displays"].as_sequence().unwrap() {
        let Some(t) = display["Topic"]["Value"].as_str() else {
            continue;
        };
        let wanted = match display["Class"].as_str().unwrap() {
            "rviz_default_plugins/Image" => "sensor_msgs/msg/Image",
            "rviz_default_plugins/Marker" => "visualization_msgs/msg/Marker",
            other => panic!("{rviz_file}: a display of class {other}"),
        };
        let name = format!("/{ns}{t}");
        assert!(
            graph
                .get(&name)
                .is_some_and(|types| types.iter().any(|x| x == wanted)),
            "{rviz_file} shows {name} as {wanted}, which the graph does not publish: {graph:?}"
        );
        shown.push(name);
    }
    assert_eq!(shown.len(), 4, "{shown:?}");
    assert!(graph.contains_key("/tf"), "the TF display's /tf: {graph:?}");

    // Tracking: every frame tracked (or the bootstrapped first), positions within 1 cm of truth.
    assert_eq!(statuses.len(), 30);
    assert_eq!(
        statuses[0], 0,
        "first frame bootstrapped from ground_truth/pose"
    );
    assert!(
        statuses[1..].iter().all(|&st| st == 1),
        "tracking statuses {statuses:?}"
    );
    let worst = est_t
        .iter()
        .map(|(k, t)| t.distance(truth_t[k]))
        .fold(0.0, f64::max);
    assert!(worst < 0.01, "worst tracked position error {worst} m");
    // Once the volume has seen the scene, most of Gr comes from it.
    let late = &static_fraction[10..];
    assert!(late.iter().all(|&f| f > 0.5), "static fractions {late:?}");
    // Light: the estimate is in the world frame and points near the lamp (the illumination
    // library reaches ~11° median on these frames at 160×120; the graph runs it at 640×480).
    let mut errors: Vec<f32> = est_l
        .iter()
        .map(|(k, l)| angle_deg(l.dominant_direction_world, truth_l[k]))
        .collect();
    errors.sort_by(f32::total_cmp);
    let median = errors[errors.len() / 2];
    eprintln!(
        "light direction error over the graph: median {median:.1}°, max {:.1}°",
        errors[errors.len() - 1]
    );
    assert!(median < 25.0, "median light direction error {median}°");
    assert_eq!(envs, 30);

    assert_eq!(
        composites.keys().collect::<Vec<_>>(),
        est_l.keys().collect::<Vec<_>>()
    );

    one_process_mode_gives_the_graphs_estimates(&est_l, &composites);
}

/// The same folder and parameters through `arlight-pipeline`: every stage in this process. The
/// nodes pair their inputs by stamp (the auxiliary buffers too) and fusion's light view follows
/// the estimate of frame k − 3 in both, so the estimates are the same frame for frame — light
/// views of frames 10 and 20 included. The AR frames follow from the same Gr, auxiliary buffers
/// and estimates; the estimates agree to float rounding (1e-4 of an SH coefficient), which may
/// move a pixel by one 8-bit level.
fn one_process_mode_gives_the_graphs_estimates(
    graph: &BTreeMap<Stamp, arlight_core::LightEstimate>,
    graph_ar: &BTreeMap<Stamp, arlight_core::ColorImage>,
) {
    use arlight_pipeline::{run_source, Pipeline, PipelineConfig};
    let mut file = arlight_core::config::ConfigFile::parse(
        "sensor: {source: tum}\nfusion: {volume: {resolution: 128}}\ncompositor: {mode: fast}\n",
        std::path::Path::new("test.yaml"),
    )
    .unwrap();
    file.set("sensor.path", common::MITSUBA).unwrap();
    let config = PipelineConfig::from_file(&file).unwrap();
    let mut pipeline = Pipeline::new(&config).unwrap();
    let source = arlight_sensor::open_source(&config.sensor).unwrap();
    let mut local = Vec::new();
    run_source(source, &mut pipeline, None, |r| {
        let ar = r
            .composite
            .expect("an AR frame for every estimate")
            .unwrap()
            .image;
        local.push((
            r.frame.stamp,
            r.light.expect("an estimate for every frame"),
            ar,
        ));
        Ok::<_, ()>(())
    })
    .unwrap();
    assert_eq!(local.len(), graph.len());
    let mut worst = 0.0f32;
    let mut worst_level = 0u8;
    for (i, (stamp, l, ar)) in local.iter().enumerate() {
        let g = &graph[stamp];
        let g_ar = &graph_ar[stamp];
        assert_eq!((ar.width(), ar.height()), (g_ar.width(), g_ar.height()));
        let levels: Vec<u8> = ar
            .as_slice()
            .iter()
            .zip(g_ar.as_slice())
            .flat_map(|(a, b)| (0..3).map(move |c| a[c].abs_diff(b[c])))
            .collect();
        let differing = levels.iter().filter(|&&d| d > 0).count();
        worst_level = worst_level.max(levels.iter().copied().max().unwrap_or(0));
        assert!(
            worst_level <= 1 && differing * 1000 <= levels.len(),
            "frame {i}: AR frames differ by up to {worst_level} levels in {differing} channels"
        );
        let angle = angle_deg(l.dominant_direction_world, g.dominant_direction_world);
        worst = worst.max(angle);
        assert!(
            angle < 1e-3,
            "frame {i}: {angle}° between one-process and graph"
        );
        assert!((l.confidence - g.confidence).abs() < 1e-5, "frame {i}");
        for (a, b) in l.sh_world.iter().zip(&g.sh_world) {
            assert!(
                (a - b).abs() <= 1e-4 * b.abs().max(1.0),
                "frame {i}: SH {a} vs {b}"
            );
        }
    }
    eprintln!("one-process vs graph: largest direction difference {worst:.4}°, largest AR pixel difference {worst_level} levels");
}
