//! ROS parameters from a stage's config struct. Every key of the stage's YAML section (with the
//! paper's values as defaults) becomes a ROS parameter named by its dotted path
//! (`merge.lambda_d`), so `--ros-args -p merge.lambda_d:=0.03` and a params file override it, and
//! the parameter services ([`services`]) show the values in force, each described by its row of
//! docs/parameters.md ([`docs`]). One generic mapping instead of a hand-written list per node
//! means a new config field is a ROS parameter without further code.
pub mod docs;
pub mod services;

use docs::ParamDoc;
use r2r::ParameterValue;
use serde::{de::DeserializeOwned, Serialize};
use serde_yaml::{Mapping, Value};

/// Why parameters could not be turned into a stage config.
#[derive(Debug, thiserror::Error)]
pub enum ParamError {
    #[error("parameter `{key}`: {message}")]
    Invalid { key: String, message: String },
    #[error("parameter `{key}` has no place in this node's config: known parameters are {known}")]
    Unknown { key: String, known: String },
    /// A value outside the range docs/parameters.md gives ([`services::out_of_range`]).
    #[error("{0}")]
    OutOfRange(String),
}

/// The YAML of a config with its f32 fields shown as written: serde_yaml widens an f32 to f64,
/// so 0.05 would read 0.05000000074505806 in `config check` and the parameter services. A float
/// that is exactly an f32 is replaced by that f32's shortest decimal.
pub fn config_yaml<C: Serialize>(config: &C) -> Value {
    fn tidy(v: &mut Value) {
        match v {
            Value::Number(n) if n.is_f64() => {
                if let Some(x) = n.as_f64() {
                    let f = x as f32;
                    if f as f64 == x {
                        if let Ok(short) = f.to_string().parse::<f64>() {
                            *v = Value::Number(short.into());
                        }
                    }
                }
            }
            Value::Mapping(m) => m.values_mut().for_each(tidy),
            Value::Sequence(s) => s.iter_mut().for_each(tidy),
            Value::Tagged(t) => tidy(&mut t.value),
            _ => {}
        }
    }
    let mut value = serde_yaml::to_value(config).unwrap_or(Value::Null);
    tidy(&mut value);
    value
}

/// Flattens a config into (dotted key, value) pairs, in declaration order.
pub fn flatten<C: Serialize>(config: &C) -> Vec<(String, ParameterValue)> {
    let mut out = Vec::new();
    let value = config_yaml(config);
    flatten_into("", &value, &mut out);
    out
}

fn flatten_into(prefix: &str, v: &Value, out: &mut Vec<(String, ParameterValue)>) {
    match v {
        Value::Mapping(m) => {
            for (k, child) in m {
                let key = match k.as_str() {
                    Some(k) if prefix.is_empty() => k.to_owned(),
                    Some(k) => format!("{prefix}.{k}"),
                    None => continue,
                };
                flatten_into(&key, child, out);
            }
        }
        Value::Tagged(t) => flatten_into(prefix, &t.value, out),
        other => out.push((prefix.to_owned(), to_param(other))),
    }
}

/// A parameter value written as YAML, as rcl reads `-p key:=value`: `3` an integer, `3.0` a
/// double, `[1, 2]` an integer array, `abc` a string.
pub fn value_from_yaml(text: &str) -> ParameterValue {
    match serde_yaml::from_str::<Value>(text) {
        Ok(v) => to_param(&v),
        Err(_) => ParameterValue::String(text.to_owned()),
    }
}

fn to_param(v: &Value) -> ParameterValue {
    match v {
        Value::Bool(b) => ParameterValue::Bool(*b),
        Value::Number(n) if n.is_i64() || n.is_u64() => {
            ParameterValue::Integer(n.as_i64().unwrap_or(i64::MAX))
        }
        Value::Number(n) => ParameterValue::Double(n.as_f64().unwrap_or(f64::NAN)),
        Value::String(s) => ParameterValue::String(s.clone()),
        Value::Sequence(seq)
            if seq.iter().all(Value::is_f64)
                || seq.iter().all(Value::is_number) && !seq.is_empty() =>
        {
            if seq.iter().all(|x| x.is_i64()) {
                ParameterValue::IntegerArray(seq.iter().filter_map(Value::as_i64).collect())
            } else {
                ParameterValue::DoubleArray(seq.iter().filter_map(Value::as_f64).collect())
            }
        }
        Value::Sequence(seq) if seq.iter().all(Value::is_bool) && !seq.is_empty() => {
            ParameterValue::BoolArray(seq.iter().filter_map(Value::as_bool).collect())
        }
        Value::Sequence(seq) => ParameterValue::StringArray(
            seq.iter()
                .map(|x| {
                    serde_yaml::to_string(x)
                        .unwrap_or_default()
                        .trim()
                        .to_owned()
                })
                .collect(),
        ),
        _ => ParameterValue::NotSet,
    }
}

