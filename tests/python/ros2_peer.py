"""A real ROS 2 peer (rclpy, Jazzy, Fast DDS) checking the suite's nodes the way an operator's
`ros2 node/topic/param` would. Run by tests/rclpy_peers.rs with the nodes already up on a
private, loopback-only domain (ROS_DOMAIN_ID, ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST).

    python ros2_peer.py graph NODE [NODE ...]   node names, topic types, no bogus /clock
    python ros2_peer.py params                  list/describe/get/set on /fake_hsr, live effect,
                                                refusals with reasons, /parameter_events
    python ros2_peer.py echo                    /joint_states with default and sensor-data QoS
    python ros2_peer.py clock                   /fake_hsr with use_sim_time follows our /clock
    python ros2_peer.py action                  `ros2 action send_goal /handover/execute` with the
                                                suite's own interface package built by rosidl:
                                                feedback phases, result, /handover/plan echoed
    python ros2_peer.py set NODE NAME VALUE ok|refused
                                                `ros2 param set NODE NAME VALUE` (a string):
                                                taken, or refused with a reason (printed)
    python ros2_peer.py hri X Y                 stands in for hri_fullbody (REP 155): a standing
                                                receiver at (X, Y) in odom and a seated bystander
                                                farther away, as /humans/bodies/tracked, per-body
                                                posture topics and body/head frames on /tf; then
                                                runs `action` and checks the plan's context
    python ros2_peer.py hsr URDF                plays the HSR until stdin closes: joint states,
                                                odometry and a wrist wrench at 100 Hz; follows the
                                                arm, base and gripper trajectories it is sent,
                                                checking each against the URDF's limits

Prints one line per check and exits 1 at the first failure (with the reason).
"""

import json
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


def urdf_limits(path):
    import xml.etree.ElementTree as ET
    limits = {}
    for j in ET.parse(path).getroot().iter("joint"):
        lim = j.find("limit")
        if lim is not None and j.get("type") in ("revolute", "prismatic"):
            limits[j.get("name")] = (float(lim.get("lower")), float(lim.get("upper")), float(lim.get("velocity")))
    return limits


