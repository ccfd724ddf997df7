//! Message definitions for MCAP schemas, read from the `.msg` (or `.idl`) files of the ament
//! prefixes like rosbag2's `LocalMessageDefinitionSource`: the root type's text, then every
//! dependency once, depth first in sorted order, each after a line of 80 `=` and `MSG: pkg/Type`.
//! A reader (Foxglove, `mcap_ros2`, `rosbags`) decodes messages from this text alone, so it must
//! be complete. Plain files: no ROS library is needed.
use std::collections::{BTreeSet, HashMap, HashSet};
use std::path::{Path, PathBuf};

/// The separator rosbag2 puts before each dependency's text.
const RULE: &str =
    "================================================================================";
/// rosbag2's recursion limit (ROSBAG2_CPP_LOCAL_MESSAGE_DEFINITION_SOURCE_MAX_RECURSION_DEPTH).
const MAX_DEPTH: usize = 50;
const PRIMITIVES: [&str; 14] = [
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
    "uint32", "int64", "uint64", "string",
];

/// A type's full definition as an MCAP schema carries it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MessageDefinition {
    /// `ros2msg`, `ros2idl`, or `unknown` (not found: the schema is then empty, as rosbag2 does).
    pub encoding: String,
    pub text: String,
    /// The RIHS01 type hash from the interface's `.json`, empty when the prefix has none.
    pub type_hash: String,
}

#[derive(Clone, Copy, PartialEq, Eq, Hash)]
enum Format {
    Msg,
    Idl,
}

impl Format {
    fn extension(self) -> &'static str {
        match self {
            Format::Msg => "msg",
            Format::Idl => "idl",
        }
    }
    fn tag(self) -> &'static str {
        match self {
            Format::Msg => "MSG",
            Format::Idl => "IDL",
        }
    }
}

/// Finds interface files in ament prefixes (`<prefix>/share/<pkg>/msg/<Type>.msg`).
#[derive(Debug, Clone)]
pub struct DefinitionSource {
    prefixes: Vec<PathBuf>,
    cache: HashMap<(String, &'static str), Option<String>>,
}

impl DefinitionSource {
    /// Searches `prefixes` in order.
    pub fn new(prefixes: Vec<PathBuf>) -> Self {
        DefinitionSource {
            prefixes,
            cache: HashMap::new(),
        }
    }

    /// The prefixes of `AMENT_PREFIX_PATH`, then those of `CMAKE_PREFIX_PATH` (where
    /// tools/env.sh puts the arlight_msgs build), without repeats.
    pub fn from_env() -> Self {
        let mut prefixes: Vec<PathBuf> = Vec::new();
        for var in ["AMENT_PREFIX_PATH", "CMAKE_PREFIX_PATH"] {
            if let Some(v) = std::env::var_os(var) {
                for p in std::env::split_paths(&v) {
                    if !p.as_os_str().is_empty() && !prefixes.contains(&p) {
                        prefixes.push(p);
                    }
                }
            }
        }
        Self::new(prefixes)
    }

    /// The full definition of `type_name` (`pkg/msg/Type` or `pkg/Type`), dependencies included.
    /// Falls back to `.idl` when a `.msg` is missing, and to an empty `unknown` definition when
    /// neither exists, as rosbag2 does (the bag stays playable, only schema-less readers decode).
    pub fn full_text(&mut self, type_name: &str) -> MessageDefinition {
        let type_hash = self.type_hash(type_name);
        for format in [Format::Msg, Format::Idl] {
            let mut seen = HashSet::new();
            if let Some(text) = self.append_recursive(type_name, format, &mut seen, MAX_DEPTH) {
                let (encoding, text) = match format {
                    Format::Msg => ("ros2msg", text),
                    // rosbag2 puts the delimiter before an IDL root too.
                    Format::Idl => ("ros2idl", format!("{}{text}", delimiter(type_name, format))),
                };
                return MessageDefinition {
                    encoding: encoding.into(),
                    text,
                    type_hash,
                };
            }
        }
        tracing::warn!(
            "no .msg or .idl for {type_name} in {:?}: its MCAP schema is left empty",
            self.prefixes
        );
        MessageDefinition {
            encoding: "unknown".into(),
            text: String::new(),
            type_hash,
        }
    }

