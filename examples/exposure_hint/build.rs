//! Link fix for the ROS 2 wheels (docs/setup.md, the fixes the wheels need: libpython): librcl
//! pulls in the `*_rosidl_generator_py` libraries, which use libpython without declaring it, so
//! every binary that links rcl must link libpython itself. The rpath points at the venv
//! interpreter's libpython so the same Python that built the prefix is loaded.
fn main() {
    arlight_ros_build::link_libpython();
}
