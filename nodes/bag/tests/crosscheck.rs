//! metadata.yaml edited to disagree with the `.mcap` files it describes: the reader follows the
//! files and names every difference; a changed type is an error naming the fix.
mod common;

use arlight_bag::{
    info::format_info, reindex, BagError, BagMetadata, BagReader, Mismatch, QosProfile,
    WriterOptions,
};
use common::write_bag;
use std::path::{Path, PathBuf};

/// A bag of 20 messages (10 on /a, 10 on /b) whose metadata.yaml `edit` then changes.
fn edited_bag(tmp: &Path, edit: impl FnOnce(&mut BagMetadata)) -> PathBuf {
    let dir = tmp.join("edited");
    write_bag(&dir, WriterOptions::default(), 20);
    let mut m = BagMetadata::read(&dir).unwrap();
    edit(&mut m);
    m.write(&dir).unwrap();
    dir
}

fn topic_mut<'a>(
    m: &'a mut BagMetadata,
    name: &str,
) -> &'a mut arlight_bag::metadata::TopicInformation {
    m.topics_with_message_count
        .iter_mut()
        .find(|t| t.topic_metadata.name == name)
        .unwrap()
}

fn value(subject: &str, field: &'static str, metadata: &str, files: &str) -> Mismatch {
    Mismatch::Value {
        subject: subject.into(),
        field,
        metadata: metadata.into(),
        files: files.into(),
    }
}

#[test]
fn counts_and_formats_in_metadata_yaml_give_way_to_the_files() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = edited_bag(tmp.path(), |m| {
        m.message_count = 9999;
        m.files[0].message_count = 5;
        topic_mut(m, "/a").message_count = 77;
        topic_mut(m, "/b").topic_metadata.serialization_format = "ros1".into();
    });
    let reader = BagReader::open(&dir).unwrap();
    let m = reader.metadata();
    assert_eq!(m.message_count, 20);
    assert_eq!(m.files[0].message_count, 20);
    assert_eq!(m.topic("/a").unwrap().message_count, 10);
    assert_eq!(
        m.topic("/b").unwrap().topic_metadata.serialization_format,
        "cdr"
    );
    let info = format_info(m, &dir);
    assert!(info.contains("Messages:          20\n"), "{info}");
    assert!(
        info.contains("Topic: /a | Type: pkg/msg/Big | Count: 10 |"),
        "{info}"
    );

    let found: Vec<&Mismatch> = reader.disagreements().iter().map(|d| &d.mismatch).collect();
    assert_eq!(
        found,
        [
            &value("topic /a", "message_count", "77", "10"),
            &value("topic /b", "serialization_format", "ros1", "cdr"),
            &value("the bag", "message_count", "9999", "20"),
            &value("file edited_0.mcap", "message_count", "5", "20"),
        ]
    );
    let yaml = dir.join("metadata.yaml");
    for d in reader.disagreements() {
        assert_eq!(d.path, yaml);
    }
    let text = reader.disagreements()[2].to_string();
    assert_eq!(
        text,
        format!(
            "{}: the bag: message_count is 9999 there but 20 in the .mcap files; using 20. \
             `arlight bag reindex {}` rewrites metadata.yaml from the files",
            yaml.display(),
            dir.display()
        )
    );
}

#[test]
fn a_renamed_topic_is_played_under_the_files_name() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = edited_bag(tmp.path(), |m| {
        topic_mut(m, "/b").topic_metadata.name = "/b_renamed".into();
    });
    let reader = BagReader::open(&dir).unwrap();
    let m = reader.metadata();
    assert!(m.topic("/b_renamed").is_none());
    let b = m.topic("/b").expect("/b is in the files");
    assert_eq!(b.message_count, 10);
    assert_eq!(b.topic_metadata.type_name, "pkg/msg/Small");
    assert_eq!(
        b.topic_metadata.offered_qos_profiles,
        vec![QosProfile::default()]
    );
    assert_eq!(b.topic_metadata.type_description_hash, "RIHS01_00");
    // Every message read has its topic in the metadata the player advertises from.
    let on_b = reader
        .messages(None)
        .map(Result::unwrap)
        .filter(|msg| m.topic(&msg.topic).is_some() && msg.topic == "/b")
        .count();
    assert_eq!(on_b, 10);
    let found: Vec<&Mismatch> = reader.disagreements().iter().map(|d| &d.mismatch).collect();
    assert_eq!(
        found,
        [
            &Mismatch::OnlyInMetadata {
                topic: "/b_renamed".into(),
                messages: 10
            },
            &Mismatch::OnlyInFiles {
                topic: "/b".into(),
                messages: 10
            },
        ]
    );
    let text = reader.disagreements()[0].to_string();
    assert!(
        text.contains("/b_renamed") && text.contains("metadata.yaml"),
        "{text}"
    );
}

#[test]
fn a_changed_type_is_an_error_until_reindex_rewrites_metadata_yaml() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = edited_bag(tmp.path(), |m| {
        topic_mut(m, "/a").topic_metadata.type_name = "std_msgs/msg/String".into();
    });
    let e = BagReader::open(&dir).unwrap_err();
    assert!(matches!(e, BagError::TopicTypeMismatch { .. }), "{e:?}");
    let text = e.to_string();
    for part in [
        &dir.join("metadata.yaml").display().to_string(),
        "topic /a has type std_msgs/msg/String there but pkg/msg/Big in the .mcap files",
        &format!("`arlight bag reindex {}`", dir.display()),
    ] {
        assert!(text.contains(part), "no `{part}` in: {text}");
    }

    reindex(&dir).unwrap();
    let reader = BagReader::open(&dir).unwrap();
    let a = &reader.metadata().topic("/a").unwrap().topic_metadata;
    assert_eq!(a.type_name, "pkg/msg/Big");
    assert_eq!(reader.disagreements(), []);
}
