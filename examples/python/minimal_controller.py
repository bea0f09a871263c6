"""The smallest complete armhil controller in Python: computed torque that holds the arm where
it starts (q = 0), tau = M(q)(-Kp q - Kd qd) + C(q, qd) qd + g(q), Kp = 100, Kd = 20.
Start it before or after the plant. Usage: python3 minimal_controller.py [PREFIX]"""
import sys

from armhil import FLAG_STOPPING, Client, Model

model = Model()  # the built-in IRB 120 (through libarmhil.so)
with Client(sys.argv[1] if len(sys.argv) > 1 else "default") as c:  # domain: $ARMHIL_DOMAIN
    while (s := c.wait_state()) is not None:  # waits for the plant; None: the plant is gone
        q, qd = s.positions(), s.velocities()  # the plant's `joints` values
        v = [-100.0 * qi - 20.0 * qdi for qi, qdi in zip(q, qd)]
        c.send_torque(s.seq, model.inverse_dynamics(q, qd, v))  # raises on another arm
        if s.flags & FLAG_STOPPING:  # the last state of the run
            break
