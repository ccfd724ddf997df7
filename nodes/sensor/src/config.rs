//! The `sensor:` section of a parameter file, and [`open_source`], which turns it into a
//! [`FrameSource`]. Keys are flat so each one maps to one ROS parameter of the node.
use crate::error::{InvalidOption, SourceError};
use crate::frame::FrameSource;
use crate::oni::RustOniSource;
use crate::openni2::{OpenNi2Source, VideoModeOptions};
use crate::pacer::{Pacing, RateMode};
use crate::synthetic::{SyntheticOptions, SyntheticSource};
use crate::tum::calibration::{
    check_depth_scale, check_intrinsics, IntrinsicsPreset, TUM_DEPTH_SCALE,
};
use crate::tum::{TumOptions, TumSource, TOLERANCE_RULE};
use arlight_core::config::{ConfigError, ConfigFile};
use arlight_core::{frames, Intrinsics};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use std::time::Duration;

/// Where frames come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SourceKind {
    /// A TUM RGB-D dataset folder.
    #[default]
    Tum,
    /// A built-in scene of the synthetic renderer.
    Synthetic,
    /// A live OpenNI2 device (`path` = its URI, empty or unset = the first device).
    Openni2,
    /// A `.oni` recording (`path` = the file), played by [`OniReaderKind`].
    Oni,
}

/// Which player reads `.oni` recordings. Both deliver the same frames (tests/oni.rs holds them
/// to each other); OpenNI2 also reads codecs the Rust reader does not (8z, 16z), the Rust
/// reader also damaged files (it ends them with one error; OpenNI2's player can crash on them).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OniReaderKind {
    /// The Rust reader wherever it decodes the file's streams (read from its headers), OpenNI2
    /// only for codecs the Rust reader lacks; the choice and why are logged at info level
    /// ([`crate::oni::choose_reader`]).
    #[default]
    Auto,
    /// OpenNI2's own file driver.
    Openni2,
    /// arlight's pure-Rust reader (uncompressed, 16zT depth, JPEG color).
    Rust,
}

impl SourceKind {
    pub fn name(self) -> &'static str {
        match self {
            Self::Tum => "tum",
            Self::Synthetic => "synthetic",
            Self::Openni2 => "openni2",
            Self::Oni => "oni",
        }
    }
}

/// `sensor:` parameters. `Default` plays a TUM folder in real time with TUM's conventions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorConfig {
    pub source: SourceKind,
    /// Dataset folder (tum), recording (oni), device URI (openni2: unset or empty = the first
    /// device, `Dummy` = OpenNI2's test device) or scene name (synthetic). Relative paths are
    /// taken from the working directory.
    pub path: Option<PathBuf>,
    /// Camera preset when the folder has no calibration.yaml and `intrinsics` is not set.
    pub intrinsics_preset: IntrinsicsPreset,
    /// Explicit `{width, height, fx, fy, cx, cy}`; a folder's calibration.yaml still wins.
    pub intrinsics: Option<Intrinsics>,
    /// Depth PNG units per metre (TUM: 5000), unless calibration.yaml sets `depth_scale`.
    pub depth_scale: f32,
    /// Largest color–depth stamp difference that still pairs (TUM associate.py: 0.02 s).
    pub association_tolerance_s: f64,
    /// Let the lists of a TUM folder name images outside it (absolute paths, `..` above the
    /// folder). Off, such a line is refused: a list is data, and one naming `/etc/passwd` would
    /// have the sensor read and publish any file the process can read.
    pub allow_outside_paths: bool,
    pub rate: RateMode,
    /// Real-time speed factor (2 = twice as fast as recorded).
    pub speed: f64,
    /// Frame rate of `rate: fixed`.
    pub fixed_rate_hz: f64,
    /// Start again from the first frame at the end of a recording.
    #[serde(rename = "loop")]
    pub loop_playback: bool,
    pub color_frame_id: String,
    /// Depth is registered to color, so by default both share the color optical frame.
    pub depth_frame_id: String,
    /// QoS of the camera topics. `reliable` (the default) is what openni2_camera offers (rclcpp's
    /// default profile: reliable, keep last 10, volatile), so `ros2 topic echo`, rviz and
    /// image_transport subscribers with default QoS match; `sensor_data` is ROS's best-effort
    /// keep-last-5 profile for lossy links; `lossless` (reliable, keep all) makes a slower
    /// subscriber delay the publisher instead of losing frames — for recordings processed
    /// frame by frame and for the demo.
    pub qos: CameraQos,
    /// Hold each frame until some camera topic has at least this many subscribers and the counts
    /// have settled (2 s unchanged), so a graph that is still starting loses nothing
    /// (0 = publish regardless).
    pub wait_for_subscribers: usize,
    /// Back-pressure from the end of the graph: with a topic here (e.g. `compositor/image` or
    /// `illumination/light`), a frame is published only while fewer than `max_in_flight` frames
    /// are out without a message on that topic, so a graph slower than the source's pace runs at
    /// its own speed with bounded latency instead of queueing frames (lossless QoS) or losing
    /// them. Empty = off.
    pub pace_on: String,
    /// Frames allowed in the graph at once under `pace_on` (2: one in the slowest stage, one
    /// on its way there).
    pub max_in_flight: u32,
    /// Seconds a frame waits for `pace_on` before it is published anyway (a stage that made no
    /// output for a frame, e.g. no light estimate, would otherwise stall the source for good).
    pub pace_timeout_s: f64,
    /// What the `synthetic` source renders (its scene is `path`; `desk` when unset).
    pub synthetic: SyntheticOptions,
    /// Video mode asked of a live OpenNI2 device (default 640×480 at 30 Hz, the paper's
    /// Kinect-class mode); recordings play in the mode they were made in.
    pub openni2: VideoModeOptions,
    /// Player of `source: oni` files.
    pub oni_reader: OniReaderKind,
    /// First frame of a `source: oni` recording to play (0 = from the start; `loop` starts
    /// again there). The Rust reader passes over the frames before it without decoding them;
    /// OpenNI2's player cannot start later, so `oni_reader: openni2` refuses it.
    pub start_frame: usize,
    /// Stamps of the published messages: the source's own (recordings keep their timeline, so
    /// ground truth and bags line up) or the time of publishing (`now`, for graphs that mix a
    /// replayed recording with live data or tf lookups against the wall clock).
    pub stamps: StampSource,
}

