//! `oni_reader: auto`: which player a recording gets, decided from its stream headers.
use crate::config::OniReaderKind;
use crate::oni::format::codec_name;
use crate::oni::{OniError, OniReader};
use std::path::Path;

/// The reader `oni_reader: auto` picks for `path`, and why (for the log): the Rust reader
/// wherever it decodes both streams (uncompressed or 16zT depth, uncompressed or JPEG color),
/// OpenNI2's player only for a codec it lacks (8z, 16z, ...). The Rust reader reads the
/// headers; a file it cannot read at all (missing, not an .oni recording, damaged before the
/// first image) is its error, naming the path.
pub fn choose_reader(path: &Path) -> Result<(OniReaderKind, String), OniError> {
    let streams = OniReader::open_streams(path)?;
    Ok(match streams.undecodable() {
        Some(lack) => (
            OniReaderKind::Openni2,
            format!("{lack}; OpenNI2's player decodes it"),
        ),
        None => (
            OniReaderKind::Rust,
            format!(
                "the Rust reader decodes its streams (depth {}, color {})",
                codec_name(streams.depth.codec),
                codec_name(streams.color.codec)
            ),
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::oni::testing::write_small;
    use crate::oni::{ColorCodec, DepthCodec};
    use crate::{open_source, SensorConfig, SourceKind};

    fn write(path: &Path, depth_codec: DepthCodec, color_codec: ColorCodec) {
        write_small(path, depth_codec, color_codec, 2);
    }

    #[test]
    fn files_our_writer_makes_go_to_the_rust_reader() {
        let dir = tempfile::tempdir().unwrap();
        let cases = [
            (
                DepthCodec::Uncompressed,
                ColorCodec::Uncompressed,
                "depth NONE, color NONE",
            ),
            (
                DepthCodec::Z16T,
                ColorCodec::Jpeg(90),
                "depth 16zT, color JPEG",
            ),
        ];
        for (depth, color, codecs) in cases {
            let path = dir.path().join(format!("{depth:?}.oni"));
            write(&path, depth, color);
            let (kind, why) = choose_reader(&path).unwrap();
            assert_eq!(kind, OniReaderKind::Rust, "{why}");
            assert!(why.contains(codecs), "{why}");
        }
    }

    /// A codec the Rust reader lacks (the file's 16zT renamed to OpenNI's plain 16z, `16zP`,
    /// in the stream header only) sends the file to OpenNI2, saying why.
    #[test]
    fn a_codec_the_rust_reader_lacks_goes_to_openni2() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("16z.oni");
        write(&path, DepthCodec::Z16T, ColorCodec::Uncompressed);
        let mut bytes = std::fs::read(&path).unwrap();
        let at = bytes.windows(4).position(|w| w == b"16zT").unwrap();
        bytes[at..at + 4].copy_from_slice(b"16zP");
        std::fs::write(&path, &bytes).unwrap();
        let (kind, why) = choose_reader(&path).unwrap();
        assert_eq!(kind, OniReaderKind::Openni2, "{why}");
        assert!(why.contains("`16zP`") && why.contains("OpenNI2"), "{why}");
    }

    #[test]
    fn a_missing_file_is_an_error_naming_it() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("absent.oni");
        let err = choose_reader(&path).unwrap_err().to_string();
        assert!(err.contains(&path.display().to_string()), "{err}");
        let cfg = SensorConfig {
            source: SourceKind::Oni,
            path: Some(path.clone()),
            ..Default::default()
        };
        assert_eq!(cfg.oni_reader, OniReaderKind::Auto);
        let err = open_source(&cfg).err().unwrap().to_string();
        assert!(
            err.contains(&path.display().to_string()) && err.contains("check the path"),
            "{err}"
        );
    }
}
