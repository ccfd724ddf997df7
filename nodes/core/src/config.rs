//! Parameter files (`config/*.yaml`): one file per setup, one top-level section per stage
//! (`sensor`, `fusion`, `depth_filter`, `illumination`, `compositor`), and `transfer`, the sampling
//! of the radiance transfer that illumination and compositor share. Each stage library defines
//! its section as a serde struct whose `Default` holds the paper's values, so a missing key means
//! "the paper's value" and a misspelt key is an error that names it (`deny_unknown_fields`).
use serde::de::DeserializeOwned;
use std::path::{Path, PathBuf};

/// Why a parameter file could not be used; every variant names the file and, where it can, the key.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("cannot read config file {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("config file {path} is not valid YAML: {message}")]
    Syntax { path: PathBuf, message: String },
    #[error("config file {path}: the top level must be a mapping of stage sections (sensor:, fusion:, …)")]
    NotAMapping { path: PathBuf },
    #[error("config file {path}: key `{key}`: {message}")]
    Key {
        path: PathBuf,
        key: String,
        message: String,
    },
    #[error("config file {path}: key `{key}` = {value}: {reason}")]
    Invalid {
        path: PathBuf,
        key: String,
        value: String,
        reason: String,
    },
}

/// A parameter value that parses but cannot work (a zero window, a negative threshold): the
/// error every stage's `validate()` returns, `section.key = value: reason`.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
#[error("{section}.{key} = {value}: {reason}")]
pub struct InvalidParameter {
    pub section: &'static str,
    /// The key within the section, dotted (`merge.k`).
    pub key: &'static str,
    pub value: String,
    pub reason: &'static str,
}

impl InvalidParameter {
    /// `Ok` when `ok` holds, else the error for `section.key = value`.
    pub fn check(
        section: &'static str,
        ok: bool,
        key: &'static str,
        value: impl ToString,
        reason: &'static str,
    ) -> Result<(), Self> {
        if ok {
            Ok(())
        } else {
            Err(Self {
                section,
                key,
                value: value.to_string(),
                reason,
            })
        }
    }
}

/// The sections a parameter file may hold, in pipeline order (Fig. 2b). Any other top-level key
/// is an error wherever a file is read (nodes, `run`, `eval`, `bench`, `config check`) and in a
/// `--set` override: a misspelt section would otherwise leave its stage on the defaults, silently.
pub const SECTIONS: [&str; 6] = [
    "sensor",
    "fusion",
    "depth_filter",
    "transfer",
    "illumination",
    "compositor",
];

/// Sections that several stages read, each as its own key of the same name: the radiance
/// transfer's sampling must be one for the light fit and for the rendering of Rd and R′d, so it
/// is written once (`transfer:`), never per stage.
pub const SHARED_SECTIONS: [(&str, &[&str]); 1] = [("transfer", &["illumination", "compositor"])];

/// A loaded parameter file.
#[derive(Debug, Clone)]
pub struct ConfigFile {
    path: PathBuf,
    root: serde_yaml::Mapping,
}

