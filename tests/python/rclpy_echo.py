"""Shared by the rclpy echo scripts of the graph tests: subscribes with a reliable, volatile QoS
(which matches every arlight publisher) and prints what each message's formatter returns, one
JSON object per line as messages arrive, until the timeout (tests/common/rclpy.rs reads them)."""
import json
import time

import rclpy
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy


def echo(node_name, subscriptions, timeout, depth=50):
    """subscriptions: (message type, topic, formatter returning a list of JSON-able dicts)."""
    rclpy.init()
    node = rclpy.create_node(node_name)
    qos = QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE,
    )

    def printer(formatter):
        def on_message(m):
            for line in formatter(m):
                print(json.dumps(line), flush=True)

        return on_message

    for msg_type, topic, formatter in subscriptions:
        node.create_subscription(msg_type, topic, printer(formatter), qos)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.1)
    node.destroy_node()
    rclpy.shutdown()
    return 0
