//! Any text as a parameter file, read the way the nodes read their sections: a parse error or
//! a refused value is fine, a panic or a hang is a finding.
#![no_main]
use arlight_core::config::{ConfigFile, SECTIONS};
use arlight_sensor::SensorConfig;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(file) = ConfigFile::parse(text, std::path::Path::new("fuzz.yaml")) {
        let _ = SensorConfig::load(&file);
        for section in SECTIONS {
            let _ = file.section::<serde_yaml::Value>(section);
        }
    }
});
