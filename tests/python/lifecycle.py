"""rclpy side of the lifecycle test: drives a managed node through lifecycle_msgs' services as
`ros2 lifecycle` and nav2's lifecycle manager do, and prints one JSON list of the answers.
Commands: `get` (the state's label), `transitions` (labels available now), or a transition label
(`configure`, `activate`, …: sent by label with id 0; the answer is whether it succeeded).
Usage: lifecycle.py NODE_FQN TIMEOUT_S COMMAND..."""
import json
import sys
import time

import rclpy
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState, GetAvailableTransitions, GetState


def call(node, client, request, deadline):
    while not client.service_is_ready():
        rclpy.spin_once(node, timeout_sec=0.05)
        if time.monotonic() > deadline:
            raise TimeoutError(client.srv_name)
    future = client.call_async(request)
    while not future.done():
        rclpy.spin_once(node, timeout_sec=0.05)
        if time.monotonic() > deadline:
            raise TimeoutError(client.srv_name)
    return future.result()


def main() -> int:
    target, timeout, commands = sys.argv[1], float(sys.argv[2]), sys.argv[3:]
    rclpy.init()
    node = rclpy.create_node("arlight_lifecycle_client")
    get = node.create_client(GetState, f"{target}/get_state")
    change = node.create_client(ChangeState, f"{target}/change_state")
    available = node.create_client(GetAvailableTransitions, f"{target}/get_available_transitions")
    deadline = time.monotonic() + timeout
    out = []
    for c in commands:
        if c == "get":
            out.append(call(node, get, GetState.Request(), deadline).current_state.label)
        elif c == "transitions":
            r = call(node, available, GetAvailableTransitions.Request(), deadline)
            out.append([t.transition.label for t in r.available_transitions])
        else:
            req = ChangeState.Request(transition=Transition(id=0, label=c))
            out.append(call(node, change, req, deadline).success)
    print(json.dumps(out))
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
