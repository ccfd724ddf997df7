//! Build-script helper shared by every crate whose binaries or tests link rcl.
//!
//! The ROS 2 wheels' librcl pulls in the `*_rosidl_generator_py` libraries, which use libpython
//! without declaring it (docs/setup.md, "The three fixes the wheels need": libpython).
//! `cargo:rustc-link-arg-*` applies only to the package that prints it, so each such package calls
//! [`link_libpython`] from its build.rs.
use std::process::Command;

/// Links libpython of the project's ROS prefix interpreter into every linked target of the
/// package (binaries, unit-test and integration-test executables), with an rpath so the
/// interpreter that built the prefix is the one loaded.
pub fn link_libpython() {
    println!("cargo:rerun-if-env-changed=ARLIGHT_PREFIX");
    let python = std::env::var("ARLIGHT_PREFIX")
        .map(|p| format!("{p}/bin/python"))
        .unwrap_or_else(|_| "python3".into());
    let out = Command::new(&python)
        .args(["-c", "import sysconfig as s; print(s.get_config_var('LIBDIR')); print(s.get_config_var('VERSION'))"])
        .output();
    let (libdir, version) = match out {
        Ok(o) if o.status.success() => {
            let text = String::from_utf8_lossy(&o.stdout).into_owned();
            let mut lines = text.lines();
            (lines.next().unwrap_or("").to_owned(), lines.next().unwrap_or("3.11").to_owned())
        }
        _ => panic!(
            "cannot run {python} to find libpython: run ./tools/setup.sh (or `. tools/env.sh`) first"
        ),
    };
    let arg =
        format!("-Wl,-rpath,{libdir},-L{libdir},--no-as-needed,-lpython{version},--as-needed");
    println!("cargo:rustc-link-arg={arg}");
}
