//! Bags written by [`BagWriter`] read back byte for byte through [`BagReader`], across split
//! files and with zstd; damaged bags give errors naming the file and the fix, and `reindex`
//! recovers what a killed recorder had flushed.
mod common;

use arlight_bag::{reindex, BagError, BagReader, BagWriter, QosProfile, WriterOptions};
use common::{message, payload, spec, write_bag, T0};

#[test]
fn split_zstd_bag_reads_back_every_message_in_order() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run1");
    let options = WriterOptions {
        zstd: true,
        chunk_size: 64 * 1024,
        max_file_size: Some(400_000),
        ..Default::default()
    };
    let m = write_bag(&dir, options, 100);
    assert_eq!(m.message_count, 100);
    assert_eq!(m.topic("/a").unwrap().message_count, 50);
    assert_eq!(m.topic("/b").unwrap().message_count, 50);
    assert_eq!(m.starting_time.nanoseconds_since_epoch, T0);
    assert_eq!(m.duration.nanoseconds, 99 * 10_000_000);
    // 50 × 20 kB of incompressible data over 400 kB files: at least 3 files, named like rosbag2's.
    assert!(m.files.len() >= 3, "{} files", m.files.len());
    assert_eq!(m.relative_file_paths[0], "run1_0.mcap");
    assert_eq!(m.relative_file_paths[1], "run1_1.mcap");
    assert_eq!(m.files.iter().map(|f| f.message_count).sum::<u64>(), 100);

    let reader = BagReader::open(&dir).unwrap();
    assert_eq!(reader.metadata(), &m);
    let all: Vec<_> = reader.messages(None).map(Result::unwrap).collect();
    assert_eq!(all.len(), 100);
    for (i, msg) in all.iter().enumerate() {
        let i = i as u64;
        let (topic, data) = message(i);
        assert_eq!(msg.topic, topic);
        assert_eq!(msg.log_time, T0 + i * 10_000_000);
        assert_eq!(msg.publish_time, T0 + i * 10_000_000 - 5);
        assert_eq!(msg.data, data);
    }
    let only_b = reader
        .messages(Some(["/b".to_string()].into()))
        .map(Result::unwrap)
        .count();
    assert_eq!(only_b, 50);
}

#[test]
fn duration_split_and_uncompressed_chunks() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("d");
    let options = WriterOptions {
        max_file_duration_ns: Some(250_000_000),
        ..Default::default()
    };
    // 100 messages over 0.99 s in files of 0.25 s: 4 files of 25 messages.
    let m = write_bag(&dir, options, 100);
    let counts: Vec<u64> = m.files.iter().map(|f| f.message_count).collect();
    assert_eq!(counts, vec![25, 25, 25, 25]);
    assert_eq!(
        m.files[1].starting_time.nanoseconds_since_epoch,
        T0 + 250_000_000
    );
    assert_eq!(BagReader::open(&dir).unwrap().messages(None).count(), 100);
}

#[test]
fn refuses_to_overwrite_a_bag() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("b");
    write_bag(&dir, WriterOptions::default(), 2);
    let e = BagWriter::create(&dir, WriterOptions::default())
        .err()
        .unwrap();
    assert!(matches!(e, BagError::OutputExists { .. }), "{e}");
    let mut w = BagWriter::create(&tmp.path().join("c"), WriterOptions::default()).unwrap();
    assert!(matches!(
        w.write("/nope", T0, T0, b""),
        Err(BagError::UnknownTopic { .. })
    ));
    w.add_topic(spec("/a", "pkg/msg/Big")).unwrap();
    let clash = w.add_topic(spec("/a", "pkg/msg/Other")).unwrap_err();
    assert!(clash.to_string().contains("pkg/msg/Big"), "{clash}");
}

