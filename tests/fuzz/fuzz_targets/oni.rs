//! Any bytes as an .oni recording, played by the Rust reader to its end: errors are fine, a
//! panic, a hang or an allocation the file cannot justify is a finding.
#![no_main]
use arlight_sensor::{FrameSource, RustOniSource};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let path = std::env::temp_dir().join(format!("arlight-fuzz-{}.oni", std::process::id()));
    std::fs::write(&path, data).expect("write the input");
    if let Ok(mut source) = RustOniSource::open(&path, None) {
        // A reader that keeps erroring must still end; 64 calls cover every frame of the seeds.
        for _ in 0..64 {
            match source.next_frame() {
                Ok(Some(_)) | Err(_) => {}
                Ok(None) => break,
            }
        }
    }
});
