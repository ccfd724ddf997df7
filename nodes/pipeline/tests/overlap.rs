//! Overlapped frames ([`Pipeline::push`]: frame k's light and AR frame computed beside frame
//! k + 1's fusion) give the results of one frame after the other, frame for frame — with fusion's
//! light view following the estimates, so the one edge from a later stage back to an earlier one
//! is exercised — and a light lag of 1, which overlap cannot honour, runs frames in turn.
use arlight_core::config::ConfigFile;
use arlight_pipeline::{FrameResult, Pipeline, PipelineConfig};
use arlight_sensor::RgbdFrame;
use std::path::Path;

fn config(lag: u32) -> PipelineConfig {
    let yaml = format!(
        "
sensor:
  source: synthetic
  path: desk
  synthetic: {{light: front_left, frames: 7, spp: 2}}
fusion:
  volume: {{resolution: 96}}
  aux: {{every_n_frames: 2, light_lag_frames: {lag}}}
"
    );
    let file = ConfigFile::parse(&yaml, Path::new("test.yaml")).unwrap();
    PipelineConfig::from_file(&file).unwrap()
}

fn frames(config: &PipelineConfig) -> (arlight_core::Intrinsics, Vec<RgbdFrame>) {
    let mut source = arlight_sensor::open_source(&config.sensor).unwrap();
    let mut frames = Vec::new();
    while let Some(f) = source.next_frame().unwrap() {
        frames.push(f);
    }
    (source.intrinsics(), frames)
}

fn assert_same(a: &[FrameResult], b: &[FrameResult]) {
    assert_eq!(a.len(), b.len());
    for (i, (a, b)) in a.iter().zip(b).enumerate() {
        assert_eq!(a.frame.stamp, b.frame.stamp, "frame {i}: order");
        assert_eq!(
            a.fusion.t_world_camera, b.fusion.t_world_camera,
            "frame {i}"
        );
        assert_eq!(a.fusion.aux.len(), b.fusion.aux.len(), "frame {i}");
        let bits = |r: &FrameResult| -> Vec<u32> {
            r.gr.depth.as_slice().iter().map(|z| z.to_bits()).collect()
        };
        assert!(bits(a) == bits(b), "frame {i}: Gr");
        assert_eq!(a.light, b.light, "frame {i}: light");
        assert_eq!(a.composite, b.composite, "frame {i}: AR frame");
    }
}

#[test]
fn overlapped_frames_equal_frames_one_after_the_other() {
    for lag in [1, 2] {
        let config = config(lag);
        let (k, input) = frames(&config);
        let mut one = Pipeline::new(&config).unwrap();
        let sequential: Vec<_> = input
            .iter()
            .map(|f| one.process(f.clone(), k).unwrap())
            .collect();
        let mut overlapped = Pipeline::new(&config).unwrap();
        let mut pushed = Vec::new();
        for f in &input {
            let done = overlapped.push(f.clone(), k);
            // Overlapped, a frame's result comes with the next push; in turn, at once.
            assert_eq!(
                done.len(),
                usize::from(lag == 1 || !pushed.is_empty() || f.stamp != input[0].stamp)
            );
            pushed.extend(done.into_iter().map(|r| r.unwrap()));
        }
        pushed.extend(overlapped.finish());
        assert_eq!(overlapped.frames(), input.len());
        assert_same(&sequential, &pushed);
        // The light views followed estimates: some were rebuilt after the first estimate.
        assert!(sequential
            .iter()
            .skip(lag as usize + 1)
            .any(|r| !r.fusion.aux.is_empty()));
        assert!(sequential.iter().all(|r| r.light.is_ok()));
    }
}
