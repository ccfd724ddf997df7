use super::*;

fn range(text: &str) -> Range {
    let doc = format!("## s\n\n| key | default | range | meaning |\n|---|---|---|---|\n| `x` | 1 | {text} | x |\n");
    super::super::docs::parse_section(&doc, "s").unwrap()[0]
        .range
        .unwrap()
}

#[test]
fn open_bounds_move_inside_for_ros_inclusive_ranges() {
    let r = integer_range(range("(0, 10)"));
    assert_eq!((r.from_value, r.to_value, r.step), (1, 9, 1));
    let r = integer_range(range("[1, ∞)"));
    assert_eq!((r.from_value, r.to_value), (1, i64::MAX));
    let r = floating_point_range(range("(0, 90]"));
    assert!(r.from_value > 0.0 && r.from_value < 1e-300 && r.to_value == 90.0);
    let r = floating_point_range(range("[0, 1)"));
    assert!(r.from_value == 0.0 && r.to_value < 1.0 && r.to_value > 0.999_999);
    let r = floating_point_range(range("(−∞, ∞)"));
    assert!(r.from_value == f64::NEG_INFINITY && r.to_value == f64::INFINITY);
}

#[test]
fn out_of_range_names_key_value_range_and_checks_each_element() {
    let doc = ParamDoc {
        key: "tracking.iterations".into(),
        description: "ICP iterations per level".into(),
        range: Some(range("[0, 100]")),
    };
    assert_eq!(
        out_of_range(&doc, &ParameterValue::IntegerArray(vec![10, 5, 4])),
        None
    );
    let e = out_of_range(&doc, &ParameterValue::IntegerArray(vec![10, 500, 4])).unwrap();
    assert!(
        e.contains("tracking.iterations") && e.contains("500") && e.contains("[0, 100]"),
        "{e}"
    );
    assert_eq!(
        out_of_range(&doc, &ParameterValue::String("x".into())),
        None,
        "a string has no range: its type is refused by the config"
    );
}

#[test]
fn list_follows_prefixes_and_depth_as_rclcpp() {
    let values: Vec<(String, ParameterValue)> =
        ["merge.k", "merge.lambda_d", "min_weight", "a.b.c"]
            .iter()
            .map(|k| (k.to_string(), ParameterValue::Integer(1)))
            .collect();
    let req = |prefixes: &[&str], depth: u64| srv::ListParameters::Request {
        prefixes: prefixes.iter().map(|p| p.to_string()).collect(),
        depth,
    };
    let all = list(&values, &req(&[], 0));
    assert_eq!(all.names.len(), 4);
    assert_eq!(all.prefixes, ["merge", "a.b"]);
    assert_eq!(list(&values, &req(&[], 1)).names, ["min_weight"]);
    assert_eq!(
        list(&values, &req(&["merge"], 0)).names,
        ["merge.k", "merge.lambda_d"]
    );
    assert!(
        list(&values, &req(&["a"], 1)).names.is_empty(),
        "a.b.c is two below a"
    );
    assert_eq!(list(&values, &req(&["a"], 2)).names, ["a.b.c"]);
}

#[test]
fn values_cross_the_message_unchanged() {
    for v in [
        ParameterValue::Bool(true),
        ParameterValue::Integer(-3),
        ParameterValue::Double(0.05),
        ParameterValue::String("cpu".into()),
        ParameterValue::IntegerArray(vec![10, 5, 4]),
        ParameterValue::DoubleArray(vec![0.0, 0.9]),
        ParameterValue::StringArray(vec!["{name: a}".into()]),
        ParameterValue::NotSet,
    ] {
        assert_eq!(from_msg(&to_msg(&v)), v);
    }
}
