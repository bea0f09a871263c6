#!/usr/bin/env python3
"""Computed-torque controller (Truc & Lam 2020, eq. 22) in Python against a running
armhil-plant: tau = M(q)(qdd_d + Kd e_dot + Kp e) + C qd + g, tracking eq. 24.

Usage: python3 examples/python/ctc_controller.py [PREFIX] [DOMAIN]
(after `pip install ./python`, or with PYTHONPATH=python)
Start it before or after the plant: it waits for the plant, and exits when the plant ends the
run (STOPPING) or its process is gone.
"""

import math
import sys
import time

from armhil import FLAG_STOPPING, ArmhilError, Client, Model

AMPLITUDE = [2.0, 1.5, 1.0, 2.5, 2.0, 3.0]
OMEGA_N = [15.0, 15.0, 15.0, 25.0, 25.0, 30.0]
W = 2.0 * math.pi


def computed_torque(model, t, q, qd):
    v = []
    for i in range(6):
        q_d = AMPLITUDE[i] * math.sin(W * t)
        qd_d = AMPLITUDE[i] * W * math.cos(W * t)
        qdd_d = -AMPLITUDE[i] * W * W * math.sin(W * t)
        kp, kd = OMEGA_N[i] ** 2, 2.0 * OMEGA_N[i]
        v.append(qdd_d + kd * (qd_d - qd[i]) + kp * (q_d - q[i]))
    return model.inverse_dynamics(q, qd, v)


def main():
    prefix = sys.argv[1] if len(sys.argv) > 1 else "default"
    domain = sys.argv[2] if len(sys.argv) > 2 else None  # None: $ARMHIL_DOMAIN or iceoryx2's
    model = Model()
    try:
        client = Client(prefix, domain)
    except ArmhilError as e:
        print(f"ctc_controller.py: {e}", file=sys.stderr)
        return 2
    answered = 0
    with client:
        while True:
            state = client.wait_state()
            if state is None:
                print(f"ctc_controller.py: the plant is gone; answered {answered} states", file=sys.stderr)
                return 3
            started = time.monotonic_ns()
            tau = computed_torque(model, state.sim_time_s, state.positions(), state.velocities())
            client.send_torque(state.seq, tau, time.monotonic_ns() - started)
            answered += 1
            if state.flags & FLAG_STOPPING:
                print(f"ctc_controller.py: plant finished the run; answered {answered} states", file=sys.stderr)
                return 0


if __name__ == "__main__":
    sys.exit(main())
