//! Renders the `desk` scene at the poses of the Mitsuba 3 reference sequence and reports how
//! depth and colour agree, and the render time per frame:
//! `cargo run --release -p arlight-synth --example compare_mitsuba [-- SPP [FRAMES...]]`.
use anyhow::{Context, Result};
use arlight_core::pose::read_tum_trajectory;
use arlight_synth::render::srgb_to_linear;
use arlight_synth::{RenderSettings, Renderer, Scene};
use std::path::Path;

fn main() -> Result<()> {
    let dir = arlight_core::test_data::mitsuba_sequence();
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let spp = args
        .first()
        .copied()
        .unwrap_or(RenderSettings::default().spp as usize) as u32;
    let frames = if args.len() > 1 {
        args[1..].to_vec()
    } else {
        vec![0, 15, 29]
    };
    let poses = read_tum_trajectory(&dir.join("groundtruth.txt"))?;
    let settings = RenderSettings {
        spp,
        ..RenderSettings::default()
    };
    let renderer = Renderer::new(Scene::load("desk")?, "front_left", poses.len(), settings)?;
    for i in frames {
        let pose = poses.get(i).context("frame index beyond the reference")?;
        let t0 = std::time::Instant::now();
        let ours = renderer.render_at(i, pose.t_world_camera);
        let secs = t0.elapsed().as_secs_f64();
        let name = format!("{:.6}.png", pose.stamp);
        let depth = image::open(dir.join("depth").join(&name))?.into_luma16();
        let rgb = image::open(dir.join("rgb").join(&name))?.into_rgb8();
        let ours_d = ours.depth.to_u16(5000.0);
        let (mut both, mut within_1mm, mut mismatch_valid) = (0usize, 0usize, 0usize);
        for (a, b) in ours_d.iter().zip(depth.as_raw()) {
            if (*a == 0) != (*b == 0) {
                mismatch_valid += 1;
            } else if *a != 0 {
                both += 1;
                within_1mm += ((*a as i32 - *b as i32).abs() <= 5) as usize;
            }
        }
        let (mut mad, mut mad_lin, mut sum_ours, mut sum_ref) = (0f64, 0f64, 0f64, 0f64);
        for (a, b) in ours.color.as_slice().iter().zip(rgb.pixels()) {
            for (x, y) in a.iter().zip(b.0) {
                mad += (*x as f64 - y as f64).abs();
                mad_lin += (srgb_to_linear(*x) - srgb_to_linear(y)).abs() as f64;
                sum_ours += *x as f64;
                sum_ref += y as f64;
            }
        }
        let n = (ours.color.len() * 3) as f64;
        println!(
            "frame {i}: {secs:.2} s at {spp} spp; depth: {:.4}% of {both} pixels within 1 mm, {mismatch_valid} valid/invalid mismatches; \
             colour MAD {:.2} sRGB levels (linear {:.4}), mean {:.1} vs Mitsuba {:.1}",
            100.0 * within_1mm as f64 / both.max(1) as f64,
            mad / n,
            mad_lin / n,
            sum_ours / n,
            sum_ref / n
        );
        if let Some(out) = std::env::var_os("SYNTH_DUMP") {
            let raw: Vec<u8> = ours.color.as_slice().iter().flatten().copied().collect();
            image::RgbImage::from_raw(ours.color.width(), ours.color.height(), raw)
                .context("image size")?
                .save(Path::new(&out).join(format!("ours_{i}.png")))?;
        }
    }
    Ok(())
}