/// `sensor.qos`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CameraQos {
    #[default]
    Reliable,
    SensorData,
    Lossless,
}

/// `sensor.stamps`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StampSource {
    #[default]
    Source,
    Now,
}

impl Default for SensorConfig {
    fn default() -> Self {
        Self {
            source: SourceKind::Tum,
            path: None,
            intrinsics_preset: IntrinsicsPreset::Auto,
            intrinsics: None,
            depth_scale: TUM_DEPTH_SCALE,
            association_tolerance_s: 0.02,
            allow_outside_paths: false,
            rate: RateMode::RealTime,
            speed: 1.0,
            fixed_rate_hz: 30.0,
            loop_playback: false,
            color_frame_id: frames::CAMERA_OPTICAL.into(),
            depth_frame_id: frames::CAMERA_OPTICAL.into(),
            qos: CameraQos::Reliable,
            wait_for_subscribers: 0,
            pace_on: String::new(),
            max_in_flight: 2,
            pace_timeout_s: 10.0,
            synthetic: SyntheticOptions::default(),
            openni2: VideoModeOptions::default(),
            oni_reader: OniReaderKind::Auto,
            start_frame: 0,
            stamps: StampSource::Source,
        }
    }
}

impl SensorConfig {
    /// Reads and checks the `sensor:` section; errors name the file and the key.
    pub fn load(file: &ConfigFile) -> Result<Self, ConfigError> {
        let cfg: Self = file.section("sensor")?;
        cfg.validate()
            .map_err(|e| file.invalid(&format!("sensor.{}", e.key), e.value, &e.reason))?;
        Ok(cfg)
    }

