//! Helpers shared by the behaviour tests: the Mitsuba reference folder and small cameras.
#![allow(dead_code)]
use arlight_core::Intrinsics;
use std::path::PathBuf;

/// `../shared/data/mitsuba/desk_front_left`, the Mitsuba 3 reference sequence.
pub fn mitsuba_dir() -> PathBuf {
    arlight_core::test_data::mitsuba_sequence()
}

/// The Kinect VGA camera at pyramid level `level` (each level halves the size, same field of view),
/// so debug-profile tests stay fast.
pub fn small_camera(level: u32) -> Intrinsics {
    Intrinsics::kinect_vga().downsampled(level)
}
