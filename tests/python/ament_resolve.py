"""Resolves a package's executable the way launch_ros (`Node(package=…, executable=…)`,
`ExecutableInPackage`) and `ros2 run` do: through the ament index on AMENT_PREFIX_PATH.
Usage: ament_resolve.py PACKAGE EXECUTABLE — prints JSON {executable, share}."""
import json
import os
import sys

from ament_index_python.packages import get_package_prefix, get_package_share_directory


def main() -> int:
    package, executable = sys.argv[1], sys.argv[2]
    path = os.path.join(get_package_prefix(package), "lib", package, executable)
    if not (os.path.isfile(path) and os.access(path, os.X_OK)):
        print(json.dumps({"error": f"{path} is not an executable file"}))
        return 1
    print(json.dumps({"executable": path, "share": get_package_share_directory(package)}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
