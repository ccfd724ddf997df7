//! Errors of the synthetic renderer: each names the offending scene, key, light or folder and
//! says what would fix it (style.md: `thiserror` in libraries, the offending value in the message).
use std::path::PathBuf;

/// Why a scene could not be loaded, rendered or written.
#[derive(Debug, thiserror::Error)]
pub enum SynthError {
    #[error("unknown scene `{name}`: the built-in scenes are {known}; or pass a path to a scene .yaml file")]
    UnknownScene { name: String, known: String },
    #[error("cannot read scene file {path}: {source}")]
    SceneIo {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("scene {origin} is not valid YAML: {message}")]
    SceneSyntax { origin: String, message: String },
    #[error("scene {origin}: key `{key}`: {message}")]
    SceneKey {
        origin: String,
        key: String,
        message: String,
    },
    #[error("scene {origin}: {what} = {value}: {reason}")]
    SceneInvalid {
        origin: String,
        what: String,
        value: String,
        reason: String,
    },
    #[error("unknown light `{name}` for scene `{scene}`: the lamp placements are {known}, or `switch` (moves from `{switch_from}` to `{switch_to}` halfway)")]
    UnknownLight {
        name: String,
        scene: String,
        known: String,
        switch_from: String,
        switch_to: String,
    },
    #[error("unknown depth noise model `{name}`: use `none` or `kinect`")]
    UnknownNoise { name: String },
    #[error("render settings: {what} = {value}: {reason}")]
    BadSettings {
        what: &'static str,
        value: String,
        reason: &'static str,
    },
    #[error("output folder {path} exists and is not empty: choose another folder, empty it, or pass --force to overwrite")]
    OutputNotEmpty { path: PathBuf },
    #[error("cannot write {path}: {source}")]
    WriteIo {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("cannot encode {path}: {source}")]
    Encode {
        path: PathBuf,
        source: image::ImageError,
    },
}
