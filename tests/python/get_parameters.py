"""rclpy side of the parameter test: asks a node for parameters through the standard
rcl_interfaces/srv/GetParameters service (what `ros2 param get` does) and prints them as JSON.
Usage: get_parameters.py NODE_FQN TIMEOUT_S NAME..."""
import json
import sys
import time

import rclpy
from rcl_interfaces.srv import GetParameters, ListParameters


def value(v):
    # ParameterType: 1 bool, 2 integer, 3 double, 4 string
    return {1: v.bool_value, 2: v.integer_value, 3: v.double_value, 4: v.string_value}.get(v.type)


def main() -> int:
    node_name, timeout, names = sys.argv[1], float(sys.argv[2]), sys.argv[3:]
    rclpy.init()
    node = rclpy.create_node("arlight_param_reader")
    get = node.create_client(GetParameters, f"{node_name}/get_parameters")
    lst = node.create_client(ListParameters, f"{node_name}/list_parameters")
    deadline = time.monotonic() + timeout
    while not (get.service_is_ready() and lst.service_is_ready()):
        rclpy.spin_once(node, timeout_sec=0.05)
        if time.monotonic() > deadline:
            print(json.dumps({"error": "services not available"}))
            return 1
    futures = [get.call_async(GetParameters.Request(names=names)), lst.call_async(ListParameters.Request())]
    while not all(f.done() for f in futures) and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    if not all(f.done() for f in futures):
        print(json.dumps({"error": "no answer"}))
        return 1
    got = dict(zip(names, (value(v) for v in futures[0].result().values)))
    print(json.dumps({"values": got, "names": list(futures[1].result().result.names)}))
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