    fn append_recursive(
        &mut self,
        type_name: &str,
        format: Format,
        seen: &mut HashSet<String>,
        depth: usize,
    ) -> Option<String> {
        if depth == 0 {
            tracing::warn!("definition of {type_name} nests deeper than {MAX_DEPTH} levels");
            return None;
        }
        let (package, _) = split_type(type_name)?;
        let mut result = self.load(type_name, format)?;
        let deps = match format {
            Format::Msg => msg_dependencies(&result, &package),
            Format::Idl => idl_dependencies(&result),
        };
        for dep in deps {
            if seen.insert(dep.clone()) {
                let text = self.append_recursive(&dep, format, seen, depth - 1)?;
                result.push('\n');
                result.push_str(&delimiter(&dep, format));
                result.push_str(&text);
            }
        }
        Some(result)
    }

    /// The text of one interface file, cached.
    fn load(&mut self, type_name: &str, format: Format) -> Option<String> {
        let key = (type_name.to_owned(), format.extension());
        if let Some(hit) = self.cache.get(&key) {
            return hit.clone();
        }
        let found = split_type(type_name).and_then(|(pkg, name)| {
            self.prefixes.iter().find_map(|prefix| {
                let path = interface_path(prefix, &pkg, &name, format.extension());
                std::fs::read_to_string(path).ok()
            })
        });
        self.cache.insert(key, found.clone());
        found
    }

    /// The RIHS01 hash rosidl wrote into `share/<pkg>/msg/<Type>.json`.
    pub fn type_hash(&self, type_name: &str) -> String {
        let Some((pkg, name)) = split_type(type_name) else {
            return String::new();
        };
        let full = format!("{pkg}/msg/{name}");
        for prefix in &self.prefixes {
            let path = interface_path(prefix, &pkg, &name, "json");
            let Ok(text) = std::fs::read_to_string(&path) else {
                continue;
            };
            let Ok(json) = serde_json::from_str::<serde_json::Value>(&text) else {
                tracing::warn!(
                    "{}: not JSON, type hash of {full} left empty",
                    path.display()
                );
                return String::new();
            };
            let hashes = json["type_hashes"].as_array().cloned().unwrap_or_default();
            return hashes
                .iter()
                .find(|h| h["type_name"] == full.as_str())
                .and_then(|h| h["hash_string"].as_str())
                .unwrap_or_default()
                .to_owned();
        }
        String::new()
    }
}

fn interface_path(prefix: &Path, package: &str, name: &str, ext: &str) -> PathBuf {
    prefix
        .join("share")
        .join(package)
        .join("msg")
        .join(format!("{name}.{ext}"))
}

/// `pkg/msg/Type` or `pkg/Type` → (pkg, Type); None for names rosbag2 does not understand.
fn split_type(type_name: &str) -> Option<(String, String)> {
    let ok = |s: &str| !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    let parts: Vec<&str> = type_name.split('/').collect();
    match parts.as_slice() {
        [pkg, name] | [pkg, "msg", name] if ok(pkg) && ok(name) => {
            Some(((*pkg).to_owned(), (*name).to_owned()))
        }
        _ => None,
    }
}

fn delimiter(type_name: &str, format: Format) -> String {
    format!("{RULE}\n{}: {type_name}\n", format.tag())
}

/// Field types of a `.msg` that are messages, as written (`pkg/Type`), bare names qualified with
/// `package`; sorted like rosbag2's std::set.
fn msg_dependencies(text: &str, package: &str) -> BTreeSet<String> {
    let mut deps = BTreeSet::new();
    for line in text.lines() {
        let line = line.trim_start();
        let end = line
            .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == '/'))
            .unwrap_or(line.len());
        let (ty, rest) = line.split_at(end);
        // An array suffix, then whitespace before the field name.
        let rest = match rest.strip_prefix('[') {
            Some(r) => match r.find(']') {
                Some(i) => &r[i + 1..],
                None => continue,
            },
            None => rest,
        };
        if ty.is_empty() || !rest.starts_with(char::is_whitespace) || PRIMITIVES.contains(&ty) {
            continue;
        }
        if ty.contains('/') {
            deps.insert(ty.to_owned());
        } else {
            deps.insert(format!("{package}/{ty}"));
        }
    }
    deps
}

