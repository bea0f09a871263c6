"""Dumps the Pinocchio model that buildModelFromUrdf makes of a URDF (joint parents,
placements, axes, inertias) as text for bench.cpp, whose wheel ships no URDF headers.
Usage: python dump_model.py ROBOT.urdf OUT.txt   (pip install pin==4.1.0)"""
import sys

import pinocchio as pin

model = pin.buildModelFromUrdf(sys.argv[1])
axes = {"JointModelRX": [1, 0, 0], "JointModelRY": [0, 1, 0], "JointModelRZ": [0, 0, 1]}
lines = []
for i in range(1, model.njoints):
    kind = model.joints[i].shortname()
    axis = axes.get(kind) or list(model.joints[i].extract().axis)
    placement, inertia = model.jointPlacements[i], model.inertias[i]
    values = [model.parents[i], *placement.rotation.flatten(), *placement.translation, *axis,
              inertia.mass, *inertia.lever, *inertia.inertia.flatten()]
    lines.append(" ".join(repr(float(v)) for v in values))
open(sys.argv[2], "w").write("\n".join(lines) + "\n")
print(f"{sys.argv[1]}: {model.nq} joints ({', '.join(model.joints[i].shortname() for i in range(1, model.njoints))})")
