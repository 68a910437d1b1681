# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The ``visualization_msgs/MarkerArray`` of a plan, for RViz and Foxglove.

Drawn from the URDF link frames of every knot
(:func:`mctraj_planner.core.kinematics.link_frame_poses`)
and the end-effector path; the node publishes it on ``~/<robot>/markers`` and
the log writer records it beside the plan.
"""

from geometry_msgs.msg import Point
from mctraj_planner.core.kinematics import link_frame_poses
from mctraj_planner.ros.convert import stamp_from_seconds
import numpy as np
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker
from visualization_msgs.msg import MarkerArray

# Knots drawn as link skeletons in the marker array (the path uses all knots).
DEFAULT_MARKER_KNOTS = 11


def _skeleton_segments(model):
    """(start, end) point indices into [link origins (nb), ee point] per drawn segment."""
    segments = []
    for b in range(model.nb):
        children = [int(model.joint_child[j]) for j in range(model.nj)
                    if model.joint_parent[j] == b]
        segments.extend((b, c) for c in children)
        if b == model.ee_body:
            segments.append((b, model.nb))
        elif not children:
            segments.append((b, model.nb + 1 + b))
    return segments


def _points(array):
    return [Point(x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in array]


def result_to_markers(result, model, frame_id, stamp=None, max_knots=DEFAULT_MARKER_KNOTS):
    """
    Return a ``visualization_msgs/MarkerArray`` of a plan for RViz or Foxglove.

    A ``DELETEALL`` first (so an older plan disappears), then per drawn knot
    (at most ``max_knots``, evenly spaced, first and last included) one
    ``LINE_LIST`` (namespace ``<robot>/links``, id = knot index) from each
    link-frame origin to its children's and to the end effector, fading from
    blue to orange, and a ``SPHERE_LIST`` of the joints; last the end-effector
    path of all knots as a ``LINE_STRIP`` (``<robot>/ee_path``).

    Parameters
    ----------
    result : PlanResult
        A finished plan.
    model : MechanismModel
        The robot planned for.
    frame_id : str
        The planning frame.
    stamp : builtin_interfaces.msg.Time, optional
        Header stamp of every marker; now if None.
    max_knots : int
        Most knots drawn as skeletons.

    Returns
    -------
    visualization_msgs.msg.MarkerArray

    """
    stamp = stamp_from_seconds() if stamp is None else stamp
    array = MarkerArray()
    array.markers.append(_marker(stamp, frame_id, '', 0, Marker.DELETEALL))
    n_knots = len(result.times)
    if not n_knots:
        return array
    poses = np.asarray(result.link_poses, dtype=float)
    origins = (poses if model is None else link_frame_poses(model, poses))[..., :3]
    ee = np.asarray(result.ee_positions, dtype=float)
    tips = origins + 2.0 * (poses[..., :3] - origins)
    anchors = np.concatenate([origins, ee[:, None, :], tips], axis=1)
    segments = np.array(_skeleton_segments(model), dtype=int).reshape(-1)
    knots = np.unique(np.linspace(0, n_knots - 1, max(2, min(max_knots, n_knots)))
                      .round().astype(int))
    for i, k in enumerate(knots):
        s = i / max(1, len(knots) - 1)
        color = ColorRGBA(r=0.1 + 0.9 * s, g=0.4 + 0.1 * s, b=1.0 - 0.9 * s, a=0.35 + 0.65 * s)
        links = _marker(stamp, frame_id, f'{result.robot}/links', k, Marker.LINE_LIST, 0.02,
                        color, anchors[k][segments])
        joints = _marker(stamp, frame_id, f'{result.robot}/joints', k, Marker.SPHERE_LIST,
                         0.04, color, origins[k])
        array.markers.extend([links, joints])
    array.markers.append(_marker(stamp, frame_id, f'{result.robot}/ee_path', 0,
                                 Marker.LINE_STRIP, 0.01,
                                 ColorRGBA(r=0.1, g=0.9, b=0.2, a=1.0), ee))
    return array


def _marker(stamp, frame_id, ns, marker_id, kind, scale=0.0, color=None, points=()):
    """Return one marker; ``kind`` a Marker type (ADD) or ``Marker.DELETEALL``."""
    marker = Marker()
    marker.header.stamp = stamp
    marker.header.frame_id = frame_id
    if kind == Marker.DELETEALL:
        marker.action = Marker.DELETEALL
        return marker
    marker.ns = ns
    marker.id = int(marker_id)
    marker.type = kind
    marker.action = Marker.ADD
    marker.pose.orientation.w = 1.0
    marker.scale.x = scale
    if kind == Marker.SPHERE_LIST:
        marker.scale.y = marker.scale.z = scale
    marker.color = color
    marker.points = _points(points)
    return marker
