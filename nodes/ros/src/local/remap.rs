//! The name a topic has on the graph, found as rcl finds it: a relative name expands into the
//! node's namespace (`~` into the node), then the first `-r [NODE:]FROM:=TO` rule of the
//! process's `--ros-args` whose node (if it names one) is this node and whose expanded FROM is
//! that name gives the expanded TO. The in-process hand-off keys its topics by these names, so
//! a hosted node remapped away from a topic is not handed its messages.

/// The remap rules of `args` (a process's arguments): `-r`/`--remap` values inside
/// `--ros-args` … `--` blocks, in order, as (node, from, to).
pub fn rules(args: &[String]) -> Vec<(Option<String>, String, String)> {
    let mut out = Vec::new();
    let mut in_ros = false;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--ros-args" => in_ros = true,
            "--" => in_ros = false,
            "-r" | "--remap" if in_ros => {
                let Some(rule) = it.next() else { break };
                let Some((lhs, to)) = rule.split_once(":=") else {
                    continue;
                };
                let (node, from) = match lhs.split_once(':') {
                    Some((n, f)) => (Some(n.to_owned()), f),
                    None => (None, lhs),
                };
                out.push((node, from.to_owned(), to.to_owned()));
            }
            _ => {}
        }
    }
    out
}

/// `name` made absolute for node `node` in namespace `ns` (rcl's expansion).
fn expand(name: &str, node: &str, ns: &str) -> String {
    let ns = ns.trim_end_matches('/');
    if name.starts_with('/') {
        name.to_owned()
    } else if let Some(rest) = name.strip_prefix('~') {
        format!("{ns}/{node}{rest}")
    } else {
        format!("{ns}/{name}")
    }
}

/// The graph name of `topic` for node `node` in namespace `ns` under `rules`.
pub fn resolve(
    rules: &[(Option<String>, String, String)],
    node: &str,
    ns: &str,
    topic: &str,
) -> String {
    let name = expand(topic, node, ns);
    rules
        .iter()
        .filter(|(n, from, _)| n.as_deref().is_none_or(|n| n == node) && !from.starts_with("__"))
        .find(|(_, from, _)| expand(from, node, ns) == name)
        .map_or(name, |(_, _, to)| expand(to, node, ns))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(s: &str) -> Vec<String> {
        s.split_whitespace().map(str::to_owned).collect()
    }

    #[test]
    fn rules_for_this_node_or_all_nodes_apply_first_match_wins() {
        let r = rules(&args(
            "arlight container fusion -r not:a:=b --ros-args -r __ns:=/x -r filt:filter/gbuffer:=/gr \
             --remap fusion/gbuffer:=gv -r fusion/gbuffer:=other -- -r c:=d",
        ));
        assert_eq!(r.len(), 4, "{r:?}");
        assert_eq!(resolve(&r, "filt", "/robot", "filter/gbuffer"), "/gr");
        assert_eq!(
            resolve(&r, "illumination", "/robot", "filter/gbuffer"),
            "/robot/filter/gbuffer"
        );
        assert_eq!(resolve(&r, "fusion", "/", "fusion/gbuffer"), "/gv");
        assert_eq!(
            resolve(&r, "fusion", "/robot", "/fusion/gbuffer"),
            "/fusion/gbuffer"
        );
        assert_eq!(resolve(&r, "fusion", "/robot", "~/x"), "/robot/fusion/x");
        assert_eq!(resolve(&r, "a", "/", "c"), "/c", "after `--` the rules end");
    }
}
