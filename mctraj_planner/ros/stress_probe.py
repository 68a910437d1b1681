# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The storm's probes of a stress run, from a process of their own.

A service request the node refuses at once and a parameter get go out back to
back, a pair every :data:`PROBE_PERIOD`, each timed from the call to its
answer, until the run says stop. They
run in a process spawned for them (:class:`Prober`), with their own rclpy
context and a single-threaded executor that has nothing else to do: the
latencies are then the node's (and DDS's), not those of the run's own client
process, which takes in the node's whole status, iteration and trajectory
stream during a storm (measured at load 12, a probe from that process took
up to 234 ms of which the node had the request for at most 127 ms).
"""

import multiprocessing
import os
import threading
import time
from typing import List, Optional, Sequence, Tuple

# Seconds from the start of one pair of probes to the next: a client that asks now and
# then, not a second storm (back to back, the probes took a core of their own).
PROBE_PERIOD = 0.05
# Caps of the probe process's waits, s (generous: the machine may be loaded).
READY_WAIT = 90.0
DONE_WAIT = 60.0


def timed_call(client, request, wait: float) -> Optional[float]:
    """
    Call a service and return its latency, s; None if no answer came within ``wait`` s.

    The executor spins in another thread; the call waits for its done callback.
    An unanswered call is withdrawn (``remove_pending_request``).
    """
    answered = threading.Event()
    sent = time.monotonic()
    future = client.call_async(request)
    future.add_done_callback(lambda _future: answered.set())
    if not answered.wait(wait):
        client.remove_pending_request(future)
        return None
    return time.monotonic() - sent


def serve(conn, stop, fqn: str, domain_id: int, robot: str, frame: str,
          position: Sequence[float], knots: int, wait: float) -> None:
    """
    Run the probes (the spawned process's whole life).

    Sends ``('ready',)`` once both services answer (or ``('failed', text)``),
    then probes until ``stop`` is set and sends ``('done', service,
    parameter, unanswered)``: the two lists of latencies, s, and the count of
    calls that got no answer within ``wait``.

    Parameters
    ----------
    conn : multiprocessing.connection.Connection
        The probe's end of the pipe.
    stop : multiprocessing.Event
        Set by the run when the storm is over.
    fqn : str
        The node's fully qualified name.
    domain_id : int
        ROS domain of the node.
    robot, frame : str
        Robot of the refused request and the frame it names (one the node has not).
    position : sequence of float, shape (3,)
        Its goal.
    knots : int
        Its knots.
    wait : float
        Seconds after which a call counts as unanswered.

    """
    from mctraj_msgs.srv import PlanTrajectory
    from rcl_interfaces.srv import GetParameters
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor

    from mctraj_planner.ros import client as ros_client

    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    context = Context()
    rclpy.init(args=[], context=context, domain_id=int(domain_id))
    node = rclpy.create_node(f'mctraj_stress_probe_{os.getpid()}', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    # The executor spins in its own thread; a call waits for its answer's done callback.
    spinner = threading.Thread(target=executor.spin, name='probe-executor', daemon=True)
    spinner.start()
    service, parameter, unanswered = [], [], 0
    try:
        plan = node.create_client(PlanTrajectory, f'{fqn}/plan')
        get = node.create_client(GetParameters, f'{fqn}/get_parameters')
        deadline = time.monotonic() + READY_WAIT
        if not all(client.wait_for_service(timeout_sec=max(0.0, deadline - time.monotonic()))
                   for client in (plan, get)):
            conn.send(('failed', f'{fqn}/plan or get_parameters did not answer'))
            return
        conn.send(('ready',))

        while True:
            started = time.monotonic()
            goal = ros_client.pose_stamped(frame, position)
            for client, request, into in (
                    (plan, ros_client.plan_request(robot, goal, False, 0.0, knots, 0.0), service),
                    (get, GetParameters.Request(names=['timeout']), parameter)):
                latency = timed_call(client, request, wait)
                if latency is None:
                    unanswered += 1
                else:
                    into.append(latency)
            # Pacing of the probes, not a wait for an event: stop ends it at once.
            if stop.wait(max(0.0, started + PROBE_PERIOD - time.monotonic())):
                break
        conn.send(('done', service, parameter, unanswered))
    finally:
        executor.shutdown()
        spinner.join(DONE_WAIT)
        node.destroy_node()
        rclpy.try_shutdown(context=context)


class Prober:
    """
    The probe process of one storm.

    Parameters
    ----------
    fqn, domain_id, robot, frame, position, knots, wait
        Those of :func:`serve`, which the process runs.

    """

    def __init__(self, fqn: str, domain_id: int, robot: str, frame: str,
                 position: Sequence[float], knots: int, wait: float):
        context = multiprocessing.get_context('spawn')  # never fork a process with DDS threads
        self._conn, child_conn = context.Pipe()
        self._stop = context.Event()
        self._process = context.Process(
            target=serve, name='mctraj-stress-probe', daemon=True,
            args=(child_conn, self._stop, fqn, int(domain_id), robot, frame,
                  [float(v) for v in position], int(knots), float(wait)))
        self._child_conn = child_conn
        self._wait = float(wait)
        self.service: List[float] = []
        self.parameter: List[float] = []
        self.unanswered = 0
        self.problem: Optional[str] = None

    def start(self) -> bool:
        """Start the probes; return once they run (False: they could not, see ``problem``)."""
        self._process.start()
        self._child_conn.close()
        message = self._receive(READY_WAIT)
        if message is None or message[0] != 'ready':
            self.problem = 'no answer' if message is None else message[1]
            self._stop.set()
            return False
        return True

    def stop(self) -> None:
        """Stop the probes and collect their latencies."""
        self._stop.set()
        # The call under way ends first (answered, or unanswered after its wait).
        message = self._receive(self._wait + DONE_WAIT)
        if message is not None and message[0] == 'done':
            _, self.service, self.parameter, self.unanswered = message
        elif self.problem is None:
            self.problem = 'the probe process sent no latencies'
        self._process.join(DONE_WAIT)
        if self._process.is_alive():
            self._process.kill()
            self._process.join(DONE_WAIT)
        self._conn.close()

    def _receive(self, wait: float) -> Optional[Tuple]:
        try:
            if self._conn.poll(wait):
                return self._conn.recv()
        except (EOFError, OSError):
            pass
        return None
