# State of the planner for one robot, published on the status topic.

uint8 STATE_IDLE=0     # no solve running
uint8 STATE_SOLVING=1  # a solve is running (see current_solve_id)
uint8 STATE_WAITING=2  # the robot's model is not there yet (see state_text)

# stamp: wall-clock time of this status; frame_id unused.
std_msgs/Header header

# One of the STATE_* constants above.
uint8 state

# The state in words, e.g. "waiting for robot_description on /robot_description".
string state_text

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

# The latest goal received on ~/<robot>/goal: the solve id the planner gave it
# and the goal's own header.stamp, as sent. A client that sends a goal with a
# stamp of its own finds its solve id here (and then its outcome in
# last_summary or last_error) without sharing a clock with the planner.
string last_goal_solve_id
builtin_interfaces/Time last_goal_stamp
