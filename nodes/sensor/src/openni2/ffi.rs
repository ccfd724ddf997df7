//! The FFI side of the OpenNI2 source: initialisation, owned device and stream handles,
//! property access, and reading a frame into memory we own. Each `unsafe` block says why it is
//! sound; nothing here panics.
use crate::SourceError;
use arlight_core::Intrinsics;
use openni2_sys as sys;
use std::ffi::CStr;
use std::os::raw::{c_int, c_void};
use std::sync::OnceLock;

/// Initialises OpenNI2 once per process (its context is global; shutting it down and
/// initialising again is not reliable); `Err` says why it cannot load.
pub fn initialize() -> Result<(), SourceError> {
    static INIT: OnceLock<Result<(), String>> = OnceLock::new();
    INIT.get_or_init(|| openni2::init().map_err(|e| format!("cannot initialise: {e}")))
        .clone()
        .map_err(|e| {
            SourceError::OpenNi2(format!("{e}; is libopenni2-0 installed (tools/setup.sh)?"))
        })
}

/// The URIs of the devices OpenNI2 sees now (the file driver's recordings are not listed).
pub fn device_uris() -> Result<Vec<String>, SourceError> {
    initialize()?;
    let mut list: *mut sys::OniDeviceInfo = std::ptr::null_mut();
    let mut count: c_int = 0;
    // SAFETY: OpenNI2 allocates `count` entries at `list`; we read them and release the list.
    unsafe {
        if sys::oniGetDeviceList(&mut list, &mut count) != sys::ONI_STATUS_OK || list.is_null() {
            return Err(SourceError::OpenNi2(format!(
                "cannot list devices: {}",
                last_error()
            )));
        }
        let infos = std::slice::from_raw_parts(list, count.max(0) as usize);
        let uris = infos
            .iter()
            .map(|i| {
                CStr::from_ptr(i.uri.as_ptr())
                    .to_string_lossy()
                    .into_owned()
            })
            .collect();
        sys::oniReleaseDeviceList(list);
        Ok(uris)
    }
}

pub(super) fn last_error() -> String {
    // SAFETY: OpenNI2 returns a NUL-terminated string it owns (possibly empty), or null.
    let text = unsafe {
        let p = sys::oniGetExtendedError();
        if p.is_null() {
            String::new()
        } else {
            CStr::from_ptr(p).to_string_lossy().into_owned()
        }
    };
    let text = text.trim().replace('\n', "; ");
    if text.is_empty() {
        "no details from OpenNI2".into()
    } else {
        text
    }
}

/// One frame as copied out of OpenNI2, before it is trusted.
pub(super) struct RawFrame {
    pixel_format: c_int,
    width: u32,
    height: u32,
    timestamp: u64,
    data: Vec<u8>,
}

/// Reads the stream's waiting frame and releases it at once; nothing of OpenNI2's memory
/// outlives this call.
pub(super) fn read_raw(stream: sys::OniStreamHandle) -> Result<RawFrame, String> {
    let mut frame: *mut sys::OniFrame = std::ptr::null_mut();
    // SAFETY: `stream` is a live stream handle owned by the caller; on success OpenNI2 hands us
    // a frame whose `data` holds `dataSize` bytes until `oniFrameRelease`.
    unsafe {
        if sys::oniStreamReadFrame(stream, &mut frame) != sys::ONI_STATUS_OK || frame.is_null() {
            return Err(format!("cannot read a frame: {}", last_error()));
        }
        let f = &*frame;
        let size = f.dataSize.max(0) as usize;
        let data = if f.data.is_null() {
            Vec::new()
        } else {
            std::slice::from_raw_parts(f.data as *const u8, size).to_vec()
        };
        let raw = RawFrame {
            pixel_format: f.videoMode.pixelFormat,
            width: f.width.max(0) as u32,
            height: f.height.max(0) as u32,
            timestamp: f.timestamp,
            data,
        };
        sys::oniFrameRelease(frame);
        Ok(raw)
    }
}

/// Checks a frame's format and size and converts it; an unknown format is an error naming it.
pub(super) fn decode(raw: RawFrame, camera: &Intrinsics) -> Result<Decoded, String> {
    let (w, h) = (camera.width, camera.height);
    if (raw.width, raw.height) != (w, h) {
        return Err(format!(
            "a frame is {}x{}, the stream is {w}x{h}",
            raw.width, raw.height
        ));
    }
    let pixels = w as usize * h as usize;
    match raw.pixel_format {
        sys::ONI_PIXEL_FORMAT_DEPTH_1_MM | sys::ONI_PIXEL_FORMAT_DEPTH_100_UM if raw.data.len() == pixels * 2 => {
            let step = if raw.pixel_format == sys::ONI_PIXEL_FORMAT_DEPTH_1_MM { 1 } else { 10 };
            let mm = raw.data.chunks_exact(2).map(|b| u16::from_le_bytes([b[0], b[1]]) / step).collect();
            Ok(Decoded::Depth(mm))
        }
        sys::ONI_PIXEL_FORMAT_RGB888 if raw.data.len() == pixels * 3 => {
            Ok(Decoded::Color(raw.timestamp, raw.data.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect()))
        }
        f @ (sys::ONI_PIXEL_FORMAT_DEPTH_1_MM | sys::ONI_PIXEL_FORMAT_DEPTH_100_UM | sys::ONI_PIXEL_FORMAT_RGB888) => Err(format!(
            "a frame of pixel format {f} holds {} bytes, {w}x{h} needs {}",
            raw.data.len(),
            pixels * if f == sys::ONI_PIXEL_FORMAT_RGB888 { 3 } else { 2 }
        )),
        other => Err(format!(
            "a frame has pixel format {other}, which arlight does not read (it reads DEPTH_1_MM, DEPTH_100_UM and RGB888)"
        )),
    }
}

