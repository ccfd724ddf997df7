//! The `tum` source on the Mitsuba reference sequence `desk_front_left` (30 frames rendered in
//! TUM layout with calibration.yaml, groundtruth.txt and lights.json).
use arlight_core::{Intrinsics, Se3, Stamp};
use arlight_sensor::{FrameSource, RgbdFrame, TumOptions, TumSource};
use glam::{DQuat, DVec3};
use std::collections::HashMap;
use std::path::PathBuf;

fn folder() -> PathBuf {
    arlight_core::test_data::mitsuba_sequence()
}

fn open() -> TumSource {
    TumSource::open(&folder(), &TumOptions::default()).unwrap()
}

#[test]
fn reads_thirty_vga_frames_with_the_folder_calibration() {
    let mut src = open();
    assert_eq!(src.len_hint(), Some(30));
    assert_eq!(
        src.intrinsics(),
        Intrinsics {
            width: 640,
            height: 480,
            fx: 525.0,
            fy: 525.0,
            cx: 319.5,
            cy: 239.5
        }
    );
    assert_eq!(src.camera().depth_scale, 5000.0);
    assert!(src.camera().origin.ends_with("calibration.yaml"));
    let mut n = 0;
    let mut last = Stamp::from_nanos(i64::MIN);
    while let Some(f) = src.next_frame().unwrap() {
        assert_eq!((f.color.width(), f.color.height()), (640, 480));
        assert_eq!((f.depth.width(), f.depth.height()), (640, 480));
        assert!(f.stamp > last);
        last = f.stamp;
        n += 1;
    }
    assert_eq!(n, 30);
    assert!(src.next_frame().unwrap().is_none());
    src.rewind().unwrap();
    assert_eq!(
        src.next_frame().unwrap().unwrap().stamp,
        Stamp::from_sec_nanosec(1_700_000_000, 0)
    );
}

#[test]
fn pixels_are_the_files_pixels() {
    let f = open().read_frame(0).unwrap().unwrap();
    let png = image::open(folder().join("depth/1700000000.000000.png"))
        .unwrap()
        .into_luma16();
    let rgb = image::open(folder().join("rgb/1700000000.000000.png"))
        .unwrap()
        .into_rgb8();
    let mut valid = 0;
    for (u, v) in [
        (320, 240),
        (100, 400),
        (600, 50),
        (0, 0),
        (639, 479),
        (320, 470),
    ] {
        let raw = png.get_pixel(u, v).0[0];
        let z = *f.depth.get(u, v);
        if raw == 0 {
            assert!(z.is_nan());
        } else {
            assert_eq!(z, raw as f32 / 5000.0, "pixel ({u}, {v})");
            valid += 1;
        }
        assert_eq!(*f.color.get(u, v), rgb.get_pixel(u, v).0);
    }
    assert!(valid >= 3, "the probe pixels should mostly see the scene");
    let expected_valid = png.as_raw().iter().filter(|&&d| d != 0).count();
    assert_eq!(f.depth.valid_count(), expected_valid);
}

/// The first pose line of groundtruth.txt, parsed here independently of arlight-core.
fn first_groundtruth_line() -> (Stamp, Se3) {
    let text = std::fs::read_to_string(folder().join("groundtruth.txt")).unwrap();
    let line = text.lines().find(|l| !l.starts_with('#')).unwrap();
    let fields: Vec<&str> = line.split_whitespace().collect();
    let v: Vec<f64> = fields.iter().map(|x| x.parse().unwrap()).collect();
    let q = DQuat::from_xyzw(v[4], v[5], v[6], v[7]);
    let stamp = Stamp::parse_seconds(fields[0]).unwrap();
    (stamp, Se3::new(q, DVec3::new(v[1], v[2], v[3])))
}

