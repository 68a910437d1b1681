# State of the planner for one robot, published on the status topic.

uint8 STATE_IDLE=0     # no solve running
uint8 STATE_SOLVING=1  # a solve is running (see current_solve_id)

# stamp: wall-clock time of this status; frame_id unused.
std_msgs/Header header

# One of the STATE_* constants above.
uint8 state

# Name of the robot this status is about.
string robot

# Identifier of the running solve; empty when idle.
string current_solve_id

# Number of requests waiting behind the running solve.
uint32 queue_length

# Message of the most recent error; empty if none.
string last_error

# Summary of the most recently finished solve (all defaults before the first).
mctraj_msgs/SolveSummary last_summary
