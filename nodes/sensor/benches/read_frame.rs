//! Per-frame cost of the `tum` source and of the topic encodings at 640×480, on the Mitsuba
//! reference sequence: the budget the sensor node spends before the first stage sees a frame.
use arlight_sensor::encoding::{color_rgb8, depth_16uc1_mm, depth_32fc1_m};
use arlight_sensor::{TumOptions, TumSource};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::path::Path;

fn bench(c: &mut Criterion) {
    let folder =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/mitsuba/desk_front_left");
    let src = TumSource::open(&folder, &TumOptions::default()).expect("Mitsuba reference folder");
    c.bench_function("tum_read_frame_640x480", |b| {
        b.iter(|| src.read_frame(black_box(0)).expect("frame 0"))
    });
    let frame = src.read_frame(0).expect("frame 0").expect("frame 0");
    c.bench_function("encode_16uc1_mm", |b| {
        b.iter(|| depth_16uc1_mm(black_box(&frame.depth)))
    });
    c.bench_function("encode_32fc1_m", |b| {
        b.iter(|| depth_32fc1_m(black_box(&frame.depth)))
    });
    c.bench_function("encode_rgb8", |b| {
        b.iter(|| color_rgb8(black_box(&frame.color)))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
