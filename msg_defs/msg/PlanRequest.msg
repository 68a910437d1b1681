# One planning request as the planner received it (logged per solve, and
# replayable with `mctraj replay --resolve`). Mirrors the PlanTrajectory
# request plus the options a topic goal or the CLI may set.

# stamp: when the request was received; frame_id unused.
std_msgs/Header header

# Identifier of the solve this request started.
string solve_id

# Where it came from: "topic", "service", "action" or "cli".
string source

# Robot name, goal (frame_id = planning frame or empty; orientation x,y,z,w,
# used only if constrain_orientation), start state (empty = configured start),
# duration (s, 0 = default), knots (0 = default), timeout (s, 0 = default):
# as in PlanTrajectory.srv.
string robot
geometry_msgs/PoseStamped goal
bool constrain_orientation
sensor_msgs/JointState start
float64 duration
uint32 knots
float64 timeout

# "rest", "free" or "" (the robot's setting), and the velocity-limit factor
# in (0, 1] (0 = 1): as in PlanTrajectory.srv.
string terminal
float64 max_velocity_scaling

# "exact" or "lbfgs".
string hessian

# Initial guess method: "auto" (the robot's setting; a worker may warm-start from a close
# previous solve), "paper", "gravity_compensation", "interpolation" or "rest_to_rest".
string initial_guess

# Gravity magnitude override along -z in m/s^2; used only if override_gravity.
bool override_gravity
float64 gravity

# Ipopt option overrides, as parallel name/value lists (values as text).
string[] option_names
string[] option_values
