"""What the three railcat nodes share: rclpy start-up and shutdown, the ROS parameters that
say which scenario to run, and their exit statuses.

Parameters of every node (``ros_ws/params/railcat.yaml``):
- ``scenario`` (string): a built-in scenario name or the path of a scenario YAML file;
- ``overrides`` (string array): ``KEY=VALUE`` scenario overrides, as ``railcat run --set``;
- ``run_token`` (string): a token the coupler checks in each partner's ready message, so that
  nodes of another run never join this one (empty: accept any);
- ``timeout_s`` (double, 5): a partner that sends nothing for this long is taken as lost;
- ``startup_timeout_s`` (double, 120): how long to wait for the others to start (the first
  start compiles the cable kernel).

rclpy's own SIGINT handler would shut the context down under the node's feet; the nodes turn
SIGINT and SIGTERM into ``KeyboardInterrupt`` instead, so each can say goodbye to the others
and close its files before it exits.
"""

from __future__ import annotations

import os
import signal
import sys
from contextlib import ExitStack

# One BLAS thread, as the in-process run (set before numpy is first imported).
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import rclpy  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.signals import SignalHandlerOptions  # noqa: E402

from .. import interrupts  # noqa: E402
from ..errors import (EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK, EXIT_USAGE,  # noqa: E402, F401
                      UsageError, print_error)
from ..scenario import load_scenario, parse_overrides  # noqa: E402

DEFAULT_TIMEOUT_S = 5.0
DEFAULT_STARTUP_TIMEOUT_S = 120.0


def init(argv: list[str] | None) -> None:
    rclpy.init(args=sys.argv if argv is None else argv,
               signal_handler_options=SignalHandlerOptions.NO)
    for sig in interrupts.SIGNALS:
        signal.signal(sig, interrupts.handler)


def declare_run_parameters(node: Node) -> dict:
    """Declare the common parameters; their values."""
    node.declare_parameter("scenario", "")
    node.declare_parameter("overrides", Parameter.Type.STRING_ARRAY)
    node.declare_parameter("run_token", "")
    node.declare_parameter("timeout_s", DEFAULT_TIMEOUT_S)
    node.declare_parameter("startup_timeout_s", DEFAULT_STARTUP_TIMEOUT_S)
    try:
        overrides = list(node.get_parameter("overrides").value)
    except rclpy.exceptions.ParameterUninitializedException:
        overrides = []
    p = {name: node.get_parameter(name).value
         for name in ("scenario", "run_token", "timeout_s", "startup_timeout_s")}
    p["overrides"] = overrides
    return p


def load(p: dict):
    """The scenario the parameters name; raises ScenarioError / UsageError with the reason."""
    if not p["scenario"]:
        raise UsageError("parameter 'scenario' is not set: give a built-in scenario name or a "
                         "scenario YAML path (-p scenario:=seed-300)")
    for name in ("timeout_s", "startup_timeout_s"):
        if not p[name] > 0:
            raise UsageError(f"parameter '{name}': {p[name]!r}: must be a positive number of "
                             "seconds")
    return load_scenario(p["scenario"], parse_overrides(p["overrides"]))


def error(node_name: str, text: str) -> None:
    print_error(text, f"railcat {node_name}")


def executor_for(node: Node) -> SingleThreadedExecutor:
    # one executor for the node's whole life: rclpy.spin_once(node) builds one per call
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    return ex


class Inbox:
    """Waits for and dispatches the messages of a few subscriptions, and nothing else.

    On the hot path of the lockstep an executor costs more than the message: its spin_once
    rebuilds a wait set from every entity of the node on each call (about 0.4 ms here). This
    waits on the given subscriptions only and calls their callbacks itself."""

    def __init__(self, node: Node, subscriptions: list):
        self.context, self.subs = node.context, list(subscriptions)

    def wait(self, timeout_s: float) -> int:
        """Wait up to ``timeout_s`` for a message; dispatch every one there is; how many.
        (Polling instead of sleeping in the wait set, for up to 1-2 ms before a reply, made
        a graph step slower on two loaded cores: the poller takes the core another node
        needs.)"""
        self.block(timeout_s)
        return self.dispatch()

    def block(self, timeout_s: float) -> None:
        """Wait up to ``timeout_s`` until a subscription has a message (or return at once)."""
        with ExitStack() as stack:
            stack.enter_context(self.context.handle)
            for sub in self.subs:
                stack.enter_context(sub.handle)
            ws = _rclpy.WaitSet(len(self.subs), 0, 0, 0, 0, 0, self.context.handle)
            ws.clear_entities()
            for sub in self.subs:
                ws.add_subscription(sub.handle)
            ws.wait(max(int(timeout_s * 1e9), 0))

    def dispatch(self) -> int:
        """Take every message there is and call its subscription's callback; how many."""
        n = 0
        with interrupts.held():  # see interrupts: a signal waits until the takes are done
            for sub in self.subs:
                while True:
                    with sub.handle:
                        taken = sub.handle.take_message(sub.msg_type, sub.raw)
                    if taken is None:
                        break
                    sub.callback(taken[0])
                    n += 1
        return n


def shutdown(node: Node | None, executor: SingleThreadedExecutor | None) -> None:
    try:
        if executor is not None:
            executor.shutdown(timeout_sec=0.1)
        if node is not None:
            node.destroy_node()
    finally:
        rclpy.try_shutdown()