def hsr(node, urdf):
    """A stand-in for the HSR's controllers, in rclpy: what the executor commands must be valid
    for a real joint_trajectory_controller, and the joint states it reads come from here."""
    import threading
    from geometry_msgs.msg import WrenchStamped
    from nav_msgs.msg import Odometry
    from trajectory_msgs.msg import JointTrajectory

    limits = urdf_limits(urdf)
    q = {"arm_lift_joint": 0.05, "arm_flex_joint": -0.7, "arm_roll_joint": 0.0, "wrist_flex_joint": -0.87,
         "wrist_roll_joint": 0.0, "head_pan_joint": 0.0, "head_tilt_joint": -0.3, "hand_motor_joint": 0.0,
         "odom_x": 0.0, "odom_y": 0.0, "odom_t": 0.0}
    running = {}  # controller -> (start time, names, [(t, positions)], start positions)
    problems = []
    got = {"arm": 0, "base": 0, "gripper": 0, "points": 0}
    done = threading.Event()
    threading.Thread(target=lambda: (sys.stdin.read(), done.set()), daemon=True).start()

    def on_trajectory(controller):
        def cb(msg):
            got[controller] += 1
            now = time.time()
            t0 = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
            start = t0 if t0 > 0 else now
            pts = [(p.time_from_start.sec + p.time_from_start.nanosec * 1e-9, list(p.positions)) for p in msg.points]
            unknown = [n for n in msg.joint_names if n not in q]
            if unknown or not pts:
                problems.append(f"{controller}: unknown joints {unknown} or no points")
                return
            prev_t, prev = 0.0, [q[n] for n in msg.joint_names]
            for t, pos in pts:
                got["points"] += 1
                if len(pos) != len(msg.joint_names) or any(x != x for x in pos):
                    problems.append(f"{controller}: bad point {pos}")
                    return
                if t < prev_t:
                    problems.append(f"{controller}: time_from_start goes back at {t}")
                for n, x, x0 in zip(msg.joint_names, pos, prev):
                    if n in limits:
                        lo, hi, v = limits[n]
                        if not (lo - 1e-6 <= x <= hi + 1e-6):
                            problems.append(f"{controller}: {n} = {x:.4f} outside [{lo}, {hi}]")
                        if t - prev_t > 1e-6 and abs(x - x0) / (t - prev_t) > v * 1.05:
                            problems.append(f"{controller}: {n} at {abs(x - x0) / (t - prev_t):.3f} over its {v} limit")
                prev_t, prev = t, pos
            running[controller] = (start, list(msg.joint_names), pts, [q[n] for n in msg.joint_names])
        return cb

    for c in ["arm", "omni_base", "gripper"]:
        name = {"arm": "arm_trajectory_controller", "omni_base": "omni_base_controller", "gripper": "gripper_controller"}[c]
        node.create_subscription(JointTrajectory, f"/{name}/joint_trajectory",
                                 on_trajectory("base" if c == "omni_base" else c), 10)
    js_pub = node.create_publisher(JointState, "/joint_states", 10)
    odom_pub = node.create_publisher(Odometry, "/omni_base_controller/wheel_odom", 10)
    wrench_pub = node.create_publisher(WrenchStamped, "wrist_wrench/raw", qos_profile_sensor_data)

    def step():
        now = time.time()
        for c, (start, names, pts, q0) in list(running.items()):
            t = now - start
            if t < 0:
                continue
            seg_t, seg_q = 0.0, q0
            for pt, pq in pts:
                if t <= pt:
                    a = (t - seg_t) / (pt - seg_t) if pt > seg_t else 1.0
                    for n, x0, x1 in zip(names, seg_q, pq):
                        q[n] = x0 + a * (x1 - x0)
                    break
                seg_t, seg_q = pt, pq
            else:
                for n, x in zip(names, pts[-1][1]):
                    q[n] = x
                del running[c]
        stamp = node.get_clock().now().to_msg()
        js = JointState()
        js.header.stamp = stamp
        js.name = [n for n in q if not n.startswith("odom")]
        js.position = [q[n] for n in js.name]
        js.velocity = [0.0] * len(js.name)
        js.effort = [0.0] * len(js.name)
        js_pub.publish(js)
        import math
        o = Odometry()
        o.header.stamp = stamp
        o.header.frame_id = "odom"
        o.child_frame_id = "base_footprint"
        o.pose.pose.position.x, o.pose.pose.position.y = q["odom_x"], q["odom_y"]
        o.pose.pose.orientation.z, o.pose.pose.orientation.w = math.sin(q["odom_t"] / 2), math.cos(q["odom_t"] / 2)
        odom_pub.publish(o)
        w = WrenchStamped()
        w.header.stamp = stamp
        w.header.frame_id = "wrist_ft_sensor_frame"
        wrench_pub.publish(w)

    node.create_timer(0.01, step)
    while not done.is_set():
        rclpy.spin_once(node, timeout_sec=0.05)
    print(json.dumps({"trajectories": got, "problems": problems[:20]}), flush=True)
    if problems:
        fail(f"{len(problems)} invalid commands: {problems[:5]}")
    if got["arm"] == 0:
        fail("no arm trajectory was sent to the rclpy HSR")
    ok(f"the rclpy HSR followed {got['arm']} arm, {got['base']} base and {got['gripper']} gripper trajectories "
       f"({got['points']} points), all within the URDF limits")


