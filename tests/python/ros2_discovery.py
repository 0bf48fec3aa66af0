"""What an operator's fresh `ros2 param get` and `ros2 topic pub --once` meet, measured with
rclpy (Jazzy, Fast DDS) against the suite's nodes. Run by benches/ros2_discovery.rs
with the nodes up on a private loopback domain.

    python ros2_discovery.py services N NODE   N fresh participants, each: wait for
                                               NODE's get_parameters, then time its first call
    python ros2_discovery.py oneshot N TOPIC D N fresh participants, each: a reliable
                                               std_msgs/String publisher on TOPIC, wait for a
                                               matched subscriber + D ms, publish
                                               "probe <i>" once, leave 0.1 s later (--once)

Prints one JSON line per try.
"""

import json
import sys
import time

import rclpy
from rcl_interfaces.srv import GetParameters
from rclpy.context import Context
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import String


def fresh(name):
    ctx = Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node(name, context=ctx)
    ex = rclpy.executors.SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    return ctx, node, ex


def services(n, target):
    for i in range(n):
        ctx, node, ex = fresh(f"probe_client_{i}")
        cli = node.create_client(GetParameters, f"/{target}/get_parameters")
        t_start = time.monotonic()
        ready = cli.wait_for_service(timeout_sec=10.0)
        t_ready = time.monotonic()
        fut = cli.call_async(GetParameters.Request(names=["use_sim_time"]))
        end = t_ready + 10.0
        while not fut.done() and time.monotonic() < end:
            ex.spin_once(timeout_sec=0.005)
        t_done = time.monotonic()
        print(json.dumps({"try": i, "discovered_s": t_ready - t_start, "ready": ready,
                          "answered": fut.done(), "first_call_s": t_done - t_ready}), flush=True)
        node.destroy_node()
        rclpy.shutdown(context=ctx)


def oneshot(n, topic, delay_ms):
    for i in range(n):
        ctx, node, ex = fresh(f"probe_pub_{i}")
        pub = node.create_publisher(String, topic, QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
        t0 = time.monotonic()
        while pub.get_subscription_count() < 1 and time.monotonic() < t0 + 10.0:
            ex.spin_once(timeout_sec=0.01)
        matched = time.monotonic()
        time.sleep(delay_ms / 1000.0)
        pub.publish(String(data=f"probe {i} after {delay_ms} ms"))
        # `ros2 topic pub --once` keeps the publisher ~0.1 s, then leaves
        time.sleep(0.1)
        print(json.dumps({"try": i, "matched_s": matched - t0, "published": f"probe {i} after {delay_ms} ms",
                          "wall": time.time()}), flush=True)
        node.destroy_node()
        rclpy.shutdown(context=ctx)


def main():
    what, n, arg = sys.argv[1], int(sys.argv[2]), sys.argv[3]
    if what == "services":
        services(n, arg)
    else:
        oneshot(n, arg, int(sys.argv[4]))


if __name__ == "__main__":
    main()
