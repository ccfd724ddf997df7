//! The OpenNI2 source itself: opening a device or a recording, configuring its streams,
//! pairing depth and color frames.
use super::ffi::*;
use super::VideoModeOptions;
use crate::frame::{FrameSource, RgbdFrame};
use crate::oni::source::to_frame;
use crate::oni::OniReader;
use crate::SourceError;
use arlight_core::Intrinsics;
use openni2_sys as sys;
use std::os::raw::c_int;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};
/// Horizontal and vertical field of view of PrimeSense's color camera (radians), assumed for
/// devices that report none (OpenNI2's Dummy device).
const PRIMESENSE_FOV: (f64, f64) = (1.0210176, 0.7958701);

/// The URIs OpenNI2's Dummy driver answers (its `tryDevice`).
const DUMMY_DRIVER_URIS: [&str; 3] = ["Dummy", "Oz", "PingPong"];

/// How long to wait for a frame before calling the device silent or the recording ended.
const FRAME_TIMEOUT_MS: c_int = 2000;

/// How long after the last frame read a recording's streams wait before they are destroyed:
/// time for the file driver's thread to read on to the next frame's record and park there (see
/// [`OpenNi2Source::open_recording`]); it needs a few milliseconds.
const PLAYER_PARK_TIME: Duration = Duration::from_millis(100);

/// A live OpenNI2 device or an .oni recording played by OpenNI2.
pub struct OpenNi2Source {
    // Field order is drop order: the streams go before their device.
    depth: StreamHandle,
    color: StreamHandle,
    device: DeviceHandle,
    /// The device URI or the recording's path, for messages.
    what: String,
    /// Set for recordings: reopened by `rewind`.
    recording: Option<PathBuf>,
    camera: Intrinsics,
    frames: Option<usize>,
    delivered: usize,
    ended: bool,
    pending_depth: Option<Vec<u16>>,
    pending_color: Option<(u64, Vec<[u8; 3]>)>,
    /// When the last frame was read (recordings wait `PLAYER_PARK_TIME` after it to close).
    last_read: Option<Instant>,
    /// OpenNI2's Dummy driver stops a stream by clearing a flag and deletes it under its still
    /// running thread (DummyDevice.cpp `stop`/`destroyStream`), which crashes the process; its
    /// streams are therefore left open until the process exits.
    leak_on_drop: bool,
}

impl Drop for OpenNi2Source {
    fn drop(&mut self) {
        if self.leak_on_drop {
            for h in [&mut self.depth, &mut self.color] {
                h.0 = std::ptr::null_mut();
            }
            self.device.0 = std::ptr::null_mut();
        } else {
            self.let_player_park();
        }
    }
}

// SAFETY: the handles are used from one thread at a time (the source is moved, not shared);
// OpenNI2's C API may be called from any thread.
unsafe impl Send for OpenNi2Source {}

