//! OpenNI2's `Dummy` test device through the `openni2` source, in a test process of its own: the
//! Dummy driver's streams cannot be stopped without crashing (module `openni2::device`: they are
//! left running until the process exits), and such a thread running beside the other OpenNI2
//! tests (the file driver's players) is the likeliest cause of the SIGSEGV that once ended the
//! `oni` test binary in a CI rehearsal, when this test still lived there. Without the driver it
//! skips, and fails under `CI=true` ([`arlight_core::skip`]).
#![cfg(feature = "openni2")]
use arlight_core::skip::skip;
use arlight_sensor::{FrameSource, OpenNi2Source, VideoModeOptions};
use std::path::Path;

const DUMMY_DRIVER: &str = "/usr/lib/x86_64-linux-gnu/OpenNI2/Drivers/libDummyDevice.so";

#[test]
fn dummy_device_smoke() {
    if !Path::new(DUMMY_DRIVER).exists() {
        return skip(
            "dummy_device_smoke",
            &format!("OpenNI2's Dummy driver {DUMMY_DRIVER} is not installed: apt-get install libopenni2-0"),
        );
    }
    // A mode the device does not list is refused with the modes it does.
    let err = OpenNi2Source::open_device(Some("Dummy"), VideoModeOptions::default(), None)
        .err()
        .unwrap()
        .to_string();
    assert!(
        err.contains("640x480@30") && err.contains("320x240@30"),
        "{err}"
    );
    let mode = VideoModeOptions {
        width: 320,
        height: 240,
        fps: 30,
    };
    let mut dev = OpenNi2Source::open_device(Some("Dummy"), mode, None).unwrap();
    let k = dev.intrinsics();
    assert_eq!((k.width, k.height), (320, 240));
    assert!(k.fx > 0.0 && k.fy > 0.0, "{k:?}");
    assert_eq!(dev.len_hint(), None, "a live device has no length");
    for _ in 0..3 {
        let f = dev.next_frame().unwrap().expect("a live device never ends");
        assert_eq!((f.color.width(), f.depth.width()), (320, 320));
        assert!(f.depth.valid_count() > 0, "the Dummy device draws depth");
        let now = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap()
            .as_secs_f64();
        assert!(
            (now - f.stamp.secs_f64()).abs() < 5.0,
            "live frames carry the host clock: {} vs {now}",
            f.stamp
        );
    }
}
