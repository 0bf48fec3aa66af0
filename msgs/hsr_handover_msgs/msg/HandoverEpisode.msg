# One hand-over as the robot did it: the context of the plan it executed, the motion, and
# what it measured. dmp_executor publishes one on /handover/episodes (reliable, transient
# local) when a goal ends, and once more for the same goal_id when an operator's rating of it
# comes later (rated true). `handover improve` learns a better policy from them.

# stamp: when the goal ended (or the rating came); frame_id: the frame of handover_point.
std_msgs/Header header

# The ExecuteHandover goal (its UUID in hex).
string goal_id

# The version of the policy whose plan was executed (empty: no plan was executed).
string policy_version

# The context that plan was made for (posture, receiver position, fragility, counter, the
# policy's context vector and its labels).
hsr_handover_msgs/ReceiverContext context

# The DMP meta-parameters executed, as the plan carried them: the policy's output names,
# omega, and the exploration draw in it (empty: the policy's mean).
string[] omega_labels
float64[] omega
float64[] exploration

# Where the object was presented (m, in header.frame_id; NaN if it never was).
geometry_msgs/Point handover_point

# How the goal ended: ExecuteHandover's result outcome (HANDED_OVER 0, NO_RECEIVER 1,
# RECEIVER_LOST 2, NOT_TAKEN 3, REFUSED 4, ABORTED 5, CANCELED 6) and why.
uint8 outcome
string reason

# Seconds (NaN where it did not happen): the first plan to presenting; presenting to the
# receiver's pull (their reach); the pull to the gripper command; the retreat; the goal.
float64 approach_time
float64 reach_time
float64 release_delay
float64 retract_time
float64 total_time

# The receiver's pull: its direction (unit, in header.frame_id; zero if none) and the
# largest force change the release detector saw (N).
geometry_msgs/Vector3 pull_direction
float64 peak_pull_force

# The operator's rating (`handover rate`), RATING_WORST to RATING_BEST; rated false: none.
uint8 RATING_WORST=1
uint8 RATING_BEST=5
bool rated
uint8 rating
