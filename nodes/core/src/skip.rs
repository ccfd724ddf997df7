//! The one rule for tests that need what a machine may lack (a Vulkan adapter, an OpenNI2
//! driver): without it they skip and say why, except under CI (`CI=true`, as GitHub Actions and
//! GitLab set it). CI installs all of it (it runs as root, with lavapipe and libopenni2-0), so
//! a skip there would pass a test that never ran: there it fails.

/// Whether `ci`, the value of the `CI` variable, marks a CI run (`true` or `1`).
pub fn is_ci(ci: Option<&str>) -> bool {
    matches!(
        ci.map(str::to_ascii_lowercase).as_deref(),
        Some("true" | "1")
    )
}

/// Reports that `test` cannot run because `why` (which names what is missing and how to get
/// it): under CI it panics with it, elsewhere it prints it to stderr and the test returns.
pub fn skip(test: &str, why: &str) {
    if is_ci(std::env::var("CI").ok().as_deref()) {
        panic!("{test} cannot run under CI=true: {why}");
    }
    eprintln!("{test}: SKIPPED (under CI=true this fails): {why}");
}

#[cfg(test)]
mod tests {
    use super::is_ci;

    #[test]
    fn ci_is_true_or_one() {
        assert!(is_ci(Some("true")) && is_ci(Some("TRUE")) && is_ci(Some("1")));
        assert!(!is_ci(None) && !is_ci(Some("")) && !is_ci(Some("false")) && !is_ci(Some("0")));
    }
}