impl OpenNi2Source {
    /// Opens the device at `uri` (`None` or empty: the first device) in `mode`, with depth
    /// registered to color, depth/color sync on and mirroring off.
    /// `camera` overrides the pinhole model made from the device's field of view.
    pub fn open_device(
        uri: Option<&str>,
        mode: VideoModeOptions,
        camera: Option<Intrinsics>,
    ) -> Result<Self, SourceError> {
        initialize()?;
        let uri = uri.filter(|u| !u.is_empty());
        let what = uri
            .map(str::to_string)
            .unwrap_or_else(|| "first device".into());
        let device = open(uri).map_err(|e| {
            let listed = device_uris().map(|l| if l.is_empty() { "none".to_string() } else { l.join(", ") });
            let listed = listed.unwrap_or_else(|e| e.to_string());
            let named = uri.map(|u| format!("device `{u}`")).unwrap_or_else(|| "the first device".into());
            SourceError::OpenNi2(format!(
                "cannot open {named} ({e}); devices present: {listed}. Set `sensor.path` to one of them (empty = first), or `Dummy` for OpenNI2's test device"
            ))
        })?;
        // Filled in from the field of view once the streams exist.
        let unknown = Intrinsics {
            width: mode.width,
            height: mode.height,
            fx: 0.0,
            fy: 0.0,
            cx: 0.0,
            cy: 0.0,
        };
        let mut source = Self::with_streams(device, what, None, unknown, |stream, format| {
            let wanted = sys::OniVideoMode {
                pixelFormat: format,
                resolutionX: mode.width as c_int,
                resolutionY: mode.height as c_int,
                fps: mode.fps as c_int,
            };
            // Some drivers (the Dummy device) refuse any set, even of the mode they run in.
            let current = stream_video_mode(stream);
            let same = current.is_some_and(|m| {
                (m.pixelFormat, m.resolutionX, m.resolutionY, m.fps)
                    == (
                        wanted.pixelFormat,
                        wanted.resolutionX,
                        wanted.resolutionY,
                        wanted.fps,
                    )
            });
            if same {
                return Ok(());
            }
            set_stream(stream, sys::ONI_STREAM_PROPERTY_VIDEO_MODE, &wanted).map_err(|e| {
                format!(
                    "the device refuses video mode {}x{}@{} ({e}); set `sensor.openni2.width/height/fps` to a mode it lists: {}",
                    mode.width, mode.height, mode.fps, supported_modes(stream)
                )
            })?;
            if set_stream(stream, sys::ONI_STREAM_PROPERTY_MIRRORING, &(0 as c_int)).is_err() {
                tracing::warn!("OpenNI2 device cannot turn mirroring off; images may be mirrored");
            }
            Ok(())
        })?;
        let registration: c_int = sys::ONI_IMAGE_REGISTRATION_DEPTH_TO_COLOR;
        if let Err(e) = set_device(
            &source.device,
            sys::ONI_DEVICE_PROPERTY_IMAGE_REGISTRATION,
            &registration,
        ) {
            tracing::warn!(device = %source.what, "device cannot register depth to color ({e}); depth and color pixels may not line up");
        }
        // SAFETY: a live device handle.
        if unsafe { sys::oniDeviceEnableDepthColorSync(source.device.0) } != sys::ONI_STATUS_OK {
            tracing::warn!(device = %source.what, "device cannot sync depth and color frames ({})", last_error());
        }
        // The camera from the color stream's field of view, principal point at the centre.
        let hfov = stream_f32(&source.color, sys::ONI_STREAM_PROPERTY_HORIZONTAL_FOV)
            .unwrap_or(f32::NAN) as f64;
        let vfov = stream_f32(&source.color, sys::ONI_STREAM_PROPERTY_VERTICAL_FOV)
            .unwrap_or(f32::NAN) as f64;
        let info = crate::oni::StreamInfo {
            width: mode.width,
            height: mode.height,
            fov: Some((hfov, vfov)),
            ..Default::default()
        };
        if let Some(k) = camera.filter(|k| (k.width, k.height) != (mode.width, mode.height)) {
            return Err(SourceError::OpenNi2(format!(
                "`sensor.intrinsics` is {}x{} but the video mode is {}x{}: make them agree",
                k.width, k.height, mode.width, mode.height
            )));
        }
        let (hfov, vfov) = if hfov.is_finite() && vfov.is_finite() {
            (hfov, vfov)
        } else {
            tracing::warn!(device = %source.what, "device reports no field of view; assuming PrimeSense's 58.5°×45.6° (set `sensor.intrinsics` for the exact camera)");
            (PRIMESENSE_FOV.0, PRIMESENSE_FOV.1)
        };
        let info = crate::oni::StreamInfo {
            fov: Some((hfov, vfov)),
            ..info
        };
        source.camera = camera.or_else(|| info.camera()).filter(|k| k.fx > 0.0 && k.fy > 0.0).ok_or_else(|| {
            SourceError::OpenNi2(format!("device `{}` reports no field of view ({hfov}, {vfov}): set `sensor.intrinsics`", source.what))
        })?;
        source.start()?;
        source.leak_on_drop = uri.is_some_and(|u| DUMMY_DRIVER_URIS.contains(&u));
        Ok(source)
    }

