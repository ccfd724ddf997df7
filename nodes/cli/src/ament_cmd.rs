//! `arlight ament-install [--prefix DIR]`: installs arlight as the ament package `arlight` into an
//! install prefix, the layout `colcon build` leaves and `ros2 run` / `ros2 launch` (launch_ros)
//! read where a full ROS 2 is installed:
//!
//! - `share/ament_index/resource_index/packages/arlight`: the ament index marker that
//!   `get_package_prefix("arlight")` looks for;
//! - `share/arlight/package.xml`;
//! - `lib/arlight/<exec>`: one small launcher script per executable of the launch files
//!   (`fusion`, `compositor`, `record`, …; the table in `launch::executables`), each running this
//!   program with the arguments that executable stands for;
//! - `share/arlight/launch/` and `share/arlight/config/`: the shipped launch and parameter files
//!   (the launch files find their parameter files as `$(dirname)/../config`).
//!
//! Then, with `DIR` on `AMENT_PREFIX_PATH`, `ros2 launch arlight tum.launch.yaml path:=…` and
//! `ros2 run arlight fusion --ros-args …` start the same processes `arlight launch` starts.
use crate::launch::executables::EXECUTABLES;
use anyhow::{Context, Result};
use clap::Args;
use std::path::{Path, PathBuf};

#[derive(Args)]
pub struct AmentArgs {
    /// Install prefix (created); add it to AMENT_PREFIX_PATH.
    #[arg(long, default_value = ".ros/ament")]
    prefix: PathBuf,
}

const PACKAGE_XML: &str = r#"<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>arlight</name>
  <version>0.1.0</version>
  <description>Probeless light estimation and AR compositing from one RGB-D sensor (Gruber, Ventura, Schmalstieg, IEEE VR 2015): sensor, fusion, depth_filter, illumination and compositor nodes.</description>
  <maintainer email="arlight@example.com">arlight developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>arlight_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <export>
    <build_type>cargo</build_type>
  </export>
</package>
"#;

pub fn run(args: AmentArgs) -> Result<()> {
    let root = std::env::var("ARLIGHT_ROOT")
        .map(PathBuf::from)
        .unwrap_or_else(|_| PathBuf::from("."));
    let program = std::env::current_exe().context("cannot find this program's path")?;
    let prefix = absolute(&args.prefix)?;
    install(&prefix, &root, &program)?;
    say!(
        "installed the ament package arlight into {} ({} executables); add it to AMENT_PREFIX_PATH:\n  export AMENT_PREFIX_PATH={}:$AMENT_PREFIX_PATH",
        prefix.display(),
        EXECUTABLES.len(),
        prefix.display()
    );
    Ok(())
}

fn absolute(p: &Path) -> Result<PathBuf> {
    Ok(if p.is_absolute() {
        p.to_owned()
    } else {
        std::env::current_dir()?.join(p)
    })
}

/// Writes the package into `prefix`: launch and config files from `root`, launchers that run
/// `program` (this binary) with the environment of `root/tools/env.sh`.
fn install(prefix: &Path, root: &Path, program: &Path) -> Result<()> {
    let write = |path: PathBuf, text: &str| -> Result<()> {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir)
                .with_context(|| format!("cannot create {}", dir.display()))?;
        }
        std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))
    };
    write(
        prefix.join("share/ament_index/resource_index/packages/arlight"),
        "",
    )?;
    let share = prefix.join("share/arlight");
    write(share.join("package.xml"), PACKAGE_XML)?;
    for dir in ["launch", "config"] {
        let from = root.join(dir);
        let entries = std::fs::read_dir(&from).with_context(|| {
            format!(
                "cannot read {} (run from the arlight checkout)",
                from.display()
            )
        })?;
        for entry in entries {
            let path = entry?.path();
            if path.extension().is_some_and(|e| e == "yaml") {
                let text = std::fs::read_to_string(&path)
                    .with_context(|| format!("cannot read {}", path.display()))?;
                write(
                    share.join(dir).join(path.file_name().expect("a file")),
                    &text,
                )?;
            }
        }
    }
    let env = absolute(&root.join("tools/env.sh"))?;
    for (exec, arguments) in EXECUTABLES {
        let path = prefix.join("lib/arlight").join(exec);
        let script = format!(
            "#!/bin/bash\n# arlight's `{exec}`, written by `arlight ament-install`.\n. {env} >/dev/null 2>&1\nexec {program} {args} \"$@\"\n",
            env = shell_quote(&env),
            program = shell_quote(program),
            args = arguments.join(" ")
        );
        write(path.clone(), &script)?;
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755))
            .with_context(|| format!("cannot make {} executable", path.display()))?;
    }
    Ok(())
}

/// `path` in single quotes for a shell script.
fn shell_quote(path: &Path) -> String {
    format!("'{}'", path.display().to_string().replace('\'', r"'\''"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quotes_survive_the_shell() {
        assert_eq!(shell_quote(Path::new("/a b/it's")), r"'/a b/it'\''s'");
    }
}