#[test]
fn truncated_and_missing_files_name_the_file_and_reindex_recovers() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("cut");
    // Chunks of about three /a messages: a cut chunk cannot be checked against its CRC, so
    // only the complete chunks before the cut are recovered.
    let options = WriterOptions {
        chunk_size: 64 * 1024,
        ..Default::default()
    };
    write_bag(&dir, options, 40);
    let file = dir.join("cut_0.mcap");
    let len = std::fs::metadata(&file).unwrap().len();
    // Cut the file in its data section: the summary and footer are gone.
    let f = std::fs::OpenOptions::new().write(true).open(&file).unwrap();
    f.set_len(len * 2 / 3).unwrap();
    let e = BagReader::open(&dir).unwrap_err().to_string();
    assert!(e.contains("cut_0.mcap"), "{e}");
    assert!(e.contains("arlight bag reindex"), "{e}");

    let report = reindex(&dir).unwrap();
    assert_eq!(report.repaired.len(), 1);
    let recovered = report.repaired[0].1;
    assert!(recovered > 0 && recovered < 40, "recovered {recovered}");
    assert!(dir.join("cut_0.mcap.damaged").is_file());
    let reader = BagReader::open(&dir).unwrap();
    assert_eq!(reader.metadata().message_count, recovered);
    let msgs: Vec<_> = reader.messages(None).map(Result::unwrap).collect();
    assert_eq!(msgs.len() as u64, recovered);
    // The recovered prefix is the original one, byte for byte.
    for (i, m) in msgs.iter().enumerate() {
        assert_eq!(m.data, message(i as u64).1);
    }
    let qos = &reader.metadata().topic("/a").unwrap().topic_metadata;
    assert_eq!(qos.offered_qos_profiles, vec![QosProfile::default()]);
    assert_eq!(qos.type_name, "pkg/msg/Big");
    assert_eq!(qos.type_description_hash, "RIHS01_00");

    std::fs::remove_file(dir.join("metadata.yaml")).unwrap();
    let e = BagReader::open(&dir).unwrap_err().to_string();
    assert!(e.contains("metadata.yaml is missing"), "{e}");
    assert!(
        e.contains(&format!("arlight bag reindex {}", dir.display())),
        "{e}"
    );
    assert_eq!(reindex(&dir).unwrap().metadata.message_count, recovered);

    std::fs::remove_file(dir.join("cut_0.mcap")).unwrap();
    let e = BagReader::open(&dir).unwrap_err().to_string();
    assert!(e.contains("cut_0.mcap") && e.contains("missing"), "{e}");
}

#[test]
fn a_flushed_writer_that_is_never_finished_leaves_recoverable_chunks() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("killed");
    let mut w = BagWriter::create(&dir, WriterOptions::default()).unwrap();
    w.add_topic(spec("/a", "pkg/msg/Big")).unwrap();
    for i in 0..10 {
        w.write("/a", T0 + i, T0 + i, &payload(i, 1000)).unwrap();
    }
    w.flush().unwrap();
    // A SIGKILL now: nothing after the flush runs, not even Drop.
    std::mem::forget(w);
    assert!(BagReader::open(&dir).is_err());
    let report = reindex(&dir).unwrap();
    assert_eq!(report.metadata.message_count, 10);
    assert_eq!(report.repaired.len(), 1);
}

#[test]
fn damage_inside_a_complete_file_is_reported_while_reading() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("bad");
    write_bag(&dir, WriterOptions::default(), 10);
    let file = dir.join("bad_0.mcap");
    let mut bytes = std::fs::read(&file).unwrap();
    // Both magics stay: only reading the records finds the damage.
    bytes[8..40].fill(0xff);
    std::fs::write(&file, bytes).unwrap();
    let reader = BagReader::open(&dir).unwrap();
    let err = reader
        .messages(None)
        .find_map(Result::err)
        .expect("an error");
    let text = err.to_string();
    assert!(text.contains("bad_0.mcap"), "{text}");
    assert!(text.contains("truncated or corrupt"), "{text}");
    assert!(text.contains("arlight bag reindex"), "{text}");
    // The damaged records hold nothing to recover, and reindex says so without failing.
    let report = reindex(&dir).unwrap();
    assert_eq!(report.repaired.len(), 1);
    assert_eq!(report.metadata.message_count, 0);
}

/// Whatever byte a kill stops the file at, reindex recovers a prefix of the messages and
/// never fails on the damage itself.
#[test]
fn reindex_recovers_a_prefix_wherever_the_file_is_cut() {
    let tmp = tempfile::tempdir().unwrap();
    let whole = tmp.path().join("whole");
    let options = WriterOptions {
        zstd: true,
        chunk_size: 16 * 1024,
        ..Default::default()
    };
    write_bag(&whole, options, 30);
    let bytes = std::fs::read(whole.join("whole_0.mcap")).unwrap();
    let mut last = 0;
    for tenth in 1..10 {
        let dir = tmp.path().join(format!("cut{tenth}"));
        std::fs::create_dir(&dir).unwrap();
        std::fs::write(dir.join("cut_0.mcap"), &bytes[..bytes.len() * tenth / 10]).unwrap();
        let report = reindex(&dir).unwrap();
        let n = report.metadata.message_count;
        assert!(n >= last && n < 30, "cut at {tenth}/10: {n} messages");
        last = n;
        let msgs: Vec<_> = BagReader::open(&dir)
            .unwrap()
            .messages(None)
            .map(Result::unwrap)
            .collect();
        assert_eq!(msgs.len() as u64, n);
        for (i, m) in msgs.iter().enumerate() {
            assert_eq!(
                m.data,
                message(i as u64).1,
                "cut at {tenth}/10, message {i}"
            );
        }
    }
    assert!(last > 20, "a file cut at 90% keeps most messages ({last})");
}
