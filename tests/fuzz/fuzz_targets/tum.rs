//! Any bytes as a TUM folder's text files: the input is split at 0xFF bytes into
//! calibration.yaml, rgb.txt, depth.txt and associations.txt (missing parts: no such file),
//! beside one valid 4×3 color and depth PNG; the folder is opened and played to its end.
#![no_main]
use arlight_sensor::{FrameSource, TumOptions, TumSource};
use libfuzzer_sys::fuzz_target;

const FILES: [&str; 4] = [
    "calibration.yaml",
    "rgb.txt",
    "depth.txt",
    "associations.txt",
];

fuzz_target!(|data: &[u8]| {
    let dir = std::env::temp_dir().join(format!("arlight-fuzz-tum-{}", std::process::id()));
    for sub in ["", "rgb", "depth"] {
        std::fs::create_dir_all(dir.join(sub)).expect("create the folder");
    }
    let png = |name: &str, gray: bool| {
        let path = dir.join(name);
        if !path.exists() {
            let img: image::DynamicImage = if gray {
                image::ImageBuffer::<image::Luma<u16>, _>::from_pixel(4, 3, image::Luma([5000]))
                    .into()
            } else {
                image::RgbImage::from_pixel(4, 3, image::Rgb([120, 60, 30])).into()
            };
            img.save(&path).expect("write a seed image");
        }
    };
    png("rgb/1.png", false);
    png("depth/1.png", true);
    let mut parts = data.split(|&b| b == 0xFF);
    for name in FILES {
        let path = dir.join(name);
        match parts.next() {
            Some(text) => std::fs::write(&path, text).expect("write a list"),
            None => {
                let _ = std::fs::remove_file(&path);
            }
        }
    }
    if let Ok(mut source) = TumSource::open(&dir, &TumOptions::default()) {
        for _ in 0..64 {
            match source.next_frame() {
                Ok(Some(_)) | Err(_) => {}
                Ok(None) => break,
            }
        }
    }
});