    /// Rejects values that parse but cannot work (a zero speed, a negative tolerance …).
    pub fn validate(&self) -> Result<(), InvalidOption> {
        check_depth_scale(self.depth_scale)?;
        if let Some(k) = &self.intrinsics {
            check_intrinsics(k)?;
        }
        let positive = |x: f64| x.is_finite() && x > 0.0;
        let tol = self.association_tolerance_s;
        let checks = [
            (
                "association_tolerance_s",
                tol,
                tol.is_finite() && tol >= 0.0,
                TOLERANCE_RULE,
            ),
            (
                "speed",
                self.speed,
                positive(self.speed),
                "must be finite and positive (1 = as recorded)",
            ),
            (
                "openni2.width",
                self.openni2.width as f64,
                (1..=8192).contains(&self.openni2.width),
                "must be a frame width from 1 to 8192 pixels (640 for Kinect-class devices)",
            ),
            (
                "openni2.height",
                self.openni2.height as f64,
                (1..=8192).contains(&self.openni2.height),
                "must be a frame height from 1 to 8192 pixels (480 for Kinect-class devices)",
            ),
            (
                "openni2.fps",
                self.openni2.fps as f64,
                (1..=1000).contains(&self.openni2.fps),
                "must be a frame rate from 1 to 1000 Hz (30 for Kinect-class devices)",
            ),
            (
                "fixed_rate_hz",
                self.fixed_rate_hz,
                positive(self.fixed_rate_hz) && self.fixed_rate_hz <= 1e6,
                "must be a positive frame rate up to 1e6 Hz",
            ),
            (
                "max_in_flight",
                self.max_in_flight as f64,
                self.max_in_flight >= 1,
                "must be at least 1 frame (2 keeps the slowest stage busy)",
            ),
            (
                "pace_timeout_s",
                self.pace_timeout_s,
                positive(self.pace_timeout_s),
                "must be a positive number of seconds",
            ),
        ];
        for (key, value, ok, reason) in checks {
            if !ok {
                return Err(InvalidOption {
                    key,
                    value: value.to_string(),
                    reason: reason.into(),
                });
            }
        }
        let start_reason = if self.start_frame == 0 {
            None
        } else if self.source != SourceKind::Oni {
            Some("applies to `source: oni` recordings only; set it to 0")
        } else if self.oni_reader == OniReaderKind::Openni2 {
            Some("needs `oni_reader: rust` or `auto` (OpenNI2's player starts at the first frame)")
        } else {
            None
        };
        if let Some(reason) = start_reason {
            return Err(InvalidOption {
                key: "start_frame",
                value: self.start_frame.to_string(),
                reason: reason.into(),
            });
        }
        Ok(())
    }

    /// The pacing the `rate`, `speed` and `fixed_rate_hz` keys describe (after [`Self::validate`]).
    pub fn pacing(&self) -> Pacing {
        match self.rate {
            RateMode::RealTime => Pacing::RealTime { speed: self.speed },
            RateMode::Fixed => Pacing::Fixed {
                period: Duration::from_secs_f64(1.0 / self.fixed_rate_hz),
            },
            RateMode::AsFastAsPossible => Pacing::AsFastAsPossible,
            RateMode::SingleStep => Pacing::SingleStep,
        }
    }

    /// The options of the `tum` source.
    pub fn tum_options(&self) -> TumOptions {
        TumOptions {
            preset: self.intrinsics_preset,
            intrinsics: self.intrinsics,
            depth_scale: self.depth_scale,
            association_tolerance_s: self.association_tolerance_s,
            allow_outside_paths: self.allow_outside_paths,
        }
    }
}

