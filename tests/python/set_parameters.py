"""rclpy side of the live-parameter test: sets parameters one request at a time through the
standard rcl_interfaces/srv/SetParameters service (what `ros2 param set` does), then reads them
back with GetParameters (the node has applied or refused each before answering), listening to
/parameter_events meanwhile (what rqt_reconfigure watches); prints JSON: the values, and the
changed parameters of each event the node published.
Usage: set_parameters.py NODE_FQN TIMEOUT_S NAME=JSON_VALUE..."""
import json
import sys
import time

import rclpy
from rcl_interfaces.msg import Parameter, ParameterEvent, ParameterType, ParameterValue
from rclpy.qos import qos_profile_parameter_events
from rcl_interfaces.srv import GetParameters, SetParameters


def to_msg(name, v):
    p = ParameterValue()
    if isinstance(v, bool):
        p.type, p.bool_value = ParameterType.PARAMETER_BOOL, v
    elif isinstance(v, int):
        p.type, p.integer_value = ParameterType.PARAMETER_INTEGER, v
    elif isinstance(v, float):
        p.type, p.double_value = ParameterType.PARAMETER_DOUBLE, v
    else:
        p.type, p.string_value = ParameterType.PARAMETER_STRING, str(v)
    return Parameter(name=name, value=p)


def value(v):
    return {1: v.bool_value, 2: v.integer_value, 3: v.double_value, 4: v.string_value}.get(v.type)


def call(node, client, request, deadline):
    future = client.call_async(request)
    while not future.done() and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    return future.result() if future.done() else None


def main() -> int:
    node_name, timeout = sys.argv[1], float(sys.argv[2])
    sets = [a.split("=", 1) for a in sys.argv[3:]]
    rclpy.init()
    node = rclpy.create_node("arlight_param_writer")
    set_client = node.create_client(SetParameters, f"{node_name}/set_parameters")
    get_client = node.create_client(GetParameters, f"{node_name}/get_parameters")
    events = []

    def on_event(e: ParameterEvent) -> None:
        if e.node == node_name:
            events.append({p.name: value(p.value) for p in e.changed_parameters})

    node.create_subscription(ParameterEvent, "/parameter_events", on_event, qos_profile_parameter_events)
    deadline = time.monotonic() + timeout
    # The events subscription is made first: by the time the services are discovered, the
    # node's event publisher is matched too.
    while not (set_client.service_is_ready() and get_client.service_is_ready()):
        rclpy.spin_once(node, timeout_sec=0.05)
        if time.monotonic() > deadline:
            print(json.dumps({"error": "services not available"}))
            return 1
    for name, text in sets:
        if call(node, set_client, SetParameters.Request(parameters=[to_msg(name, json.loads(text))]), deadline) is None:
            print(json.dumps({"error": f"no answer to setting {name}"}))
            return 1
    names = sorted({name for name, _ in sets})
    got = call(node, get_client, GetParameters.Request(names=names), deadline)
    if got is None:
        print(json.dumps({"error": "no answer to get"}))
        return 1
    # The events of the accepted changes, published before the set was answered.
    end = time.monotonic() + 1.0
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    print(json.dumps({"values": dict(zip(names, (value(v) for v in got.values))), "events": events}))
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
