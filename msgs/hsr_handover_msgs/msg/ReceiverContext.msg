# The perceived hand-over context: who receives the object, where, and how delicate the
# hand-over is. Published by the context estimator, consumed by the planner (C-REPS policy).

# Receiver posture, from the person's bounding box (kappa = height / width).
uint8 POSTURE_UNKNOWN=0
uint8 POSTURE_STANDING=1
uint8 POSTURE_SITTING=2
uint8 POSTURE_LYING=3

# stamp: the stamp of the detection this context was derived from.
# frame_id: the frame of receiver_position (e.g. base_footprint).
std_msgs/Header header

# One of the POSTURE_* constants.
uint8 posture

# Confidence of the posture classification, [0, 1].
float32 confidence

# Position of the receiver (e.g. the chest or the detection's centre) in header.frame_id (m).
geometry_msgs/Point receiver_position

# Fragility of the object / situation, [0, 1]: 0 = robust object, 1 = full cup or frail
# receiver (the motion becomes slower and gentler).
float64 fragility

# Whether a counter / table stands between robot and receiver (the motion is lifted over it).
bool counter_present

# The policy's context vector c, as fed to the upper-level policy pi(omega | c): standing,
# sitting, lying, receiver_x, receiver_y, fragility, counter, then the receiver's body,
# stature and head_height (m above the floor; NaN = not perceived); then the receiver's
# foremost wrist, hand_x, hand_y, hand_z (m, in header.frame_id) and reaching_out (1 if held
# out toward the robot, 0 if not; all NaN without a wrist). Read entries by their label: a
# context without the body or hand entries is a receiver of unknown size, hands unseen.
float64[] context

# Names of the entries of context (same length as context).
string[] context_labels