/// Opens the source `cfg` describes.
pub fn open_source(cfg: &SensorConfig) -> Result<Box<dyn FrameSource>, SourceError> {
    cfg.validate()?;
    match cfg.source {
        SourceKind::Tum => {
            let path = cfg.path.as_ref().ok_or(SourceError::MissingPath {
                kind: "tum",
                what: "a TUM RGB-D dataset folder",
            })?;
            Ok(Box::new(TumSource::open(path, &cfg.tum_options())?))
        }
        SourceKind::Synthetic => {
            let scene = cfg
                .path
                .as_ref()
                .map(|p| p.display().to_string())
                .unwrap_or_else(|| "desk".into());
            Ok(Box::new(SyntheticSource::open(&scene, &cfg.synthetic)?))
        }
        SourceKind::Openni2 => {
            let uri = cfg.path.as_ref().map(|p| p.display().to_string());
            Ok(Box::new(OpenNi2Source::open_device(
                uri.as_deref(),
                cfg.openni2,
                cfg.intrinsics,
            )?))
        }
        SourceKind::Oni => {
            let path = cfg.path.as_ref().ok_or(SourceError::MissingPath {
                kind: "oni",
                what: "an .oni recording",
            })?;
            if crate::oni::digest::verify(path)? == crate::oni::digest::Verified::Match {
                tracing::info!("{}: matches its side-car SHA-256", path.display());
            }
            let reader = match cfg.oni_reader {
                OniReaderKind::Auto => {
                    let (chosen, why) = crate::oni::choose_reader(path)?;
                    if chosen == OniReaderKind::Openni2 && cfg.start_frame > 0 {
                        return Err(crate::oni::OniError::Unsupported {
                            path: path.clone(),
                            reason: format!("{why}, but `sensor.start_frame` needs the Rust reader (OpenNI2's player starts at the first frame)"),
                        }
                        .into());
                    }
                    if chosen == OniReaderKind::Openni2 {
                        if let Err(e) = crate::openni2::initialize() {
                            return Err(crate::oni::OniError::Unsupported {
                                path: path.clone(),
                                reason: format!("{why}, but OpenNI2 is not available ({e})"),
                            }
                            .into());
                        }
                    }
                    let name = if chosen == OniReaderKind::Rust {
                        "Rust reader"
                    } else {
                        "OpenNI2's player"
                    };
                    tracing::info!(
                        "oni_reader auto: playing {} with the {name}: {why}",
                        path.display()
                    );
                    chosen
                }
                chosen => chosen,
            };
            if reader == OniReaderKind::Openni2 {
                Ok(Box::new(OpenNi2Source::open_recording(
                    path,
                    cfg.intrinsics,
                )?))
            } else {
                Ok(Box::new(RustOniSource::open_at(
                    path,
                    cfg.intrinsics,
                    cfg.start_frame,
                )?))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn parse(text: &str) -> Result<SensorConfig, ConfigError> {
        SensorConfig::load(&ConfigFile::parse(text, Path::new("config/desk.yaml")).unwrap())
    }

    #[test]
    fn defaults_are_tum_real_time() {
        let cfg = parse("fusion: {}\n").unwrap();
        assert_eq!(cfg, SensorConfig::default());
        assert_eq!(cfg.pacing(), Pacing::RealTime { speed: 1.0 });
        assert_eq!(cfg.color_frame_id, "camera_color_optical_frame");
        assert_eq!(cfg.tum_options(), TumOptions::default());
    }

    #[test]
    fn keys_parse() {
        let cfg = parse(
            "sensor:\n  source: tum\n  path: /data/fr1_xyz\n  intrinsics_preset: fr1\n  rate: fixed\n  fixed_rate_hz: 10\n  loop: true\n  allow_outside_paths: true\n  intrinsics: {width: 320, height: 240, fx: 260, fy: 260, cx: 160, cy: 120}\n",
        )
        .unwrap();
        assert_eq!(cfg.intrinsics_preset, IntrinsicsPreset::Fr1);
        assert!(cfg.tum_options().allow_outside_paths);
        assert!(cfg.loop_playback);
        assert_eq!(cfg.intrinsics.unwrap().width, 320);
        assert_eq!(
            cfg.pacing(),
            Pacing::Fixed {
                period: Duration::from_millis(100)
            }
        );
    }

    #[test]
    fn misspelt_and_impossible_keys_are_named() {
        let err = parse("sensor:\n  sped: 2\n").unwrap_err().to_string();
        assert!(err.contains("unknown field `sped`"), "{err}");
        let err = parse("sensor:\n  speed: 0\n").unwrap_err().to_string();
        assert!(
            err.contains("config/desk.yaml") && err.contains("`sensor.speed` = 0"),
            "{err}"
        );
        let err = parse("sensor:\n  rate: turbo\n").unwrap_err().to_string();
        assert!(err.contains("sensor.rate"), "{err}");
        let err =
            parse("sensor:\n  intrinsics: {width: 640, height: 480, fx: 0, fy: 1, cx: 0, cy: 0}\n")
                .unwrap_err()
                .to_string();
        assert!(err.contains("fx = 0"), "{err}");
    }

    #[test]
    fn oni_and_openni2_keys_parse_and_are_checked() {
        let cfg = parse("sensor:\n  source: oni\n  path: rec.oni\n  oni_reader: rust\n  openni2: {width: 320, height: 240, fps: 60}\n").unwrap();
        assert_eq!(cfg.source, SourceKind::Oni);
        assert_eq!(cfg.oni_reader, OniReaderKind::Rust);
        assert_eq!(
            cfg.openni2,
            VideoModeOptions {
                width: 320,
                height: 240,
                fps: 60
            }
        );
        assert_eq!(
            SensorConfig::default().openni2,
            VideoModeOptions {
                width: 640,
                height: 480,
                fps: 30
            }
        );
        assert_eq!(SensorConfig::default().oni_reader, OniReaderKind::Auto);
        let err = parse("sensor:\n  openni2: {fps: 0}\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("`sensor.openni2.fps` = 0"), "{err}");
        let err = parse("sensor:\n  oni_reader: libjpeg\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("oni_reader"), "{err}");
    }

    #[test]
    fn missing_paths_are_named() {
        for (kind, what) in [
            (SourceKind::Oni, "an .oni recording"),
            (SourceKind::Tum, "TUM"),
        ] {
            let cfg = SensorConfig {
                source: kind,
                ..Default::default()
            };
            let err = open_source(&cfg).err().unwrap().to_string();
            assert!(err.contains("sensor.path") && err.contains(what), "{err}");
        }
    }
}
