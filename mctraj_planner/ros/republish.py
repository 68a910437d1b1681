# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Republish logged solves onto ROS at the logged pace (``mctraj replay --publish``).

Every logged message, its CDR bytes as logged, goes out on its logged topic
(the node's own names) and type, with the QoS the node offers
(:mod:`mctraj_planner.ros.qos`). Messages keep their logged spacing divided
by the rate (each goes out at least that long after the previous one), except
that a pause between two solves longer than :data:`MAX_SOLVE_GAP` seconds
(e.g. hours between solves of a node run) is shortened to it. Header stamps
are the logged ones.
"""

import time

from mctraj_planner.log.reader import message_class
from mctraj_planner.log.schema import TOPIC_QOS
from mctraj_planner.ros import qos

# Longest pause between two solves kept by --publish, s (after the rate).
MAX_SOLVE_GAP = 1.0
# Default longest wait for every topic to have a subscriber before the first message, s.
DISCOVERY_WAIT = 2.0
# How long to wait for reliable deliveries to be acknowledged at the end, s.
ACK_WAIT = 2.0


def schedule(solves, rate):
    """
    Return (seconds after start, LoggedMessage) of every message, for ``--publish``.

    Logged spacing divided by ``rate``; pauses between solves capped at
    :data:`MAX_SOLVE_GAP` s.

    Parameters
    ----------
    solves : list of LoggedSolve
        In replay order.
    rate : float
        Playback rate, > 0.

    Returns
    -------
    list of tuple

    """
    out = []
    clock = 0.0
    previous = None
    for solve in solves:
        for message in solve.messages:
            if previous is not None:
                step = max(0.0, (message.log_time - previous) * 1e-9 / rate)
                if message is solve.messages[0]:
                    step = min(step, MAX_SOLVE_GAP)
                clock += step
            previous = message.log_time
            out.append((clock, message))
    return out


def _publishers(node, plan):
    """Return a publisher (its logged type, the QoS of its kind) and the kind of each topic."""
    publishers, kinds = {}, {}
    for _, message in plan:
        if message.topic not in publishers:
            kinds[message.topic] = message.kind
            publishers[message.topic] = node.create_publisher(
                message_class(message.type_name), message.topic, qos.profile(message.kind))
    return publishers, kinds


def publish(solves, rate, ros_args=(), discovery_wait=DISCOVERY_WAIT):
    """
    Publish the logged messages onto ROS with their timing; returns a summary dict.

    Parameters
    ----------
    solves : list of LoggedSolve
        In replay order.
    rate : float
        Playback rate, > 0 (2 plays twice as fast).
    ros_args : sequence of str
        ROS arguments, from ``--ros-args`` on (anything before it is ignored).
    discovery_wait : float
        Longest wait, s, for every topic to have a subscriber before the first
        message (it ends as soon as all have one).

    Returns
    -------
    dict
        ``messages`` published, ``topics``, ``duration`` in seconds, and
        ``interrupted`` (Ctrl-C or shutdown stopped it early).

    Raises
    ------
    MctrajError
        If a logged type is not installed, or ``INVALID_REQUEST`` (field
        ``ros_args``) for bad ROS arguments.

    """
    import rclpy
    from rclpy.duration import Duration
    from rclpy.executors import ExternalShutdownException

    from mctraj_planner.ros.client import init_context

    ros_args = list(ros_args or ())
    ros_args = ros_args[ros_args.index('--ros-args'):] if '--ros-args' in ros_args else []
    context = init_context(ros_args)
    node = None
    published = 0
    interrupted = False
    started = time.monotonic()
    try:
        node = rclpy.create_node('mctraj_replay', context=context)
        plan = schedule(solves, rate)
        publishers, kinds = _publishers(node, plan)
        deadline = time.monotonic() + max(0.0, float(discovery_wait))
        while (time.monotonic() < deadline
               and not all(pub.get_subscription_count() for pub in publishers.values())):
            time.sleep(0.05)
        started = sent = time.monotonic()
        previous = 0.0
        for offset, message in plan:
            # Each message waits its step after the previous one went out, rather than a
            # timetable: a late message (a loaded machine) delays the rest, never bursts them.
            delay = sent + (offset - previous) - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            publishers[message.topic].publish(message.data)
            sent, previous = time.monotonic(), offset
            published += 1
        for topic, pub in publishers.items():
            if TOPIC_QOS.get(kinds[topic], {}).get('reliability') == 'reliable':
                pub.wait_for_all_acked(Duration(seconds=ACK_WAIT))
    except (KeyboardInterrupt, ExternalShutdownException):
        interrupted = True
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=context)
    topics = sorted({message.topic for solve in solves for message in solve.messages})
    return {'messages': published, 'topics': topics,
            'duration': round(time.monotonic() - started, 3), 'interrupted': interrupted}
