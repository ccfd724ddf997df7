"""rclpy side of the diagnostics test: the official Python client, from the same ROS prefix,
subscribes to /diagnostics (diagnostic_msgs/DiagnosticArray) and prints every status whose name
starts with one of PREFIXES as one JSON line, as it arrives, until TIMEOUT_S.
Usage: echo_diagnostics.py TIMEOUT_S PREFIX..."""
import sys

from diagnostic_msgs.msg import DiagnosticArray
from rclpy_echo import echo


def main() -> int:
    timeout, prefixes = float(sys.argv[1]), tuple(sys.argv[2:])

    def statuses(m):
        return [
            {
                "name": s.name,
                # A msg `byte` is a one-byte bytes object in rclpy.
                "level": ord(s.level),
                "message": s.message,
                "hardware_id": s.hardware_id,
                "values": {kv.key: kv.value for kv in s.values},
            }
            for s in m.status
            if s.name.startswith(prefixes)
        ]

    return echo("arlight_diagnostics_echo", [(DiagnosticArray, "/diagnostics", statuses)], timeout)


if __name__ == "__main__":
    sys.exit(main())
