# Progress of one Ipopt iteration of a running solve, published live on
# ~/iterations (best effort). Field meanings follow Ipopt's iteration output.

# stamp: wall-clock time the iteration was reported; frame_id unused.
std_msgs/Header header

# Identifier of the solve this iteration belongs to (matches SolveSummary).
string solve_id

# Name of the robot being planned for (e.g. acrobot, arm).
string robot

# Ipopt iteration counter (0 is the initial point).
uint32 iteration

# Current value of the objective function (scaled as the NLP defines it).
float64 objective

# Primal infeasibility: max constraint violation (inf_pr in Ipopt's log).
float64 inf_pr

# Dual infeasibility (inf_du in Ipopt's log).
float64 inf_du

# Barrier parameter mu.
float64 mu

# Infinity norm of the primal step (||d|| in Ipopt's log).
float64 d_norm

# Hessian regularisation added to the KKT system (lg(rg) in Ipopt's log,
# here as the plain value, not its log10); 0 when none.
float64 regularization_size

# Step size for the dual variables (alpha_du).
float64 alpha_du

# Step size for the primal variables (alpha_pr).
float64 alpha_pr

# Number of backtracking line-search trials in this iteration (ls).
uint32 ls_trials

# Wall-clock time since the solve started, in seconds.
float64 elapsed

# True inside Ipopt's feasibility restoration phase (alg_mod 1); the iteration
# that leaves it is reported twice, once with true and once with false.
bool restoration