impl ConfigFile {
    /// Reads and parses `path`; a file larger than [`crate::yaml_limits::MAX_BYTES`] is refused
    /// before it is read.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let io = |source| ConfigError::Io {
            path: path.to_owned(),
            source,
        };
        let bytes = std::fs::metadata(path).map_err(io)?.len();
        if bytes > crate::yaml_limits::MAX_BYTES as u64 {
            return Err(ConfigError::Syntax {
                path: path.to_owned(),
                message: crate::yaml_limits::LimitError::TooLarge {
                    bytes: bytes as usize,
                }
                .to_string(),
            });
        }
        let text = std::fs::read_to_string(path).map_err(io)?;
        Self::parse(&text, path)
    }

    /// Parses YAML text within [`crate::yaml_limits`]; `path` is only used in messages.
    pub fn parse(text: &str, path: &Path) -> Result<Self, ConfigError> {
        crate::yaml_limits::check(text).map_err(|e| ConfigError::Syntax {
            path: path.to_owned(),
            message: e.to_string(),
        })?;
        let value: serde_yaml::Value =
            serde_yaml::from_str(text).map_err(|e| ConfigError::Syntax {
                path: path.to_owned(),
                message: e.to_string(),
            })?;
        let root = match value {
            serde_yaml::Value::Mapping(m) => m,
            serde_yaml::Value::Null => serde_yaml::Mapping::new(),
            _ => {
                return Err(ConfigError::NotAMapping {
                    path: path.to_owned(),
                })
            }
        };
        let file = Self {
            path: path.to_owned(),
            root,
        };
        for name in file.root.keys() {
            match name.as_str() {
                Some(n) => file.known_section(n)?,
                None => {
                    return Err(file.invalid(
                        &format!("{name:?}"),
                        "(section)",
                        "a section name must be a string",
                    ))
                }
            }
        }
        Ok(file)
    }

    /// `Ok` when `name` is one of [`SECTIONS`], else the error naming it, the sections there are
    /// and the closest one.
    fn known_section(&self, name: &str) -> Result<(), ConfigError> {
        if SECTIONS.contains(&name) {
            return Ok(());
        }
        let closest = SECTIONS
            .iter()
            .min_by_key(|s| edit_distance(s, name))
            .filter(|s| edit_distance(s, name) <= 3)
            .map_or(String::new(), |s| format!(" (did you mean `{s}`?)"));
        Err(self.invalid(
            name,
            "(section)",
            &format!(
                "unknown section{closest}; the sections are {}",
                SECTIONS.join(", ")
            ),
        ))
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Overrides one key from the command line: `dotted` is `section.key[.subkey…]`, `value` is
    /// YAML (`128`, `true`, `band1`, `[0, 0, 1]`). Intermediate mappings are created; whether the
    /// key exists and the value fits is checked when the section is read, as for the file.
    pub fn set(&mut self, dotted: &str, value: &str) -> Result<(), ConfigError> {
        let key_error = |message: &str| ConfigError::Key {
            path: self.path.clone(),
            key: dotted.into(),
            message: message.into(),
        };
        let parsed: serde_yaml::Value = serde_yaml::from_str(value)
            .map_err(|e| key_error(&format!("the value `{value}` is not YAML: {e}")))?;
        let parts: Vec<&str> = dotted.split('.').collect();
        if parts.len() < 2 || parts.iter().any(|p| p.is_empty()) {
            return Err(key_error(
                "expected section.key, e.g. fusion.volume.resolution",
            ));
        }
        self.known_section(parts[0])?;
        let mut map = &mut self.root;
        for part in &parts[..parts.len() - 1] {
            let entry = map
                .entry(serde_yaml::Value::from(*part))
                .or_insert_with(|| serde_yaml::Mapping::new().into());
            if entry.is_null() {
                *entry = serde_yaml::Mapping::new().into();
            }
            map = entry
                .as_mapping_mut()
                .ok_or_else(|| key_error(&format!("`{part}` holds a value, not a section")))?;
        }
        map.insert(parts[parts.len() - 1].into(), parsed);
        Ok(())
    }

    /// Deserializes section `name` (the stage's defaults when the section is absent), with the
    /// [`SHARED_SECTIONS`] it reads put in as its keys; errors name the full key path, e.g.
    /// `depth_filter.merge.lambda_d` (or `transfer.bias` for a shared section's key).
    pub fn section<T: DeserializeOwned + Default>(&self, name: &str) -> Result<T, ConfigError> {
        let shared: Vec<&str> = SHARED_SECTIONS
            .iter()
            .filter(|(_, readers)| readers.contains(&name))
            .map(|(shared, _)| *shared)
            .collect();
        let Some(value) = self.with_shared(name, &shared)? else {
            return Ok(T::default());
        };
        serde_path_to_error::deserialize(value).map_err(|e| {
            let inner = e.path().to_string();
            let head = inner.split('.').next().unwrap_or_default();
            let key = if inner == "." {
                name.to_owned()
            } else if shared.contains(&head) {
                inner
            } else {
                format!("{name}.{inner}")
            };
            ConfigError::Key {
                path: self.path.clone(),
                key,
                message: e.inner().to_string(),
            }
        })
    }

    /// Section `name`'s own mapping with each of the `shared` sections the file has put in as
    /// its key (`None`: neither is there). A section that sets such a key itself is refused,
    /// since the stages reading it would disagree.
    fn with_shared(
        &self,
        name: &str,
        shared: &[&str],
    ) -> Result<Option<serde_yaml::Value>, ConfigError> {
        let present = |key: &str| self.root.get(key).filter(|v| !v.is_null());
        let mut map = match present(name) {
            None => serde_yaml::Mapping::new(),
            Some(serde_yaml::Value::Mapping(m)) => m.clone(),
            // Not a mapping: serde names the type error at the section.
            Some(other) => return Ok(Some(other.clone())),
        };
        if let Some(key) = shared.iter().find(|key| map.contains_key(**key)) {
            return Err(ConfigError::Key {
                path: self.path.clone(),
                key: format!("{name}.{key}"),
                message: format!(
                    "`{key}` is a top-level section, shared by the stages that read it; \
                     move these keys to `{key}:` at the top of the file"
                ),
            });
        }
        for key in shared {
            if let Some(v) = present(key) {
                map.insert((*key).into(), v.clone());
            }
        }
        Ok((present(name).is_some() || !map.is_empty()).then(|| map.into()))
    }

    /// Deserializes section `name` and runs the stage's `validate`, so an impossible value is an
    /// error naming this file and the full key.
    pub fn validated_section<T: DeserializeOwned + Default>(
        &self,
        name: &str,
        validate: impl Fn(&T) -> Result<(), InvalidParameter>,
    ) -> Result<T, ConfigError> {
        let value: T = self.section(name)?;
        validate(&value)
            .map_err(|e| self.invalid(&format!("{}.{}", e.section, e.key), e.value, e.reason))?;
        Ok(value)
    }

    /// Builds the error for a value that parsed but is impossible (a negative window size …).
    pub fn invalid(&self, key: &str, value: impl std::fmt::Display, reason: &str) -> ConfigError {
        ConfigError::Invalid {
            path: self.path.clone(),
            key: key.into(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }
}

/// Levenshtein distance, for "did you mean" hints.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let above = row[j + 1];
            row[j + 1] = (above + 1)
                .min(row[j] + 1)
                .min(diagonal + usize::from(ca != cb));
            diagonal = above;
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Deserialize, PartialEq)]
    #[serde(default, deny_unknown_fields)]
    struct Merge {
        lambda_d: f32,
        k: u32,
    }
    impl Default for Merge {
        fn default() -> Self {
            Self {
                lambda_d: 0.05,
                k: 20,
            }
        }
    }
    #[derive(Debug, Deserialize, PartialEq, Default)]
    #[serde(default, deny_unknown_fields)]
    struct Filter {
        merge: Merge,
    }

    fn parse(text: &str) -> ConfigFile {
        ConfigFile::parse(text, Path::new("config/test.yaml")).unwrap()
    }

    #[test]
    fn missing_section_and_keys_take_defaults() {
        let f = parse("depth_filter:\n  merge:\n    k: 10\n");
        let got: Filter = f.section("depth_filter").unwrap();
        assert_eq!(
            got.merge,
            Merge {
                lambda_d: 0.05,
                k: 10
            }
        );
        let absent: Filter = f.section("fusion").unwrap();
        assert_eq!(absent, Filter::default());
    }

    #[test]
    fn misspelt_key_is_named_with_its_path() {
        let f = parse("depth_filter:\n  merge:\n    lamda_d: 0.1\n");
        let err = f.section::<Filter>("depth_filter").unwrap_err().to_string();
        assert!(err.contains("config/test.yaml"), "{err}");
        assert!(
            err.contains("`depth_filter.merge.lamda_d`") || err.contains("depth_filter.merge"),
            "{err}"
        );
        assert!(err.contains("unknown field `lamda_d`"), "{err}");
    }

    #[test]
    fn wrong_type_is_named_with_its_path() {
        let f = parse("depth_filter:\n  merge:\n    k: twenty\n");
        let err = f.section::<Filter>("depth_filter").unwrap_err().to_string();
        assert!(err.contains("`depth_filter.merge.k`"), "{err}");
    }

    #[test]
    fn validated_section_names_file_and_full_key() {
        let f = parse("depth_filter:\n  merge:\n    k: 0\n");
        let validate = |c: &Filter| {
            InvalidParameter::check(
                "depth_filter",
                c.merge.k > 0,
                "merge.k",
                c.merge.k,
                "must be at least 1",
            )
        };
        let err = f
            .validated_section::<Filter>("depth_filter", validate)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("config/test.yaml") && err.contains("`depth_filter.merge.k` = 0"),
            "{err}"
        );
        assert!(parse("depth_filter: {}\n")
            .validated_section::<Filter>("depth_filter", validate)
            .is_ok());
    }

    #[test]
    fn bad_yaml_and_non_mapping_are_rejected() {
        let err = ConfigFile::parse("a: [1, 2", Path::new("x.yaml")).unwrap_err();
        assert!(matches!(err, ConfigError::Syntax { .. }));
        let err = ConfigFile::parse("- 1\n- 2\n", Path::new("x.yaml")).unwrap_err();
        assert!(err.to_string().contains("mapping"));
        let err = ConfigFile::load(Path::new("/nonexistent/arlight.yaml")).unwrap_err();
        assert!(err.to_string().contains("/nonexistent/arlight.yaml"));
    }

    #[test]
    fn set_overrides_nested_keys_and_checks_them_on_read() {
        let mut f = ConfigFile::parse("fusion: {k: 20}\n", Path::new("c.yaml")).unwrap();
        f.set("fusion.lambda_d", "0.03").unwrap();
        f.set("fusion.k", "8").unwrap();
        let m: Merge = f.section("fusion").unwrap();
        assert_eq!(
            m,
            Merge {
                lambda_d: 0.03,
                k: 8
            }
        );
        f.set("compositor.deep.key", "true").unwrap();
        assert!(f.root.contains_key("compositor"));
        assert!(f.set("fusion", "1").is_err(), "a bare section is not a key");
        assert!(f.set("fusion.k.x", "1").is_err(), "k holds a value");
        f.set("fusion.kk", "1").unwrap();
        let e = f.section::<Merge>("fusion").unwrap_err().to_string();
        assert!(e.contains("fusion.kk") || e.contains("kk"), "{e}");
    }

    #[derive(Debug, Deserialize, PartialEq, Default)]
    #[serde(default, deny_unknown_fields)]
    struct Reader {
        transfer: Merge,
        other: u32,
    }

    #[test]
    fn shared_sections_reach_every_reader_and_only_them() {
        let f = parse("transfer:\n  k: 7\ncompositor:\n  other: 2\n");
        let ill: Reader = f.section("illumination").unwrap();
        let comp: Reader = f.section("compositor").unwrap();
        assert_eq!((ill.transfer.k, ill.other), (7, 0));
        assert_eq!((comp.transfer.k, comp.other), (7, 2));
        let filter: Filter = f.section("depth_filter").unwrap();
        assert_eq!(filter, Filter::default(), "depth_filter does not read it");
        let e = parse("transfer:\n  kk: 1\n")
            .section::<Reader>("illumination")
            .unwrap_err()
            .to_string();
        assert!(e.contains("`transfer.kk`"), "{e}");
        let e = parse("compositor:\n  transfer:\n    k: 1\n")
            .section::<Reader>("compositor")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("`compositor.transfer`") && e.contains("top-level section"),
            "{e}"
        );
        let e = parse("compositor:\n  othr: 1\ntransfer: {k: 3}\n")
            .section::<Reader>("compositor")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("`compositor.othr`") || e.contains("`compositor`"),
            "{e}"
        );
    }

    #[test]
    fn unknown_sections_are_refused_in_files_and_overrides() {
        let e = ConfigFile::parse("fuson:\n  k: 1\n", Path::new("c.yaml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("c.yaml") && e.contains("`fuson`"), "{e}");
        assert!(e.contains("did you mean `fusion`?"), "{e}");
        assert!(e.contains("sensor, fusion, depth_filter"), "{e}");
        let e = ConfigFile::parse("1: {}\n", Path::new("c.yaml")).unwrap_err();
        assert!(e.to_string().contains("must be a string"), "{e}");
        let mut f = parse("fusion: {}\n");
        let e = f
            .set("fuson.volume.resolution", "64")
            .unwrap_err()
            .to_string();
        assert!(e.contains("did you mean `fusion`?"), "{e}");
        assert_eq!(f.root.len(), 1, "nothing was added");
        let e = f.set("lighting.x", "1").unwrap_err().to_string();
        assert!(e.contains("unknown section;"), "{e}");
        assert_eq!(edit_distance("kitten", "sitting"), 3);
    }
}