    /// Plays `path` with OpenNI2's file driver, one frame per request (playback speed −1, so
    /// nothing is dropped and the pacer alone sets the speed), ending after the file's frame
    /// count.
    ///
    /// The file driver's own repeat is on where the count is known (this source still ends
    /// after one pass; `rewind` reopens the file), because of how that driver tears down. Its
    /// playback thread (libOniFile `PlayerDevice::MainLoop`) walks the device's
    /// stream list without a lock and reads each stream's started flag between records, and
    /// `oniStreamDestroy` unlinks and deletes the stream, also without a lock: a stream destroyed
    /// while the thread is between records is a use-after-free (SIGSEGV in that thread, seen in
    /// 3 of 5 CI rehearsals). Between records the thread stays only briefly, except at the end
    /// of a file played without repeat, where every further read fails at once and the thread
    /// spins through that walk without pause until the device closes. With repeat it rewinds
    /// instead and parks waiting for the next manual trigger, like after every frame, so the
    /// streams are destroyed only while it is parked, [`PLAYER_PARK_TIME`] after the last frame
    /// read. Closing the device first is no way out: OpenNI2's core then frees the streams'
    /// frame services before the driver stops its thread, which is still delivering a frame.
    /// A damaged file also makes the thread spin at the damage; such files belong to the Rust
    /// reader.
    pub fn open_recording(path: &Path, camera: Option<Intrinsics>) -> Result<Self, SourceError> {
        initialize()?;
        // The file's own description gives the exact camera and the frame count.
        let info = OniReader::open_streams(path)?;
        let camera = camera.or_else(|| info.color.camera()).ok_or_else(|| crate::oni::OniError::Unsupported {
            path: path.to_path_buf(),
            reason: "the recording has no field of view for its color stream: set `sensor.intrinsics`".into(),
        })?;
        let uri = path.to_string_lossy().into_owned();
        let device = open(Some(&uri)).map_err(|e| {
            SourceError::OpenNi2(format!(
                "cannot play {uri} ({e}); check that it is an .oni file"
            ))
        })?;
        let manual: f32 = -1.0;
        set_device(&device, sys::ONI_DEVICE_PROPERTY_PLAYBACK_SPEED, &manual).map_err(|e| {
            SourceError::OpenNi2(format!("{uri}: cannot set manual playback ({e})"))
        })?;
        let mut source =
            Self::with_streams(device, uri, Some(path.to_path_buf()), camera, |_, _| Ok(()))?;
        let counted = |s: &StreamHandle| {
            stream_i32(s, sys::ONI_STREAM_PROPERTY_NUMBER_OF_FRAMES).filter(|&n| n > 0)
        };
        source.frames = match (counted(&source.depth), counted(&source.color)) {
            (Some(d), Some(c)) => Some(d.min(c) as usize),
            _ => info.frames().map(|n| n as usize),
        };
        // Without a count the source could not tell a second pass from the first.
        let repeat = c_int::from(source.frames.is_some());
        set_device(
            &source.device,
            sys::ONI_DEVICE_PROPERTY_PLAYBACK_REPEAT_ENABLED,
            &repeat,
        )
        .map_err(|e| {
            SourceError::OpenNi2(format!("{}: cannot set playback repeat ({e})", source.what))
        })?;
        source.start()?;
        Ok(source)
    }

    /// Creates both streams on `device`, configured by `setup`.
    fn with_streams(
        device: DeviceHandle,
        what: String,
        recording: Option<PathBuf>,
        camera: Intrinsics,
        setup: impl Fn(&StreamHandle, sys::OniPixelFormat) -> Result<(), String>,
    ) -> Result<Self, SourceError> {
        let create = |kind: sys::OniSensorType, format: sys::OniPixelFormat, name: &str| {
            let mut handle: sys::OniStreamHandle = std::ptr::null_mut();
            // SAFETY: a live device; OpenNI2 writes the new stream's handle.
            let status = unsafe { sys::oniDeviceCreateStream(device.0, kind, &mut handle) };
            if status != sys::ONI_STATUS_OK || handle.is_null() {
                return Err(SourceError::OpenNi2(format!(
                    "`{what}` has no {name} stream ({})",
                    last_error()
                )));
            }
            let stream = StreamHandle(handle);
            setup(&stream, format)
                .map_err(|e| SourceError::OpenNi2(format!("`{what}` {name}: {e}")))?;
            Ok(stream)
        };
        let depth = create(
            sys::ONI_SENSOR_DEPTH,
            sys::ONI_PIXEL_FORMAT_DEPTH_1_MM,
            "depth",
        )?;
        let color = create(sys::ONI_SENSOR_COLOR, sys::ONI_PIXEL_FORMAT_RGB888, "color")?;
        Ok(Self {
            depth,
            color,
            device,
            what,
            recording,
            camera,
            frames: None,
            delivered: 0,
            ended: false,
            pending_depth: None,
            pending_color: None,
            last_read: None,
            leak_on_drop: false,
        })
    }