fn to_yaml(p: &ParameterValue) -> Value {
    match p {
        ParameterValue::NotSet => Value::Null,
        ParameterValue::Bool(b) => Value::Bool(*b),
        ParameterValue::Integer(i) => Value::Number((*i).into()),
        ParameterValue::Double(d) => Value::Number((*d).into()),
        ParameterValue::String(s) => Value::String(s.clone()),
        ParameterValue::BoolArray(v) => {
            Value::Sequence(v.iter().map(|b| Value::Bool(*b)).collect())
        }
        ParameterValue::ByteArray(v) => {
            Value::Sequence(v.iter().map(|b| Value::Number((*b).into())).collect())
        }
        ParameterValue::IntegerArray(v) => {
            Value::Sequence(v.iter().map(|i| Value::Number((*i).into())).collect())
        }
        ParameterValue::DoubleArray(v) => {
            Value::Sequence(v.iter().map(|d| Value::Number((*d).into())).collect())
        }
        ParameterValue::StringArray(v) => Value::Sequence(v.iter().map(|s| item_yaml(s)).collect()),
    }
}

/// One element of a string-array parameter: a list of structured items (the compositor's
/// `objects`) is declared as strings of flow YAML, so an element that parses as a YAML mapping
/// or sequence is that structure again; anything else stays the string it is.
fn item_yaml(s: &str) -> Value {
    match serde_yaml::from_str::<Value>(s) {
        Ok(v @ (Value::Mapping(_) | Value::Sequence(_))) => v,
        _ => Value::String(s.to_owned()),
    }
}

fn set_path(root: &mut Value, key: &str, value: Value) {
    let mut cur = root;
    let parts: Vec<&str> = key.split('.').collect();
    for (i, part) in parts.iter().enumerate() {
        if !cur.is_mapping() {
            *cur = Value::Mapping(Mapping::new());
        }
        let map = cur.as_mapping_mut().expect("made a mapping above");
        let k = Value::String((*part).to_owned());
        if i + 1 == parts.len() {
            map.insert(k, value);
            return;
        }
        cur = map.entry(k).or_insert(Value::Mapping(Mapping::new()));
    }
}

/// Applies parameter `overrides` (dotted keys) to `base` and deserializes the result; an unknown
/// key or a value of the wrong type is an error naming the parameter.
pub fn apply<C: Serialize + DeserializeOwned>(
    base: &C,
    overrides: &[(String, ParameterValue)],
) -> Result<C, ParamError> {
    let known = flatten(base);
    let mut tree = serde_yaml::to_value(base).map_err(|e| ParamError::Invalid {
        key: String::new(),
        message: e.to_string(),
    })?;
    for (key, value) in overrides {
        if !known.iter().any(|(k, _)| k == key) {
            let names: Vec<&str> = known.iter().map(|(k, _)| k.as_str()).collect();
            return Err(ParamError::Unknown {
                key: key.clone(),
                known: names.join(", "),
            });
        }
        set_path(&mut tree, key, to_yaml(value));
    }
    serde_path_to_error::deserialize(tree).map_err(|e| ParamError::Invalid {
        key: e.path().to_string(),
        message: e.inner().to_string(),
    })
}

/// The parameter every ROS 2 node has beside its own; not a key of any stage config.
pub const USE_SIM_TIME: &str = "use_sim_time";

/// The stage config `base` with the node's command-line overrides (`--ros-args -p key:=value`,
/// already loaded by rcl) applied, and the `use_sim_time` it was given. Parameters the config
/// does not know are reported, not ignored; a value outside the range `docs` gives is refused
/// as a set request would be. `hosted` are the values a container gives this node alone,
/// applied last.
pub fn declare<C: Serialize + DeserializeOwned>(
    node: &r2r::Node,
    base: &C,
    docs: &[ParamDoc],
    hosted: &[(String, ParameterValue)],
) -> Result<(C, bool), ParamError> {
    let given = node.params.lock().unwrap_or_else(|e| e.into_inner());
    let mut overrides: Vec<(String, ParameterValue)> = given
        .iter()
        .map(|(k, p)| (k.clone(), p.value.clone()))
        .collect();
    overrides.extend(hosted.iter().cloned());
    let use_sim_time = matches!(
        overrides.iter().rev().find(|(k, _)| k == USE_SIM_TIME),
        Some((_, ParameterValue::Bool(true)))
    );
    overrides.retain(|(k, _)| k != USE_SIM_TIME);
    let config = apply(base, &overrides)?;
    check_ranges(&config, docs)?;
    Ok((config, use_sim_time))
}

