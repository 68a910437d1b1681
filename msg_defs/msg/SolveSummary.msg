# Outcome and statistics of one finished solve.

# Error codes, shared by PlanTrajectory.srv and SolveSummary.msg.
uint8 ERROR_OK=0               # planned successfully
uint8 ERROR_INVALID_REQUEST=1  # malformed request: bad frame, non-finite values, ...
uint8 ERROR_UNKNOWN_ROBOT=2    # robot is not one the planner is configured for
uint8 ERROR_UNREACHABLE=3      # goal outside the robot's workspace
uint8 ERROR_SOLVER_FAILED=4    # Ipopt ended without an acceptable solution
uint8 ERROR_TIMEOUT=5          # the solve exceeded its time limit
uint8 ERROR_BUSY=6             # the planner could not take the request now
uint8 ERROR_CANCELLED=7        # superseded by a newer goal or cancelled
uint8 ERROR_INTERNAL=8         # unexpected internal error (see message)

# stamp: wall-clock time the solve finished; frame_id unused.
std_msgs/Header header

# Identifier of the solve (matches SolverIteration.solve_id).
string solve_id

# Name of the robot planned for.
string robot

# Ipopt's return status (ApplicationReturnStatus, e.g. 0 = Solve_Succeeded,
# 1 = Solved_To_Acceptable_Level, -1 = Maximum_Iterations_Exceeded) and its text.
int32 solver_status
string solver_status_text

# One of the ERROR_* constants above.
uint8 error_code

# True if a usable trajectory was produced (error_code == ERROR_OK).
bool success

# Human-readable outcome; explains the error when success is false.
string message

# Number of Ipopt iterations taken.
uint32 iterations

# Total wall-clock time of the solve, in seconds.
float64 wall_time

# Seconds spent in the NLP callbacks (function and derivative evaluation).
float64 time_callbacks

# Seconds spent inside Ipopt itself (linear algebra, MUMPS, line search).
float64 time_ipopt

# Final value of the objective function.
float64 cost

# Largest absolute constraint violation at the returned point.
float64 max_violation

# Distance between the end effector's final position and the goal, in metres.
float64 ee_error

# How the goal was reached: "rest" or "free".
string terminal

# Fidelity figure: RMS gap between the planned joint torques and those that
# continuous rigid-body dynamics (pinocchio's RNEA on the planned joint
# trajectory) need, over the interior knots, relative to the RMS planned
# torque; falls as h^2 with more knots. NaN when no plan was produced.
float64 fidelity

# Problem size: number of decision variables, of constraints, and of
# structural nonzeros in the constraint Jacobian and in the lower triangle
# of the Lagrangian Hessian.
uint32 n_variables
uint32 n_constraints
uint32 nnz_jacobian
uint32 nnz_hessian

# Ipopt options used for this solve, as parallel lists of equal length:
# option_values[i] is the value (as text) of option option_names[i].
string[] option_names
string[] option_values
