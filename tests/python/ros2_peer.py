"""A real ROS 2 peer (rclpy, Jazzy, Fast DDS) checking the suite's nodes the way an operator's
`ros2 node/topic/param` would. Run by tests/rclpy_peers.rs with the nodes already up on a
private, loopback-only domain (ROS_DOMAIN_ID, ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST).

    python ros2_peer.py graph NODE [NODE ...]   node names, topic types, no bogus /clock
    python ros2_peer.py params                  list/describe/get/set on /fake_hsr, live effect,
                                                refusals with reasons, /parameter_events
    python ros2_peer.py echo                    /joint_states with default and sensor-data QoS
    python ros2_peer.py clock                   /fake_hsr with use_sim_time follows our /clock

Prints one line per check and exits 1 at the first failure (with the reason).
"""

import sys
import time

import rclpy
from rcl_interfaces.msg import ParameterEvent, ParameterType
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import QoSProfile, ReliabilityPolicy, DurabilityPolicy, qos_profile_sensor_data
from sensor_msgs.msg import JointState

TIMEOUT = 15.0


def fail(msg):
    print(f"FAIL: {msg}", flush=True)
    sys.exit(1)


def ok(msg):
    print(f"ok: {msg}", flush=True)


def spin_until(node, cond, timeout=TIMEOUT):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return True
        rclpy.spin_once(node, timeout_sec=0.05)
    return cond()


def wait_future(node, fut, what):
    if not spin_until(node, fut.done):
        fail(f"{what}: no answer in {TIMEOUT} s")
    return fut.result()


def graph(node, names):
    want = {"/" + n for n in names}
    seen = set()

    def have():
        seen.clear()
        seen.update(ns.rstrip("/") + "/" + n for n, ns in node.get_node_names_and_namespaces())
        return want <= seen

    if not spin_until(node, have):
        fail(f"nodes {sorted(want - seen)} not in the graph (saw {sorted(seen)})")
    ok(f"nodes in the graph: {sorted(want)}")
    topics = {}

    def has_topics():
        topics.clear()
        topics.update(dict(node.get_topic_names_and_types()))
        return "/joint_states" in topics and "/parameter_events" in topics

    if not spin_until(node, has_topics):
        fail(f"/joint_states or /parameter_events missing: {sorted(topics)}")
    for name, types in topics.items():
        if len(types) != 1:
            fail(f"{name} has {len(types)} types {types}: `ros2 topic echo` refuses it")
    if topics["/joint_states"] != ["sensor_msgs/msg/JointState"]:
        fail(f"/joint_states type {topics['/joint_states']}")
    if topics["/parameter_events"] != ["rcl_interfaces/msg/ParameterEvent"]:
        fail(f"/parameter_events type {topics['/parameter_events']}")
    if "/clock" in topics and topics["/clock"] != ["rosgraph_msgs/msg/Clock"]:
        fail(f"/clock is typed {topics['/clock']}, a real /clock is rosgraph_msgs/msg/Clock")
    ok(f"{len(topics)} topics, one type each; /clock not mistyped")
    for n in names:
        services = dict(node.get_service_names_and_types_by_node(n, "/"))
        for s, t in [("set_parameters", "SetParameters"), ("describe_parameters", "DescribeParameters")]:
            if services.get(f"/{n}/{s}") != [f"rcl_interfaces/srv/{t}"]:
                fail(f"/{n}/{s} not served as rcl_interfaces/srv/{t}: {services}")
    ok("every node serves its parameter services")


def count_joint_states(node, seconds):
    stamps = []
    sub = node.create_subscription(JointState, "/joint_states", lambda m: stamps.append(time.monotonic()), 10)
    spin_until(node, lambda: len(stamps) > 5)
    stamps.clear()
    end = time.monotonic() + seconds
    spin_until(node, lambda: time.monotonic() > end, seconds + 1)
    node.destroy_subscription(sub)
    return len(stamps) / seconds