/// The first value of `config` outside its range in `docs`.
pub fn check_ranges<C: Serialize>(config: &C, docs: &[ParamDoc]) -> Result<(), ParamError> {
    for (key, value) in flatten(config) {
        if let Some(reason) = docs
            .iter()
            .find(|d| d.key == key)
            .and_then(|d| services::out_of_range(d, &value))
        {
            return Err(ParamError::OutOfRange(reason));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Serialize, Deserialize, PartialEq)]
    #[serde(deny_unknown_fields)]
    struct Merge {
        k: u32,
        lambda_d: f32,
    }
    #[derive(Debug, Serialize, Deserialize, PartialEq)]
    #[serde(deny_unknown_fields)]
    struct Cfg {
        merge: Merge,
        mode: String,
        enabled: bool,
    }
    fn base() -> Cfg {
        Cfg {
            merge: Merge {
                k: 20,
                lambda_d: 0.05,
            },
            mode: "full".into(),
            enabled: true,
        }
    }

    #[test]
    fn flatten_names_nested_keys() {
        let f = flatten(&base());
        let keys: Vec<&str> = f.iter().map(|(k, _)| k.as_str()).collect();
        assert_eq!(keys, ["merge.k", "merge.lambda_d", "mode", "enabled"]);
        assert_eq!(f[0].1, ParameterValue::Integer(20));
        assert_eq!(f[3].1, ParameterValue::Bool(true));
    }

    #[test]
    fn f32_fields_read_as_written() {
        let f = flatten(&base());
        assert_eq!(
            f[1],
            ("merge.lambda_d".to_owned(), ParameterValue::Double(0.05))
        );
    }

    #[test]
    fn overrides_apply_with_numeric_coercion() {
        let got = apply(
            &base(),
            &[
                ("merge.lambda_d".into(), ParameterValue::Double(0.03)),
                ("merge.k".into(), ParameterValue::Integer(10)),
            ],
        )
        .unwrap();
        assert_eq!(
            got.merge,
            Merge {
                k: 10,
                lambda_d: 0.03
            }
        );
        // An integer given for a float parameter (`-p merge.lambda_d:=1`) is accepted.
        let got = apply(
            &base(),
            &[("merge.lambda_d".into(), ParameterValue::Integer(1))],
        )
        .unwrap();
        assert_eq!(got.merge.lambda_d, 1.0);
    }

    #[test]
    fn lists_of_structures_are_string_arrays_of_flow_yaml() {
        #[derive(Debug, Serialize, Deserialize, PartialEq, Default)]
        #[serde(deny_unknown_fields)]
        struct Item {
            name: String,
            size: [f32; 2],
        }
        #[derive(Debug, Serialize, Deserialize, PartialEq, Default)]
        #[serde(deny_unknown_fields)]
        struct Scene {
            items: Vec<Item>,
            tags: Vec<String>,
        }
        let base = Scene {
            items: vec![Item {
                name: "a".into(),
                size: [1.0, 2.0],
            }],
            tags: vec!["x".into()],
        };
        let declared = flatten(&base);
        let ParameterValue::StringArray(items) = &declared[0].1 else {
            panic!("{declared:?}");
        };
        assert_eq!(items.len(), 1);
        let overrides = [
            (
                "items".to_string(),
                ParameterValue::StringArray(vec![
                    items[0].clone(),
                    "{name: b, size: [3, 4]}".into(),
                ]),
            ),
            (
                "tags".to_string(),
                ParameterValue::StringArray(vec!["true".into(), "plain".into()]),
            ),
        ];
        let got = apply(&base, &overrides).unwrap();
        assert_eq!(
            got.items[0], base.items[0],
            "a declared value reads back as itself"
        );
        assert_eq!(got.items[1].name, "b");
        assert_eq!(got.items[1].size, [3.0, 4.0]);
        assert_eq!(got.tags, ["true", "plain"], "scalars stay strings");
    }

    #[test]
    fn unknown_and_mistyped_parameters_are_named() {
        let e = apply(
            &base(),
            &[("merge.lamda".into(), ParameterValue::Double(1.0))],
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("merge.lamda") && e.contains("merge.lambda_d"),
            "{e}"
        );
        let e = apply(
            &base(),
            &[("merge.k".into(), ParameterValue::String("x".into()))],
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("merge.k"), "{e}");
        let e = apply(&base(), &[("merge.k".into(), ParameterValue::Integer(-3))])
            .unwrap_err()
            .to_string();
        assert!(e.contains("merge.k"), "{e}");
    }
}
