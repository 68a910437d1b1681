# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
#
# Parameters of the mctraj_planner node (ros2 run mctraj_planner planner_node --ros-args
# --params-file <this file>). The values are the node's own defaults; `ros2 param describe
# /mctraj_planner <name>` prints each one's description and constraints. read-only: set at
# start-up only (they fix the robots and the NLP size). An invalid value stops the node at
# start-up with a message naming the parameter. Keyed `/**` (every node name, every
# namespace), so the file still applies to a node started in a namespace (launch/planner.launch.py
# namespace:=...).
/**:
  ros__parameters:
    # Robots to plan for (read-only). Each gets ~/<robot>/goal and the outputs. Per robot R
    # (write these keys dotted, e.g. `robots.arm.settings: /path/arm.yaml`, since `robots`
    # itself is a list):
    #   robots.R.urdf               URDF file; empty: the shipped one (acrobot, arm)
    #   robots.R.robot_description  URDF XML instead of a file (not both)
    #   robots.R.robot_description_topic  std_msgs/String topic with the URDF XML (transient
    #                               local, e.g. /robot_description); the robot is built when
    #                               it arrives. Default: none
    #   robots.R.settings           planning-settings YAML (schema: config/robots/*.yaml);
    #                               empty: the shipped settings, or defaults for another URDF
    robots: [acrobot, arm]
    # Horizon (s) and knots of requests that give none; 0: each robot's setting (read-only).
    default_duration: 0.0
    default_knots: 0
    solver:
      # exact (analytic Hessian) or lbfgs (Ipopt's limited-memory quasi-Newton) (read-only).
      hessian: exact
      # Ipopt options over the robot's option set, NAME=VALUE (read-only), e.g.
      # [max_iter=500, tol=1.0e-7, mu_strategy=adaptive]. Checked against Ipopt's own option
      # list at start-up and typed by it (tol=1 is the real 1.0; max_iter=2.5 is refused).
      # Default: none. (A params file cannot hold an empty list, `[]` has no type: leave the
      # parameter out, or write [''], whose empty item is ignored.)
      options: ['']
    # Wall-time limit (s) of a solve whose request gives none.
    timeout: 30.0
    # Seconds past its timeout before a stuck solver process is killed and restarted.
    watchdog_margin: 5.0
    # Service requests per robot that may wait behind the running solve (more: ERROR_BUSY).
    queue_depth: 2
    # Topic goals per second and robot that start a solve (0: no limit); goals in between are
    # coalesced, the latest wins.
    max_goal_rate: 5.0
    # Impose the orientation of topic goals too (service requests choose per call).
    constrain_goal_orientation: false
    # Latest JointState here is the start of requests that give none, if it names every joint
    # of the robot (read-only).
    joint_states_topic: joint_states
    # Rate (Hz) of ~/status, besides every change (read-only).
    status_rate: 2.0
    markers:
      # Knots drawn as link skeletons in ~/<robot>/markers.
      max_knots: 11
    joint_trajectory:
      # Planned torques in the effort field of ~/<robot>/joint_trajectory (only for
      # controllers that command effort; ~/plan answers and logs always carry them).
      effort: false
      # header.stamp of ~/<robot>/joint_trajectory: zero (start now) or plan_time.
      stamp: zero
    diagnostics:
      # Seconds a solver-process restart keeps a robot at WARN on /diagnostics.
      restart_warn_period: 60.0
    # MCAP solve logs (read-only). Empty directory: $ROS_HOME/mctraj_logs, else
    # ~/.ros/mctraj_logs. A new file starts at max_bytes bytes or max_solves solves (0: no
    # limit).
    log:
      enabled: true
      max_bytes: 67108864
      max_solves: 500
    log_directory: ''
