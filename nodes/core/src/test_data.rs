//! Where the shared test data is: the Mitsuba 3 reference sequence (a path tracer nobody here
//! wrote; exact pose, depth and lamp) beside the checkout in `../shared/data/mitsuba/`, read by the
//! crates' tests, benches and examples from this one place.
use std::path::PathBuf;

/// `../shared/data/mitsuba/desk_front_left`: the desk lit from the front left, 30 frames.
pub fn mitsuba_sequence() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/mitsuba/desk_front_left")
}
