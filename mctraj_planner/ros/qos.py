# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The QoS of every topic the planner offers or reads, defined once.

:data:`QOS` is plain data (policy names as rosbag2's ``offered_qos_profiles``
YAML spells them), so the log writer records it without importing rclpy;
:func:`profile` builds the ``rclpy.qos.QoSProfile`` that the node, the replay
publisher and the clients use. Choices: results (``joint_trajectory``,
``link_poses``, ``markers``, and the logged ``summary``) are reliable and
transient local with depth 1, so a late subscriber still gets the last plan;
solver progress (``iterations``) is best effort, so it never slows the solver;
``joint_states`` is the sensor-data profile of ROS 2 (best effort, depth 5);
``robot_description`` is what robot_state_publisher offers (reliable,
transient local, depth 1).
"""

# Kind -> policies. Every kind is keep-last; lease, deadline and lifespan are the defaults.
QOS = {
    'result': {'history': 'keep_last', 'depth': 1, 'reliability': 'reliable',
               'durability': 'transient_local'},
    'iterations': {'history': 'keep_last', 'depth': 50, 'reliability': 'best_effort',
                   'durability': 'volatile'},
    'status': {'history': 'keep_last', 'depth': 10, 'reliability': 'reliable',
               'durability': 'volatile'},
    'goal': {'history': 'keep_last', 'depth': 10, 'reliability': 'reliable',
             'durability': 'volatile'},
    'request': {'history': 'keep_last', 'depth': 10, 'reliability': 'reliable',
                'durability': 'volatile'},
    'joint_states': {'history': 'keep_last', 'depth': 5, 'reliability': 'best_effort',
                     'durability': 'volatile'},
    'robot_description': {'history': 'keep_last', 'depth': 1, 'reliability': 'reliable',
                          'durability': 'transient_local'},
    'diagnostics': {'history': 'keep_last', 'depth': 10, 'reliability': 'reliable',
                    'durability': 'volatile'},
}

# Topic kind of each record the node publishes and the log writes (its last name part).
TOPIC_KINDS = {
    'joint_trajectory': 'result',
    'link_poses': 'result',
    'markers': 'result',
    'summary': 'result',
    'iterations': 'iterations',
    'status': 'status',
    'request': 'request',
    'robot_description': 'robot_description',
}


def policies(kind):
    """
    Return the policies of a topic kind or record name (a copy of :data:`QOS`'s entry).

    Parameters
    ----------
    kind : str
        A key of :data:`QOS`, or a record name of :data:`TOPIC_KINDS`
        (``'joint_trajectory'`` gives the ``'result'`` policies).

    Returns
    -------
    dict
        ``history``, ``depth``, ``reliability``, ``durability``.

    Raises
    ------
    KeyError
        For a name that is neither.

    """
    return dict(QOS[TOPIC_KINDS.get(kind, kind)])


def profile(kind):
    """
    Return the ``rclpy.qos.QoSProfile`` of a topic kind (rclpy is imported here only).

    Parameters
    ----------
    kind : str
        As for :func:`policies`.

    Returns
    -------
    rclpy.qos.QoSProfile

    """
    from rclpy.qos import DurabilityPolicy
    from rclpy.qos import HistoryPolicy
    from rclpy.qos import QoSProfile
    from rclpy.qos import ReliabilityPolicy

    entry = policies(kind)
    return QoSProfile(
        history=HistoryPolicy[entry['history'].upper()], depth=int(entry['depth']),
        reliability=ReliabilityPolicy[entry['reliability'].upper()],
        durability=DurabilityPolicy[entry['durability'].upper()])
