//! Bags with bytes flipped inside complete files: a chunk that fails its CRC is skipped and
//! named (file, byte offset, topics, log times) while the rest of the bag reads byte for byte,
//! damage outside the chunks costs no message, and `reindex` keeps exactly what verifies.
mod common;

use arlight_bag::{reindex, BagReader, Damage, Place, WriterOptions};
use common::{message, write_bag, T0};
use std::path::Path;

/// 30 messages in chunks of about two /a and two /b messages each.
fn chunked_bag(dir: &Path, zstd: bool) -> Vec<u8> {
    let options = WriterOptions {
        zstd,
        chunk_size: 32 * 1024,
        ..Default::default()
    };
    write_bag(dir, options, 30);
    let name = dir.file_name().unwrap().to_string_lossy();
    std::fs::read(dir.join(format!("{name}_0.mcap"))).unwrap()
}

fn summary(bytes: &[u8]) -> mcap::Summary {
    mcap::Summary::read(bytes).unwrap().unwrap()
}

/// The indexes of the messages the bag reads, after checking each one's bytes and times.
fn read_back(dir: &Path) -> (Vec<u64>, Vec<Damage>) {
    let reader = BagReader::open(dir).unwrap();
    let mut messages = reader.messages(None);
    let mut indexes = Vec::new();
    for m in messages.by_ref() {
        let m = m.unwrap();
        let i = (m.log_time - T0) / 10_000_000;
        let (topic, data) = message(i);
        assert_eq!((m.topic.as_str(), &m.data), (topic, &data), "message {i}");
        indexes.push(i);
    }
    (indexes, messages.damage().to_vec())
}

#[test]
fn a_chunk_that_fails_its_crc_is_skipped_named_and_left_out_by_reindex() {
    // The first chunk holds the schemas and channels too: the later chunks still read, linked
    // to the summary's copies.
    for (zstd, k) in [(false, 2), (true, 2), (false, 0), (true, 0)] {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("flip");
        let mut bytes = chunked_bag(&dir, zstd);
        let chunk = summary(&bytes).chunk_indexes[k].clone();
        // One byte in the middle of the chunk's (compressed) records.
        let records_end = chunk.chunk_start_offset + chunk.chunk_length;
        let at = records_end - chunk.compressed_size / 2;
        bytes[at as usize] ^= 0x40;
        std::fs::write(dir.join("flip_0.mcap"), &bytes).unwrap();
        let in_chunk = |i: &u64| {
            let t = T0 + i * 10_000_000;
            (chunk.message_start_time..=chunk.message_end_time).contains(&t)
        };
        let survivors: Vec<u64> = (0..30).filter(|i| !in_chunk(i)).collect();
        let lost = 30 - survivors.len();
        assert!(
            lost >= 2,
            "zstd {zstd}, chunk {k}: {lost} messages in the chunk"
        );

        let (read, damage) = read_back(&dir);
        assert_eq!(read, survivors, "zstd {zstd}, chunk {k}");
        assert_eq!(damage.len(), 1, "{damage:?}");
        assert_eq!(
            damage[0].place,
            Place::Chunk {
                offset: chunk.chunk_start_offset,
                topics: vec!["/a".into(), "/b".into()],
                start: chunk.message_start_time,
                end: chunk.message_end_time,
            }
        );
        let text = damage[0].to_string();
        for part in [
            &dir.join("flip_0.mcap").display().to_string(),
            &format!("chunk at byte {}", chunk.chunk_start_offset),
            "/a, /b",
            "its messages are skipped",
            &format!("arlight bag reindex {}", dir.display()),
        ] {
            assert!(text.contains(part), "no `{part}` in: {text}");
        }
        if !zstd {
            assert!(text.contains("Chunk CRC failed"), "{text}");
        }

        let report = reindex(&dir).unwrap();
        assert_eq!(report.repaired.len(), 1);
        let (path, recovered, reason) = &report.repaired[0];
        assert_eq!(path, &dir.join("flip_0.mcap"));
        assert_eq!(*recovered, survivors.len() as u64);
        assert!(
            reason.contains(&format!("chunk at byte {}", chunk.chunk_start_offset)),
            "{reason}"
        );
        assert!(dir.join("flip_0.mcap.damaged").is_file());
        assert_eq!(report.metadata.message_count, survivors.len() as u64);
        let (read, damage) = read_back(&dir);
        assert_eq!(read, survivors);
        assert_eq!(damage, vec![]);
    }
}

/// The first entry of the message index after the second chunk: only the data section's CRC
/// covers it.
fn flip_a_message_index(bytes: &mut [u8]) {
    let s = summary(bytes);
    let offset = s.chunk_indexes[1].message_index_offsets.values().next();
    bytes[*offset.unwrap() as usize + 1 + 8 + 2 + 4] ^= 0x01;
}

/// The summary's copy of the schemas (in a zstd bag the only readable one).
fn flip_the_summarys_schema(bytes: &mut [u8]) {
    let text = b"uint8[] data";
    let at = bytes.windows(text.len()).rposition(|w| w == text).unwrap();
    bytes[at] = b'U';
}

#[test]
fn damage_outside_the_chunks_costs_no_message_and_reindex_rewrites_the_file() {
    let cases = [
        (
            "index",
            flip_a_message_index as fn(&mut [u8]),
            Place::DataSection,
        ),
        ("summary", flip_the_summarys_schema, Place::SummarySection),
    ];
    for (name, damage_it, place) in cases {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join(name);
        let mut bytes = chunked_bag(&dir, true);
        damage_it(&mut bytes);
        std::fs::write(dir.join(format!("{name}_0.mcap")), &bytes).unwrap();
        let (read, damage) = read_back(&dir);
        assert_eq!(read, (0..30).collect::<Vec<_>>(), "{name}");
        assert_eq!(damage.len(), 1, "{name}: {damage:?}");
        assert_eq!(damage[0].place, place);
        let text = damage[0].to_string();
        assert!(text.contains("the messages read are intact"), "{text}");
        assert!(text.contains("CRC failed"), "{text}");

        let report = reindex(&dir).unwrap();
        assert_eq!(report.repaired.len(), 1, "{name}");
        assert_eq!(report.repaired[0].1, 30);
        let (read, damage) = read_back(&dir);
        assert_eq!(read.len(), 30);
        assert_eq!(damage, vec![]);
    }
}
