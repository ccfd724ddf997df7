//! A side-car SHA-256 digest for .oni recordings. The format has no checksum (records carry
//! sizes, not CRCs), so a flipped byte in an image plays as a wrong pixel, silently. The writer
//! leaves `FILE.oni.sha256` in `sha256sum`'s format beside each recording it finishes, so
//! `sha256sum -c FILE.oni.sha256` checks it with standard tools, and opening a recording that
//! has one verifies it first, for either reader. Recordings from other tools have none and
//! play unverified.
use crate::oni::OniError;
use sha2::{Digest, Sha256};
use std::io::Read;
use std::path::{Path, PathBuf};

/// `FILE.oni.sha256` beside `path`.
pub fn sidecar(path: &Path) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(".sha256");
    PathBuf::from(name)
}

/// What opening found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verified {
    /// The file matches its side-car digest.
    Match,
    /// There is no side-car digest (a recording of another tool).
    NoDigest,
}

/// Writes the side-car digest of the finished recording `path`.
pub fn write(path: &Path) -> Result<(), OniError> {
    let hex = sha256_hex(path)?;
    let name = path.file_name().map_or_else(
        || path.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    let out = sidecar(path);
    std::fs::write(&out, format!("{hex}  {name}\n")).map_err(|e| OniError::io(&out, e))
}

/// Checks `path` against its side-car digest when there is one.
pub fn verify(path: &Path) -> Result<Verified, OniError> {
    let side = sidecar(path);
    let text = match std::fs::read_to_string(&side) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Verified::NoDigest),
        Err(e) => return Err(OniError::io(&side, e)),
    };
    let expected = text
        .split_whitespace()
        .next()
        .filter(|h| h.len() == 64 && h.bytes().all(|b| b.is_ascii_hexdigit()))
        .ok_or_else(|| OniError::Unsupported {
            path: side.clone(),
            reason: "not a sha256sum line (64 hex digits, two spaces, the file name); delete it to play the recording unverified".into(),
        })?;
    let actual = sha256_hex(path)?;
    if actual.eq_ignore_ascii_case(expected) {
        Ok(Verified::Match)
    } else {
        Err(OniError::Unsupported {
            path: path.to_path_buf(),
            reason: format!(
                "its SHA-256 is {actual}, not the {expected} that {} recorded: the file was damaged or changed after recording (copy it again; delete the .sha256 to play it anyway)",
                side.display()
            ),
        })
    }
}

/// The SHA-256 of the file at `path`, lower-case hex.
fn sha256_hex(path: &Path) -> Result<String, OniError> {
    let mut file = std::fs::File::open(path).map_err(|e| OniError::io(path, e))?;
    let mut hasher = Sha256::new();
    let mut buf = vec![0u8; 1 << 20];
    loop {
        let n = file.read(&mut buf).map_err(|e| OniError::io(path, e))?;
        if n == 0 {
            break;
        }
        hasher.update(&buf[..n]);
    }
    Ok(hasher
        .finalize()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect())
}
