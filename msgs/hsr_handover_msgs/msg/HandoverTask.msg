# The hand-over the executor is working on, for the policy (latched: transient-local).
# Without an active task the policy plans nothing, so the arm does not move toward people.

std_msgs/Header header

# A hand-over goal is active.
bool active

# Identifies the goal (its UUID in hex); plans carry it back in HandoverPlan.task_id.
string task_id

# The object's fragility [0, 1] and whether a counter stands in the way (from the goal).
float64 fragility
bool counter_present
