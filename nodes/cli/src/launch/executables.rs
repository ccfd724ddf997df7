//! arlight's executables by the names launch files use (`exec:`), and the `arlight` arguments
//! each one stands for — one table for the launcher and for the ament package that
//! `arlight ament-install` writes (so `ros2 run arlight fusion` and `ros2 launch` find the same
//! programs `arlight launch` starts).

/// `(exec, arlight arguments)`.
pub const EXECUTABLES: &[(&str, &[&str])] = &[
    ("sensor", &["node", "sensor"]),
    ("fusion", &["node", "fusion"]),
    ("depth_filter", &["node", "depth_filter"]),
    ("illumination", &["node", "illumination"]),
    ("compositor", &["node", "compositor"]),
    ("container", &["container"]),
    ("record", &["record"]),
    ("replay", &["replay"]),
];

/// The `arlight` arguments of executable `exec`, `None` for a name arlight does not have.
pub fn arguments(exec: &str) -> Option<&'static [&'static str]> {
    EXECUTABLES
        .iter()
        .find(|(name, _)| *name == exec)
        .map(|(_, args)| *args)
}

/// True for the five stage nodes (`arlight node <exec>`), the ones that can be managed nodes.
pub fn is_stage(exec: &str) -> bool {
    arguments(exec).is_some_and(|a| a.first() == Some(&"node"))
}

/// The executables' names, for error messages.
pub fn names() -> String {
    EXECUTABLES
        .iter()
        .map(|(name, _)| *name)
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_stage_node_and_the_bag_tools() {
        assert_eq!(
            arguments("depth_filter"),
            Some(&["node", "depth_filter"][..])
        );
        assert_eq!(arguments("record"), Some(&["record"][..]));
        assert_eq!(arguments("talker"), None);
        assert!(names().contains("compositor"));
    }
}