    fn start(&self) -> Result<(), SourceError> {
        for (stream, name) in [(&self.depth, "depth"), (&self.color, "color")] {
            // SAFETY: a live stream handle.
            if unsafe { sys::oniStreamStart(stream.0) } != sys::ONI_STATUS_OK {
                return Err(SourceError::OpenNi2(format!(
                    "`{}` {name} stream does not start ({})",
                    self.what,
                    last_error()
                )));
            }
        }
        Ok(())
    }

    /// Waits for the next frame of either stream; `None` on timeout.
    fn next_raw(&mut self) -> Result<Option<Decoded>, String> {
        let mut handles = [self.depth.0, self.color.0];
        let mut index: c_int = -1;
        // SAFETY: two live stream handles; OpenNI2 writes the ready stream's index. In manual
        // playback this call is also what asks the file driver for the next record.
        let status = unsafe {
            sys::oniWaitForAnyStream(handles.as_mut_ptr(), 2, &mut index, FRAME_TIMEOUT_MS)
        };
        if status != sys::ONI_STATUS_OK {
            return Ok(None);
        }
        let stream = handles
            .get(index as usize)
            .copied()
            .ok_or("OpenNI2 named no ready stream")?;
        let raw = read_raw(stream)?;
        self.last_read = Some(Instant::now());
        decode(raw, &self.camera).map(Some)
    }

    /// Waits until a recording's playback thread has had `PLAYER_PARK_TIME` since the last
    /// frame read to park, before its streams are destroyed (see `open_recording`).
    fn let_player_park(&self) {
        if self.recording.is_none() {
            return;
        }
        if let Some(left) = self
            .last_read
            .map(|t| PLAYER_PARK_TIME.saturating_sub(t.elapsed()))
        {
            std::thread::sleep(left);
        }
    }
}

impl FrameSource for OpenNi2Source {
    fn intrinsics(&self) -> Intrinsics {
        self.camera
    }

    fn next_frame(&mut self) -> Result<Option<RgbdFrame>, SourceError> {
        if self.ended || self.frames.is_some_and(|n| self.delivered >= n) {
            return Ok(None);
        }
        loop {
            match self.next_raw() {
                Ok(Some(Decoded::Depth(d))) => self.pending_depth = Some(d),
                Ok(Some(Decoded::Color(ts, c))) => self.pending_color = Some((ts, c)),
                Ok(None) if self.recording.is_some() => {
                    self.ended = true;
                    return Err(SourceError::OpenNi2(format!(
                        "{}: no frame within {} ms after frame {}{}; the recording is damaged or cut short there",
                        self.what,
                        FRAME_TIMEOUT_MS,
                        self.delivered,
                        self.frames.map(|n| format!(" of {n}")).unwrap_or_default()
                    )));
                }
                Ok(None) => {
                    return Err(SourceError::OpenNi2(format!(
                        "device `{}` sent no frame within {FRAME_TIMEOUT_MS} ms; check its cable and power",
                        self.what
                    )))
                }
                Err(e) => return Err(SourceError::OpenNi2(format!("{}: {e}; frame skipped", self.what))),
            }
            if self.pending_depth.is_none() || self.pending_color.is_none() {
                continue;
            }
            if let (Some(d), Some((ts, c))) = (self.pending_depth.take(), self.pending_color.take())
            {
                self.delivered += 1;
                // Live frames carry the device clock; stamp them with the host's clock so they
                // line up with the rest of the ROS graph. Recordings keep their own stamps.
                let ts = if self.recording.is_some() {
                    ts
                } else {
                    SystemTime::now()
                        .duration_since(UNIX_EPOCH)
                        .map(|d| d.as_micros() as u64)
                        .unwrap_or(ts)
                };
                return to_frame(&self.camera, ts, &d, c).map(Some);
            }
        }
    }

    fn len_hint(&self) -> Option<usize> {
        self.frames
    }

    fn rewind(&mut self) -> Result<(), SourceError> {
        let Some(path) = self.recording.clone() else {
            return Ok(());
        };
        // Close this player before opening the file again: OpenNI2 hands the device of a
        // recording that is still open back instead of a fresh one at its first frame.
        self.let_player_park();
        drop(std::mem::replace(
            &mut self.depth,
            StreamHandle(std::ptr::null_mut()),
        ));
        drop(std::mem::replace(
            &mut self.color,
            StreamHandle(std::ptr::null_mut()),
        ));
        drop(std::mem::replace(
            &mut self.device,
            DeviceHandle(std::ptr::null_mut()),
        ));
        self.ended = true;
        *self = Self::open_recording(&path, Some(self.camera))?;
        Ok(())
    }
}
