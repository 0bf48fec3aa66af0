# A planned passing motion: the DMP meta-parameters chosen by the contextual policy for one
# context. Published by the planner, executed by the executor.

# stamp: when the plan was made; frame_id: the frame of start and goal (e.g. base_footprint).
std_msgs/Header header

# The context the plan was made for.
hsr_handover_msgs/ReceiverContext context

# DMP start y0 the plan was made for (m, in header.frame_id). The executor starts from the
# measured hand pose instead.
geometry_msgs/Point start

# Hand-over position g: the DMP goal (m, in header.frame_id).
geometry_msgs/Point goal

# Hand orientation at the hand-over position (in header.frame_id).
geometry_msgs/Quaternion goal_orientation

# DMP time constant tau = nominal duration of the motion (s).
float64 tau

# Number of DMP dimensions (rows of weights), e.g. 3 for x, y, z.
uint32 num_dims

# Number of basis functions per dimension (columns of weights).
uint32 num_basis

# Shape weights, row-major num_dims x num_basis (dimension-major).
float64[] weights

# Transformation-system gain alpha_z (dimensionless, tau-scaled; typically 25).
float64 alpha_z

# Transformation-system gain beta_z (typically alpha_z / 4).
float64 beta_z

# Canonical-system decay rate alpha_x (dimensionless: the phase decays as exp(-alpha_x t / tau)).
float64 alpha_x

# Overlap of neighbouring basis functions (activation of a basis at its neighbour's centre,
# in (0, 1)); with num_basis and alpha_x it fixes the basis widths the weights were learned with.
float64 basis_overlap

# Goal-filter gain alpha_g (tau dg/dt = alpha_g (g_new - g)); 0 = goal changes act at once.
float64 alpha_g

# The HandoverTask.task_id this plan was made for (empty: made without a task, in the
# policy's automatic mode).
string task_id

# The policy that made the plan: its version (a content hash of its parameters; `handover
# improve` writes a new one and names its parent).
string policy_version

# The DMP meta-parameters omega the plan carries, named as the policy's outputs (goal_x,
# goal_y, goal_z, tau, dw_z_0-9, ...): the policy's mean plus the exploration draw.
string[] omega_labels
float64[] omega

# The exploration draw added to the policy's mean (omega's order); empty: the mean itself.
float64[] exploration
