# The pose of every link of one robot at every knot of a planned trajectory.
#
# Poses are stored knot-major (row-major over knots x links):
#   poses[k * len(link_names) + i] is the pose of link_names[i] at knot k,
# so len(poses) == len(time_from_start) * len(link_names).
# Each pose is the link frame's placement in header.frame_id (the planning
# frame, i.e. the URDF's root link, `world` for the shipped robots):
# position in metres; orientation a unit quaternion in ROS order x, y, z, w
# (the planner's core uses scalar-first w, x, y, z; the node converts).

# stamp: when the plan was produced (time zero of time_from_start);
# frame_id: the planning frame the poses are expressed in.
std_msgs/Header header

# Names of the links, as in the robot's URDF; index i in the layout above.
string[] link_names

# Time of each knot k relative to header.stamp; one entry per knot,
# non-decreasing, the first is zero.
builtin_interfaces/Duration[] time_from_start

# Link poses, knot-major: poses[k * len(link_names) + i] (see above).
geometry_msgs/Pose[] poses
