"""A partner whose first answer takes longer than its timeout, and a coupler that asks again
as soon as it has that answer: the partner must answer again, not take the coupler for gone.

    python slow_partner.py TIMEOUT_S

The catenary node's answer to a commit waits up to the same timeout for the vehicle's reply
(which a vehicle killed as it sent it never delivers); its watchdog once counted the coupler's
silence from the request, so the catenary left right after that answer. Prints one JSON line:
the payloads of the replies the coupler got and the partner's exit status.
"""

import json
import sys
import threading
import time

from contact_coupler.graph import node_common as nc
from contact_coupler.graph.partner import _Partner
from contact_coupler.graph.protocol import (IMPEDANCE, READY_QOS, STEP_QOS, STOP, message,
                                            topic, unpack)
from rclpy.executors import SingleThreadedExecutor
from std_msgs.msg import Float64MultiArray, String

ROLE = "vehicle_track"  # no peers of its own: the slow answer is the handler's


class Slow:
    def __init__(self, first_answer_s: float):
        self.first_answer_s, self.answers = first_answer_s, 0

    def ready(self) -> dict:
        return {}

    def answer(self, kind, payload, peers):
        self.answers += 1
        if self.answers == 1:
            time.sleep(self.first_answer_s)
        return [float(self.answers)]


def coupler(timeout: float, got: list) -> None:
    node = nc.Node("slow_partner_coupler")
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    replies, ready = [], []
    node.create_subscription(Float64MultiArray, topic(ROLE, "reply"), replies.append, STEP_QOS)
    # the catenary listens to the vehicle's replies too: the partner waits for both
    node.create_subscription(Float64MultiArray, topic(ROLE, "reply"), lambda m: None, STEP_QOS)
    node.create_subscription(String, topic(ROLE, "ready"), ready.append, READY_QOS)
    request = node.create_publisher(Float64MultiArray, topic(ROLE, "request"), STEP_QOS)
    deadline = time.monotonic() + 60
    while (not ready or request.get_subscription_count() == 0) and time.monotonic() < deadline:
        ex.spin_once(timeout_sec=0.05)
    for seq in (1, 2):
        request.publish(message(seq, seq, IMPEDANCE, (0.0,)))
        asked = time.monotonic()
        while len(replies) < seq and time.monotonic() - asked < 3 * timeout:
            ex.spin_once(timeout_sec=0.01)
        if len(replies) < seq:
            break
    got.extend(unpack(m)[3].tolist() for m in replies)
    request.publish(message(len(replies) + 1, 0, STOP))
    ex.spin_once(timeout_sec=0.5)
    node.destroy_node()


def main(timeout: float) -> dict:
    nc.init([])
    node = nc.Node(f"slow_partner_{ROLE}")
    got = []
    thread = threading.Thread(target=coupler, args=(timeout, got))
    thread.start()
    partner = _Partner(ROLE, node, Slow(1.5 * timeout),
                       dict(timeout_s=timeout, startup_timeout_s=60.0, run_token=""))
    status = partner.loop()
    thread.join()
    nc.shutdown(node, None)
    return dict(replies=got, status=status)


if __name__ == "__main__":
    print(json.dumps(main(float(sys.argv[1]))))
