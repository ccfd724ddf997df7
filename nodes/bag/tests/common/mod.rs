//! What the bag tests share: a bag of two topics whose message bytes say which message they are.
use arlight_bag::{
    definitions::MessageDefinition, BagMetadata, BagWriter, QosProfile, TopicSpec, WriterOptions,
};
use std::path::Path;

pub const T0: u64 = 1_700_000_000_000_000_000;

pub fn spec(name: &str, type_name: &str) -> TopicSpec {
    TopicSpec {
        name: name.into(),
        type_name: type_name.into(),
        offered_qos_profiles: vec![QosProfile::default()],
        definition: MessageDefinition {
            encoding: "ros2msg".into(),
            text: "uint8[] data\n".into(),
            type_hash: "RIHS01_00".into(),
        },
    }
}

/// A message whose bytes say which one it is (and are not very compressible).
pub fn payload(i: u64, len: usize) -> Vec<u8> {
    let mut x = i.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    (0..len)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x as u8
        })
        .collect()
}

/// Message `i` of [`write_bag`]: on /a (20 kB) when `i` is even, else on /b (100 B).
pub fn message(i: u64) -> (&'static str, Vec<u8>) {
    if i.is_multiple_of(2) {
        ("/a", payload(i, 20_000))
    } else {
        ("/b", payload(i, 100))
    }
}

/// Writes `n` messages alternating between /a and /b ([`message`]), 10 ms apart from [`T0`].
pub fn write_bag(dir: &Path, options: WriterOptions, n: u64) -> BagMetadata {
    let mut w = BagWriter::create(dir, options).unwrap();
    w.add_topic(spec("/a", "pkg/msg/Big")).unwrap();
    w.add_topic(spec("/b", "pkg/msg/Small")).unwrap();
    for i in 0..n {
        let (topic, data) = message(i);
        w.write(topic, T0 + i * 10_000_000, T0 + i * 10_000_000 - 5, &data)
            .unwrap();
    }
    w.finish().unwrap()
}