def params(node):
    client = AsyncParameterClient(node, "/fake_hsr")
    if not client.wait_for_services(timeout_sec=TIMEOUT):
        fail("the parameter services of /fake_hsr are not available")
    events = []
    node.create_subscription(
        ParameterEvent,
        "/parameter_events",
        events.append,
        QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE),
    )
    names = wait_future(node, client.list_parameters(), "list_parameters").result.names
    for n in ["rate_hz", "urdf_file", "wrist.noise", "receiver.behaviour", "use_sim_time"]:
        if n not in names:
            fail(f"list_parameters lacks {n}: {names}")
    ok(f"list_parameters: {len(names)} names")
    d = wait_future(node, client.describe_parameters(["rate_hz", "urdf_file"]), "describe").descriptors
    rate, urdf = d
    if rate.read_only or rate.type != ParameterType.PARAMETER_DOUBLE or "Hz" not in rate.description:
        fail(f"rate_hz descriptor {rate}")
    if not rate.floating_point_range or rate.floating_point_range[0].to_value != 1000.0:
        fail(f"rate_hz has no range: {rate}")
    if not urdf.read_only or "urdf" not in urdf.description.lower():
        fail(f"urdf_file descriptor {urdf}")
    ok(f"describe: rate_hz live {rate.description!r} [{rate.floating_point_range[0].from_value}, "
       f"{rate.floating_point_range[0].to_value}], urdf_file read-only")
    values = wait_future(node, client.get_parameters(["rate_hz"]), "get").values
    if values[0].double_value != 100.0:
        fail(f"rate_hz = {values[0]}")
    before = count_joint_states(node, 2.0)
    r = wait_future(node, client.set_parameters([Parameter("rate_hz", value=50.0)]), "set").results[0]
    if not r.successful:
        fail(f"set rate_hz 50.0 refused: {r.reason}")
    after = count_joint_states(node, 2.0)
    # the rate halves (wide bands: the test machine may be busy)
    if not (before >= 60 and after <= 55 and 0.4 <= after / before <= 0.65):
        fail(f"/joint_states at {before:.1f} Hz before and {after:.1f} Hz after rate_hz 100 -> 50")
    ok(f"set rate_hz 50: /joint_states {before:.0f} Hz -> {after:.0f} Hz")
    if not spin_until(node, lambda: any(
            e.node == "/fake_hsr" and any(p.name == "rate_hz" and p.value.double_value == 50.0
                                          for p in e.changed_parameters) for e in events)):
        fail(f"no /parameter_events for rate_hz: {events}")
    ok("/parameter_events reported the change")
    refusals = [
        (Parameter("rate_hz", value=-5.0), "range"),
        (Parameter("rate_hz", value=5), "type"),
        (Parameter("urdf_file", value="/tmp/x.urdf"), "read-only"),
        (Parameter("use_sim_time", value=True), "start-up"),
        (Parameter("receiver.behaviour", value="no-such-behaviour"), "read-only"),
        (Parameter("no_such_parameter", value=1.0), "not declared"),
    ]
    results = wait_future(node, client.set_parameters([p for p, _ in refusals]), "set").results
    for (p, why), r in zip(refusals, results):
        if r.successful or why not in r.reason:
            fail(f"set {p.name}={p.value!r}: successful={r.successful} reason={r.reason!r} (want {why!r})")
        ok(f"set {p.name}={p.value!r} refused: {r.reason}")
    values = wait_future(node, client.get_parameters(["rate_hz", "urdf_file"]), "get").values
    if values[0].double_value != 50.0 or values[1].string_value != "":
        fail(f"a refused set changed something: {values}")
    ok("refused sets changed nothing")

    # the executor: a value its start-up check refuses is refused live too
    ex = AsyncParameterClient(node, "/dmp_executor")
    if not ex.wait_for_services(timeout_sec=TIMEOUT):
        fail("the parameter services of /dmp_executor are not available")
    results = wait_future(node, ex.set_parameters([
        Parameter("speed.near", value=0.1),
        Parameter("goal_tolerance", value=-1.0),
        Parameter("command_mode", value="no-such-mode"),
    ]), "set").results
    if not results[0].successful:
        fail(f"speed.near 0.1 refused: {results[0].reason}")
    if results[1].successful or "goal_tolerance" not in results[1].reason:
        fail(f"goal_tolerance -1: {results[1]}")
    if results[2].successful or "read-only" not in results[2].reason:
        fail(f"command_mode: {results[2]}")
    ok(f"dmp_executor: speed.near 0.1 accepted; goal_tolerance -1 refused ({results[1].reason}); "
       f"command_mode read-only")


def echo(node):
    got = {"default": 0, "sensor": 0}
    node.create_subscription(JointState, "/joint_states", lambda m: got.__setitem__("default", got["default"] + 1), 10)
    node.create_subscription(JointState, "/joint_states", lambda m: got.__setitem__("sensor", got["sensor"] + 1),
                             qos_profile_sensor_data)
    if not spin_until(node, lambda: min(got.values()) >= 20):
        fail(f"/joint_states messages received: {got}")
    ok(f"/joint_states with default and sensor-data QoS: {got}")


def clock(node):
    from rosgraph_msgs.msg import Clock
    from builtin_interfaces.msg import Time

    t0 = 1000.0
    pub = node.create_publisher(Clock, "/clock", QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))
    start = time.monotonic()

    def sim_now():
        return t0 + (time.monotonic() - start)

    def tick():
        t = sim_now()
        pub.publish(Clock(clock=Time(sec=int(t), nanosec=int((t % 1) * 1e9))))

    node.create_timer(0.01, tick)
    stamps = []
    node.create_subscription(JointState, "/joint_states",
                             lambda m: stamps.append((sim_now(), m.header.stamp.sec + m.header.stamp.nanosec * 1e-9)), 10)
    if not spin_until(node, lambda: len([1 for _, s in stamps if s >= t0]) >= 50):
        fail(f"no /joint_states stamped on the simulated clock: last {stamps[-3:]}")
    recent = [(ours, theirs) for ours, theirs in stamps if theirs >= t0][-20:]
    worst = max(abs(ours - theirs) for ours, theirs in recent)
    if worst > 0.5:
        fail(f"/joint_states stamps {worst:.3f} s off the simulated clock: {recent[-3:]}")
    ok(f"/joint_states stamped on /clock (t0 {t0} s): within {worst * 1000:.0f} ms of it")
    types = dict(node.get_topic_names_and_types()).get("/clock")
    if types != ["rosgraph_msgs/msg/Clock"]:
        fail(f"/clock types {types}")
    ok("/clock has the one type rosgraph_msgs/msg/Clock")
    client = AsyncParameterClient(node, "/fake_hsr")
    if not client.wait_for_services(timeout_sec=TIMEOUT):
        fail("the parameter services of /fake_hsr are not available")
    v = wait_future(node, client.get_parameters(["use_sim_time"]), "get").values[0]
    if not v.bool_value:
        fail(f"use_sim_time reads {v}")
    ok("use_sim_time reads true")


def main():
    if len(sys.argv) < 2:
        fail(__doc__)
    rclpy.init()
    node = rclpy.create_node("hsr_handover_peer_check")
    try:
        what = sys.argv[1]
        if what == "graph":
            graph(node, sys.argv[2:])
        elif what == "params":
            params(node)
        elif what == "echo":
            echo(node)
        elif what == "clock":
            clock(node)
        else:
            fail(f"unknown check {what!r}")
    finally:
        node.destroy_node()
        rclpy.shutdown()


if __name__ == "__main__":
    main()