/// `#include "pkg/msg/Type.idl"` lines of an `.idl`.
fn idl_dependencies(text: &str) -> BTreeSet<String> {
    text.lines()
        .filter_map(|l| l.trim_start().strip_prefix("#include"))
        .filter_map(|r| {
            let r = r.trim().trim_start_matches(['"', '<']);
            r.split_once(".idl").map(|(name, _)| name.to_owned())
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn prefix(files: &[(&str, &str)]) -> tempfile::TempDir {
        let dir = tempfile::tempdir().unwrap();
        for (rel, text) in files {
            let p = dir.path().join(rel);
            std::fs::create_dir_all(p.parent().unwrap()).unwrap();
            std::fs::write(p, text).unwrap();
        }
        dir
    }

    #[test]
    fn dependencies_follow_rosbag2s_order_and_format() {
        let p = prefix(&[
            (
                "share/a/msg/Top.msg",
                "# comment Foo bar\nb/Leaf leaf\nMid[3] mids\nuint8 K=1\nstring<=5 s\n",
            ),
            ("share/a/msg/Mid.msg", "b/Leaf[] leaves\nfloat64 x\n"),
            ("share/b/msg/Leaf.msg", "int32 v\n"),
            (
                "share/a/msg/Top.json",
                r#"{"type_hashes":[{"type_name":"a/msg/Top","hash_string":"RIHS01_ab"}]}"#,
            ),
        ]);
        let mut s = DefinitionSource::new(vec![PathBuf::from("/nonexistent"), p.path().into()]);
        let d = s.full_text("a/msg/Top");
        assert_eq!(d.encoding, "ros2msg");
        assert_eq!(d.type_hash, "RIHS01_ab");
        let rule = "=".repeat(80);
        let want = format!(
            "# comment Foo bar\nb/Leaf leaf\nMid[3] mids\nuint8 K=1\nstring<=5 s\n\n{rule}\nMSG: a/Mid\nb/Leaf[] leaves\nfloat64 x\n\n{rule}\nMSG: b/Leaf\nint32 v\n"
        );
        assert_eq!(d.text, want);
    }

    #[test]
    fn missing_types_give_an_empty_unknown_schema_and_idl_is_a_fallback() {
        let p = prefix(&[
            (
                "share/c/msg/OnlyIdl.idl",
                "#include \"c/msg/Dep.idl\"\nmodule c {};\n",
            ),
            (
                "share/c/msg/Dep.idl",
                "module c { module msg { struct Dep { long v; }; }; };\n",
            ),
        ]);
        let mut s = DefinitionSource::new(vec![p.path().into()]);
        assert_eq!(s.full_text("c/msg/Missing").encoding, "unknown");
        assert_eq!(s.full_text("not a type").text, "");
        let d = s.full_text("c/msg/OnlyIdl");
        assert_eq!(d.encoding, "ros2idl");
        assert!(d
            .text
            .starts_with(&format!("{RULE}\nIDL: c/msg/OnlyIdl\n#include")));
        assert!(d
            .text
            .contains(&format!("{RULE}\nIDL: c/msg/Dep\nmodule c")));
    }

    /// The prefix this project builds against: sensor_msgs/Image needs Header, Time.
    #[test]
    fn sensor_msgs_image_from_the_ament_prefix() {
        let mut s = DefinitionSource::from_env();
        if s.load("sensor_msgs/msg/Image", Format::Msg).is_none() {
            eprintln!("skipped: no ament prefix in the environment (source tools/env.sh)");
            return;
        }
        let d = s.full_text("sensor_msgs/msg/Image");
        assert_eq!(d.encoding, "ros2msg");
        assert!(d.text.contains(&format!("{RULE}\nMSG: std_msgs/Header\n")));
        assert!(d
            .text
            .contains(&format!("{RULE}\nMSG: builtin_interfaces/Time\n")));
        assert!(d.type_hash.starts_with("RIHS01_"), "{}", d.type_hash);
    }
}