def action(node, may_take_early=False):
    from rclpy.action import ActionClient
    from hsr_handover_msgs.action import ExecuteHandover
    from hsr_handover_msgs.msg import HandoverPlan

    plans = []
    node.create_subscription(HandoverPlan, "/handover/plan", plans.append, 10)
    client = ActionClient(node, ExecuteHandover, "/handover/execute")
    if not client.wait_for_server(timeout_sec=TIMEOUT):
        fail("/handover/execute is not available")
    phases = []

    def feedback(fb):
        p = fb.feedback.phase
        if not phases or phases[-1] != p:
            phases.append(p)

    goal = ExecuteHandover.Goal(fragility=0.3, pull_timeout=10.0)
    fut = client.send_goal_async(goal, feedback_callback=feedback)
    handle = wait_future(node, fut, "send_goal")
    if not handle.accepted:
        fail("the goal was rejected")
    ok("goal accepted")
    end = time.monotonic() + 90
    res = handle.get_result_async()
    while not res.done() and time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    if not res.done():
        fail(f"no result in 90 s; phases {phases}")
    r = res.result().result
    R = ExecuteHandover.Result
    if r.outcome != R.HANDED_OVER:
        fail(f"outcome {r.outcome}: {r.reason}; phases {phases}")
    F = ExecuteHandover.Feedback
    want = [F.APPROACHING, F.PRESENTING, F.RELEASING, F.RETRACTING]
    seen = [p for p in phases if p in want]
    # a receiver may take the object on its last, slow centimetres, before it is presented
    early = may_take_early and seen == [F.APPROACHING, F.RELEASING, F.RETRACTING]
    if seen != want and not early:
        fail(f"feedback phases {phases}, want them in the order {want}")
    ok(f"HANDED_OVER ({r.reason}): approach {r.approach_time:.2f} s, pull -> release {r.release_delay * 1000:.0f} ms, "
       f"total {r.total_time:.2f} s; feedback phases {phases}")
    if not plans or abs(plans[-1].context.fragility - 0.3) > 1e-9:
        fail(f"/handover/plan not echoed with the goal's fragility: {len(plans)} plans")
    ok(f"/handover/plan echoed: {len(plans)} plans, goal ({plans[-1].goal.x:.3f}, {plans[-1].goal.y:.3f}, "
       f"{plans[-1].goal.z:.3f}), tau {plans[-1].tau:.2f} s")
    return plans, r


