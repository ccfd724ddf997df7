//! Per-frame cost of the `tum` source at 640×480 (two PNG decodes), on the Mitsuba
//! reference sequence: the budget the sensor node spends before the first stage sees a frame.
//! Frame 0 alone, and the whole sequence (30 frames, reported per frame), whose frames differ
//! in how well their PNGs compress.
use arlight_sensor::{TumOptions, TumSource};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let folder = arlight_core::test_data::mitsuba_sequence();
    let src = TumSource::open(&folder, &TumOptions::default()).expect("Mitsuba reference folder");
    c.bench_function("tum_read_frame_640x480", |b| {
        b.iter(|| src.read_frame(black_box(0)).expect("frame 0"))
    });
    let frames = src.pairs().len();
    let mut group = c.benchmark_group("tum_read_sequence_640x480");
    group.throughput(Throughput::Elements(frames as u64));
    group.sample_size(10);
    group.bench_function("every_frame", |b| {
        b.iter(|| {
            for i in 0..frames {
                let frame = src.read_frame(black_box(i)).expect("a listed frame");
                black_box(frame.expect("a frame of the list"));
            }
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
