//! Any bytes as a bag's .mcap file beside a metadata.yaml that names it: the bag is opened,
//! cross-checked against its metadata and read to its end.
#![no_main]
use arlight_bag::BagReader;
use libfuzzer_sys::fuzz_target;

const METADATA: &str = "rosbag2_bagfile_information:
  version: 9
  storage_identifier: mcap
  relative_file_paths: [bag_0.mcap]
  duration: {nanoseconds: 0}
  starting_time: {nanoseconds_since_epoch: 0}
  message_count: 0
  topics_with_message_count: []
  compression_format: ''
  compression_mode: ''
  files: []
  custom_data: {}
  ros_distro: jazzy
";

fuzz_target!(|data: &[u8]| {
    let dir = std::env::temp_dir().join(format!("arlight-fuzz-bag-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("create the bag folder");
    std::fs::write(dir.join("metadata.yaml"), METADATA).expect("write metadata.yaml");
    std::fs::write(dir.join("bag_0.mcap"), data).expect("write the input");
    if let Ok(reader) = BagReader::open(&dir) {
        for m in reader.messages(None).take(10_000) {
            let _ = m;
        }
    }
});