#[test]
fn ground_truth_pose_and_light_are_attached() {
    let src = open();
    let f = src.read_frame(0).unwrap().unwrap();
    let (stamp, pose) = first_groundtruth_line();
    assert_eq!(f.stamp, stamp);
    let gt = f.ground_truth.expect("frame 0 has ground truth");
    assert_eq!(gt.t_world_camera.translation, pose.translation);
    assert!(gt.t_world_camera.rotation_angle_to(&pose) < 1e-9);
    assert_eq!(gt.t_world_camera.translation.x, -0.583212959);
    let light = gt.light.expect("lights.json is attached");
    assert_eq!(light.stamp, stamp);
    assert_eq!(light.sh_world[0], 0.978018);
    assert_eq!(light.confidence, 1.0);
    let toward_lamp = glam::Vec3::new(-0.454519, -0.454519, 0.766044);
    assert!(light.dominant_direction_world.distance(toward_lamp) < 1e-5);
    // lights.json, frame 0: the same direction in the camera optical frame.
    let camera = glam::Vec3::new(-0.253736, -0.467312, -0.846899);
    assert!(light.dominant_direction_camera.distance(camera) < 1e-5);
    let f29 = src.read_frame(29).unwrap().unwrap();
    let l29 = f29.ground_truth.unwrap().light.unwrap();
    assert_eq!(l29.stamp, f29.stamp);
    assert!(
        l29.dominant_direction_camera.distance(camera) > 0.05,
        "the camera moved"
    );
}

/// World points of every `stride`-th valid pixel, under `t_world_camera`.
fn world_points(f: &RgbdFrame, k: &Intrinsics, t_world_camera: &Se3, stride: u32) -> Vec<DVec3> {
    let mut out = Vec::new();
    for v in (0..k.height).step_by(stride as usize) {
        for u in (0..k.width).step_by(stride as usize) {
            let z = *f.depth.get(u, v);
            if z.is_finite() {
                let p = k.unproject(u as f32, v as f32, z).as_dvec3();
                out.push(t_world_camera.transform_point(p));
            }
        }
    }
    out
}

/// Nearest-neighbour distances through a voxel hash: exact for distances below `cell`, and
/// `cell` (a "far" marker) for points with no neighbour in the 27 surrounding cells.
struct VoxelHash {
    cell: f64,
    cells: HashMap<[i64; 3], Vec<DVec3>>,
}

impl VoxelHash {
    fn key(cell: f64, p: DVec3) -> [i64; 3] {
        let k = (p / cell).floor();
        [k.x as i64, k.y as i64, k.z as i64]
    }
    fn new(points: &[DVec3], cell: f64) -> Self {
        let mut cells: HashMap<[i64; 3], Vec<DVec3>> = HashMap::new();
        for &p in points {
            cells.entry(Self::key(cell, p)).or_default().push(p);
        }
        Self { cell, cells }
    }
    fn nearest(&self, p: DVec3) -> f64 {
        let [x, y, z] = Self::key(self.cell, p);
        let mut best = self.cell;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    for q in self
                        .cells
                        .get(&[x + dx, y + dy, z + dz])
                        .into_iter()
                        .flatten()
                    {
                        best = best.min(p.distance(*q));
                    }
                }
            }
        }
        best
    }
}

fn median_nn(query: &[DVec3], map: &VoxelHash) -> f64 {
    let mut d: Vec<f64> = query.iter().map(|&p| map.nearest(p)).collect();
    d.sort_by(f64::total_cmp);
    d[d.len() / 2]
}

#[test]
fn two_views_back_project_onto_the_same_surfaces() {
    let src = open();
    let k = src.intrinsics();
    let (f0, f15) = (
        src.read_frame(0).unwrap().unwrap(),
        src.read_frame(15).unwrap().unwrap(),
    );
    let (t0, t15) = (
        f0.ground_truth.as_ref().unwrap().t_world_camera,
        f15.ground_truth.as_ref().unwrap().t_world_camera,
    );
    assert!(
        t0.translation.distance(t15.translation) > 0.2,
        "the views must differ"
    );
    let map = VoxelHash::new(&world_points(&f0, &k, &t0, 1), 0.05);
    let query = world_points(&f15, &k, &t15, 4);
    assert!(query.len() > 10_000);
    let median = median_nn(&query, &map);
    eprintln!("frame 15 → frame 0 median nearest-neighbour distance: {median:.5} m");
    assert!(
        median < 0.005,
        "median nearest-neighbour distance {median} m"
    );
    // The check can fail: the same clouds with the pose inverted do not coincide.
    let wrong = world_points(&f15, &k, &t15.inverse(), 4);
    assert!(median_nn(&wrong, &map) > 0.03);
}