def hri(node, x, y, reach=0.0):
    from geometry_msgs.msg import TransformStamped
    from hri_msgs.msg import BodyPosture, IdsList
    from hsr_handover_msgs.msg import HandoverPlan, ReceiverContext
    from tf2_msgs.msg import TFMessage

    # (id, position in odom, posture, head height): the receiver, a child of 1.2 m (head
    # frame at eye height, 0.936 of stature), and a bystander 1.6 m farther who sits (the
    # estimator must pick the nearest and keep its posture apart)
    stature = 1.2
    bodies = [("b7fa3", (x, y), BodyPosture.STANDING, 0.936 * stature),
              ("c2e01", (x + 1.6, y - 0.4), BodyPosture.SITTING, 1.15)]
    # with reach > 0 the child holds out their right hand that far toward the robot (at the
    # odom origin, where it starts), the left one hangs by their side
    wrist = (x - reach, y - 0.05, 0.8)
    tracked = node.create_publisher(IdsList, "/humans/bodies/tracked", 10)
    postures = {b: node.create_publisher(BodyPosture, f"/humans/bodies/{b}/posture", 10) for b, *_ in bodies}
    tf = node.create_publisher(TFMessage, "/tf", 100)

    def frame(child, px, py, pz, stamp):
        t = TransformStamped()
        t.header.stamp = stamp
        t.header.frame_id = "odom"
        t.child_frame_id = child
        t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = px, py, pz
        t.transform.rotation.w = 1.0
        return t

    def publish():
        now = node.get_clock().now().to_msg()
        ids = IdsList()
        ids.header.stamp = now
        ids.ids = [b for b, *_ in bodies]
        tracked.publish(ids)
        msg = TFMessage()
        for b, (px, py), posture, head in bodies:
            m = BodyPosture()
            m.header.stamp = now
            m.posture = posture
            postures[b].publish(m)
            msg.transforms.append(frame(f"body_{b}", px, py, 0.9, now))
            msg.transforms.append(frame(f"head_{b}", px, py, head, now))
            if b == bodies[0][0] and reach > 0:
                msg.transforms.append(frame(f"r_wrist_{b}", *wrist, now))
                msg.transforms.append(frame(f"l_wrist_{b}", px, py + 0.15, 0.55, now))
        tf.publish(msg)

    node.create_timer(1.0 / 15.0, publish)
    contexts = []
    node.create_subscription(ReceiverContext, "/handover/receiver_context", contexts.append, 10)
    standing = lambda: [c for c in contexts if c.posture == ReceiverContext.POSTURE_STANDING]
    if not spin_until(node, lambda: standing()):
        fail(f"no standing receiver on /handover/receiver_context in {TIMEOUT} s: "
             f"{len(contexts)} contexts, postures {sorted(set(c.posture for c in contexts))}")
    c = standing()[-1]
    p = c.receiver_position
    if abs(p.x - x) > 0.05 or abs(p.y - y) > 0.05:
        fail(f"receiver context at ({p.x:.3f}, {p.y:.3f}), the body is at ({x}, {y})")
    ok(f"receiver context from REP 155: standing at ({p.x:.3f}, {p.y:.3f}) in {c.header.frame_id}")
    plans, result = action(node, may_take_early=True)
    if reach > 0:
        # met at the hand: the presented point (odom) is the wrist, within the executor's
        # goal tolerance of where the robot held the object
        p = result.handover_point
        gap = ((p.x - wrist[0]) ** 2 + (p.y - wrist[1]) ** 2 + (p.z - wrist[2]) ** 2) ** 0.5
        if gap > 0.05:
            fail(f"presented at ({p.x:.3f}, {p.y:.3f}, {p.z:.3f}) odom, {gap:.3f} m from the hand held out at {wrist}")
        ok(f"met at the hand held out: presented at ({p.x:.3f}, {p.y:.3f}, {p.z:.3f}) odom, {gap * 100:.1f} cm "
           f"from the wrist frame, approach {result.approach_time:.2f} s")
        return
    # the child's context carries their stature, and the plan is at their height: the
    # anthropometric target 0.588 of stature (src/perception/anthropometry.rs), not the
    # adult's 1.0 m
    labels = list(plans[-1].context.context_labels)
    if "stature" not in labels:
        fail(f"the plan's context has no stature entry: {labels}")
    s = plans[-1].context.context[labels.index("stature")]
    if not abs(s - stature) <= 0.05:
        fail(f"the plan's context says stature {s:.3f} m, the body is {stature} m")
    z = plans[-1].goal.z
    if not abs(z - 0.588 * stature) <= 0.03:
        fail(f"the plan presents at {z:.3f} m for a {stature} m child (target {0.588 * stature:.3f} m)")
    ok(f"the plan is at the child's height: stature {s:.3f} m in the context, goal z {z:.3f} m")


def set_param(node, target, name, value, expect):
    client = AsyncParameterClient(node, target)
    if not client.wait_for_services(timeout_sec=TIMEOUT):
        fail(f"the parameter services of {target} are not available")
    r = wait_future(node, client.set_parameters([Parameter(name, value=value)]), "set").results[0]
    if r.successful != (expect == "ok"):
        fail(f"set {target} {name} {value!r}: successful={r.successful} reason={r.reason!r}, expected {expect}")
    ok(f"set {target} {name} {value!r}: {'taken' if r.successful else 'refused: ' + r.reason}")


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
        elif what == "action":
            action(node)
        elif what == "set":
            set_param(node, *sys.argv[2:6])
        elif what == "hri":
            hri(node, *map(float, sys.argv[2:5]))
        elif what == "hsr":
            hsr(node, sys.argv[2])
        else:
            fail(f"unknown check {what!r}")
    finally:
        node.destroy_node()
        rclpy.shutdown()


if __name__ == "__main__":
    main()
