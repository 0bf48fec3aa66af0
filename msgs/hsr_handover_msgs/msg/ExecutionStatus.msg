# State of the hand-over executor, published while it runs.

uint8 IDLE=0
uint8 PLANNING=1
uint8 MOVING=2
uint8 HOLDING=3
uint8 DONE=4
uint8 FAILED=5

# stamp: when this status was computed; frame_id: the frame of target and hand.
std_msgs/Header header

# One of the constants above.
uint8 state

# Human-readable detail: why the executor failed or holds, which limit was hit (empty if none).
string reason

# header.stamp of the HandoverPlan this status refers to (zero if none).
builtin_interfaces/Time plan_stamp

# Hand-over position being approached (m, in header.frame_id).
geometry_msgs/Point target

# Measured hand position (m, in header.frame_id).
geometry_msgs/Point hand

# Distance between hand and the current DMP reference (m).
float64 position_error

# Progress of the motion, [0, 1] (DMP phase: 0 = start, 1 = at the goal).
float64 progress
