"""rclpy side of the parameter-descriptor test: describes parameters through the standard
rcl_interfaces/srv/DescribeParameters service (what `ros2 param describe` does), sends set
requests through SetParameters (one request per NAME=JSON) and SetParametersAtomically (one
request per `atomic:NAME=JSON;NAME=JSON`), then reads the values back with GetParameters; prints
one JSON object.
Usage: param_services.py NODE_FQN TIMEOUT_S DESCRIBE_NAMES(comma-separated) [SET...]"""
import json
import sys
import time

import rclpy
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import (DescribeParameters, GetParameters, SetParameters,
                                SetParametersAtomically)


def to_msg(name, v):
    p = ParameterValue()
    if isinstance(v, bool):
        p.type, p.bool_value = ParameterType.PARAMETER_BOOL, v
    elif isinstance(v, int):
        p.type, p.integer_value = ParameterType.PARAMETER_INTEGER, v
    elif isinstance(v, float):
        p.type, p.double_value = ParameterType.PARAMETER_DOUBLE, v
    elif isinstance(v, list):
        p.type, p.string_array_value = ParameterType.PARAMETER_STRING_ARRAY, [str(x) for x in v]
    else:
        p.type, p.string_value = ParameterType.PARAMETER_STRING, str(v)
    return Parameter(name=name, value=p)


def value(v):
    return {1: v.bool_value, 2: v.integer_value, 3: v.double_value, 4: v.string_value,
            9: list(v.string_array_value)}.get(v.type)


def number(x):
    # JSON has no infinity: say it as a string.
    return x if abs(x) != float("inf") else ("inf" if x > 0 else "-inf")


def descriptor(d):
    return {
        "type": d.type,
        "description": d.description,
        "read_only": d.read_only,
        "additional_constraints": d.additional_constraints,
        "integer_range": [[r.from_value, r.to_value, r.step] for r in d.integer_range],
        "floating_point_range": [[number(r.from_value), number(r.to_value), r.step]
                                 for r in d.floating_point_range],
    }


def call(node, client, request, deadline):
    future = client.call_async(request)
    while not future.done() and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    return future.result() if future.done() else None


def assignments(text):
    return [(n, json.loads(v)) for n, v in (a.split("=", 1) for a in text.split(";"))]


def main() -> int:
    node_name, timeout, describe = sys.argv[1], float(sys.argv[2]), sys.argv[3].split(",")
    rclpy.init()
    node = rclpy.create_node("arlight_param_describer")
    clients = {
        "describe": node.create_client(DescribeParameters, f"{node_name}/describe_parameters"),
        "set": node.create_client(SetParameters, f"{node_name}/set_parameters"),
        "atomic": node.create_client(SetParametersAtomically,
                                     f"{node_name}/set_parameters_atomically"),
        "get": node.create_client(GetParameters, f"{node_name}/get_parameters"),
    }
    deadline = time.monotonic() + timeout
    while not all(c.service_is_ready() for c in clients.values()):
        rclpy.spin_once(node, timeout_sec=0.05)
        if time.monotonic() > deadline:
            print(json.dumps({"error": "services not available"}))
            return 1
    got = call(node, clients["describe"], DescribeParameters.Request(names=describe), deadline)
    if got is None:
        print(json.dumps({"error": "no answer to describe"}))
        return 1
    out = {"descriptors": {d.name: descriptor(d) for d in got.descriptors}, "sets": []}
    touched = set()
    for arg in sys.argv[4:]:
        atomic = arg.startswith("atomic:")
        changes = assignments(arg[len("atomic:"):] if atomic else arg)
        params = [to_msg(n, v) for n, v in changes]
        if atomic:
            r = call(node, clients["atomic"], SetParametersAtomically.Request(parameters=params),
                     deadline)
            results = None if r is None else [r.result]
        else:
            r = call(node, clients["set"], SetParameters.Request(parameters=params), deadline)
            results = None if r is None else r.results
        if results is None:
            print(json.dumps({"error": f"no answer to setting {arg}"}))
            return 1
        out["sets"].append({"request": arg, "results": [
            {"successful": x.successful, "reason": x.reason} for x in results]})
        touched.update(n for n, _ in changes)
    names = sorted(touched | set(describe))
    got = call(node, clients["get"], GetParameters.Request(names=names), deadline)
    if got is None:
        print(json.dumps({"error": "no answer to get"}))
        return 1
    out["values"] = dict(zip(names, (value(v) for v in got.values)))
    print(json.dumps(out))
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
