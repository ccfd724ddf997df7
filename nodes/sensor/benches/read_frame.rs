//! Per-frame cost of the `tum` source at 640×480 (two PNG decodes), on the Mitsuba
//! reference sequence: the budget the sensor node spends before the first stage sees a frame.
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
}

criterion_group!(benches, bench);
criterion_main!(benches);