pub(super) enum Decoded {
    Depth(Vec<u16>),
    Color(u64, Vec<[u8; 3]>),
}

/// An open device; closed on drop. The `openni2` crate's `Device` keeps its handle private,
/// and device properties (repeat, registration) need it, so the device is held here.
pub(super) struct DeviceHandle(pub(super) sys::OniDeviceHandle);

impl Drop for DeviceHandle {
    fn drop(&mut self) {
        if self.0.is_null() {
            return;
        }
        // SAFETY: opened by oniDeviceOpen, closed once, after its streams (field order).
        unsafe { sys::oniDeviceClose(self.0) };
    }
}

/// A created stream; stopped and destroyed on drop, before its device is closed (a recording's
/// only once the file driver's thread is parked: `OpenNi2Source::open_recording`).
pub(super) struct StreamHandle(pub(super) sys::OniStreamHandle);

impl Drop for StreamHandle {
    fn drop(&mut self) {
        if self.0.is_null() {
            return;
        }
        // SAFETY: created by oniDeviceCreateStream and destroyed once.
        unsafe {
            sys::oniStreamStop(self.0);
            sys::oniStreamDestroy(self.0);
        }
    }
}

pub(super) fn status_to_result(status: sys::OniStatus) -> Result<(), String> {
    if status == sys::ONI_STATUS_OK {
        Ok(())
    } else {
        Err(last_error())
    }
}

/// Sets a device property of `size_of::<T>()` bytes.
pub(super) fn set_device<T>(d: &DeviceHandle, property: c_int, value: &T) -> Result<(), String> {
    let size = std::mem::size_of::<T>() as c_int;
    // SAFETY: `value` is valid for `size` bytes during the call; the handle is live.
    status_to_result(unsafe {
        sys::oniDeviceSetProperty(d.0, property, value as *const T as *const c_void, size)
    })
}

/// Sets a stream property of `size_of::<T>()` bytes.
pub(super) fn set_stream<T>(s: &StreamHandle, property: c_int, value: &T) -> Result<(), String> {
    let size = std::mem::size_of::<T>() as c_int;
    // SAFETY: as above.
    status_to_result(unsafe {
        sys::oniStreamSetProperty(s.0, property, value as *const T as *const c_void, size)
    })
}

pub(super) fn stream_f32(s: &StreamHandle, property: c_int) -> Option<f32> {
    let mut v: f32 = f32::NAN;
    let mut size = std::mem::size_of::<f32>() as c_int;
    // SAFETY: a 4-byte out value for a float property of a live stream.
    let status = unsafe {
        sys::oniStreamGetProperty(s.0, property, &mut v as *mut f32 as *mut c_void, &mut size)
    };
    (status == sys::ONI_STATUS_OK).then_some(v)
}

pub(super) fn stream_video_mode(s: &StreamHandle) -> Option<sys::OniVideoMode> {
    let mut v = sys::OniVideoMode {
        pixelFormat: 0,
        resolutionX: 0,
        resolutionY: 0,
        fps: 0,
    };
    let mut size = std::mem::size_of::<sys::OniVideoMode>() as c_int;
    // SAFETY: an out value of the property's size for a live stream.
    let status = unsafe {
        sys::oniStreamGetProperty(
            s.0,
            sys::ONI_STREAM_PROPERTY_VIDEO_MODE,
            &mut v as *mut sys::OniVideoMode as *mut c_void,
            &mut size,
        )
    };
    (status == sys::ONI_STATUS_OK).then_some(v)
}

pub(super) fn stream_i32(s: &StreamHandle, property: c_int) -> Option<i32> {
    let mut v: c_int = 0;
    let mut size = std::mem::size_of::<c_int>() as c_int;
    // SAFETY: a 4-byte out value for an int property of a live stream.
    let status = unsafe {
        sys::oniStreamGetProperty(
            s.0,
            property,
            &mut v as *mut c_int as *mut c_void,
            &mut size,
        )
    };
    (status == sys::ONI_STATUS_OK).then_some(v)
}

/// The modes a stream lists, for the message when the asked-for mode is refused.
pub(super) fn supported_modes(s: &StreamHandle) -> String {
    // SAFETY: OpenNI2 owns the info and its mode array for the stream's lifetime.
    let modes = unsafe {
        let info = sys::oniStreamGetSensorInfo(s.0);
        if info.is_null() || (*info).pSupportedVideoModes.is_null() {
            return "(the device does not list them)".into();
        }
        let n = (*info).numSupportedVideoModes.max(0) as usize;
        std::slice::from_raw_parts((*info).pSupportedVideoModes, n).to_vec()
    };
    let text: Vec<String> = modes
        .iter()
        .map(|m| {
            format!(
                "{}x{}@{} format {}",
                m.resolutionX, m.resolutionY, m.fps, m.pixelFormat
            )
        })
        .collect();
    text.join(", ")
}

/// Opens a device or a recording by URI (`None`: the first device).
pub(super) fn open(uri: Option<&str>) -> Result<DeviceHandle, String> {
    let c_uri = uri
        .map(std::ffi::CString::new)
        .transpose()
        .map_err(|_| "the URI contains a NUL byte".to_string())?;
    let mut handle: sys::OniDeviceHandle = std::ptr::null_mut();
    let ptr = c_uri.as_ref().map_or(std::ptr::null(), |c| c.as_ptr());
    // SAFETY: `ptr` is null or a NUL-terminated string alive for the call.
    let status = unsafe { sys::oniDeviceOpen(ptr, &mut handle) };
    if status != sys::ONI_STATUS_OK || handle.is_null() {
        return Err(last_error());
    }
    Ok(DeviceHandle(handle))
}
