//! A recorder whose disk fills up: the error names the file, "no space left on device" and how
//! many messages were written, and `arlight bag reindex` (once there is space) recovers every
//! message on disk at the last flush, byte for byte. The disk is a 6 MB tmpfs, so the test
//! needs root (CI runs as root).
mod bag_support;
mod common;

use arlight_bag::BagReader;
use arlight_ros::{qos, r2r};
use bag_support::{arlight, image, run_arlight, wait_matched};
use common::{node, unique_topic};
use r2r::sensor_msgs::msg::Image;
use r2r::WrappedTypesupport;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

/// A size-limited tmpfs mounted at a folder, unmounted however the test ends.
struct Tmpfs(PathBuf);

impl Tmpfs {
    fn mount(at: &Path, size: &str) -> Result<Self, String> {
        std::fs::create_dir_all(at).map_err(|e| format!("{}: {e}", at.display()))?;
        let out = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(at)
            .output()
            .map_err(|e| format!("cannot run mount: {e}"))?;
        if !out.status.success() {
            return Err(format!(
                "mount -t tmpfs failed (needs root): {}",
                String::from_utf8_lossy(&out.stderr).trim()
            ));
        }
        Ok(Tmpfs(at.into()))
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

/// The number after `before` in `text`.
fn number_after(text: &str, before: &str) -> u64 {
    let at = text
        .find(before)
        .unwrap_or_else(|| panic!("no `{before}` in: {text}"));
    text[at + before.len()..]
        .split(|c: char| !c.is_ascii_digit())
        .next()
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no number after `{before}` in: {text}"))
}

#[test]
fn a_full_disk_is_named_and_what_was_flushed_is_recovered() {
    let tmp = tempfile::tempdir().unwrap();
    let disk = match Tmpfs::mount(&tmp.path().join("disk"), "6m") {
        Ok(d) => d,
        Err(why) => {
            return arlight_core::skip::skip(
                "a_full_disk_is_named_and_what_was_flushed_is_recovered",
                &why,
            )
        }
    };
    let dir = disk.0.join("full");
    let topic = format!("/{}", unique_topic("full_disk"));
    let mut n = node("disk_full_publisher");
    let publisher = n
        .create_publisher::<Image>(&topic, qos::lossless())
        .unwrap();
    let mut recorder = arlight()
        .args(["record", &topic, "-o", dir.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_matched(
        &[&|| {
            publisher
                .get_inter_process_subscription_count()
                .unwrap_or(0)
        }],
        "the recorder's subscription",
    );
    // 0.9 MB images, 4 a second: the 6 MB fill after about 1.5 s, past the first flush (1 s).
    let mut sent = 0u32;
    while recorder.try_wait().unwrap().is_none() && sent < 40 {
        publisher.publish(&image(sent)).unwrap();
        sent += 1;
        std::thread::sleep(Duration::from_millis(250));
    }
    if sent == 40 {
        let _ = recorder.kill();
    }
    let out = recorder.wait_with_output().unwrap();
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "the recorder kept going: {said}");
    let file = dir.join("full_0.mcap");
    assert!(
        said.contains(&format!(
            "{}: no space left on device after ",
            file.display()
        )),
        "{said}"
    );
    assert!(
        said.contains(&format!("arlight bag reindex {}", dir.display())),
        "{said}"
    );
    let written = number_after(&said, "no space left on device after ");
    let flushed = number_after(&said, "it recovers the ");
    assert!(
        flushed >= 1 && flushed <= written && written <= u64::from(sent),
        "flushed {flushed}, written {written}, sent {sent}: {said}"
    );

    // With space again (a copy on the real disk), reindex recovers them in order.
    let copy = tmp.path().join("copy");
    std::fs::create_dir(&copy).unwrap();
    std::fs::copy(&file, copy.join("copy_0.mcap")).unwrap();
    drop(disk);
    let fixed = run_arlight(&["bag", "reindex", copy.to_str().unwrap()]);
    assert!(
        fixed.status.success(),
        "{}",
        String::from_utf8_lossy(&fixed.stderr)
    );
    let bag = BagReader::open(&copy).unwrap();
    let back: Vec<Vec<u8>> = bag.messages(None).map(|m| m.unwrap().data).collect();
    assert!(
        back.len() as u64 >= flushed && back.len() as u64 <= written,
        "recovered {}, flushed {flushed}, written {written}",
        back.len()
    );
    for (i, data) in back.iter().enumerate() {
        let got = Image::from_serialized_bytes(data).unwrap();
        let want = image(i as u32);
        assert_eq!(got.header, want.header, "message {i}");
        assert!(got.data == want.data, "message {i}: other pixels");
    }
}
