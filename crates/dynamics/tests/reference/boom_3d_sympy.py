#!/usr/bin/env python3
"""Generates boom_3d_sympy.json: reference values of the 3-D offshore boom
on a moving vessel from an independent SymPy derivation
(bench/scipy_boom3d.py: symbolic time derivatives instead of dual numbers).

Writes M and h at seeded random states and vessel states, and the final
state of a 2 s hand-RK4 run of the documented exercise at 1 ms.
Usage: pip install numpy scipy sympy; python3 crates/dynamics/tests/reference/boom_3d_sympy.py
"""

import json
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "..", "..", "bench"))
import scipy_boom3d as ref  # noqa: E402


def main():
    f_mass, f_bias = ref.derive()
    rng = np.random.default_rng(2015)
    states = []
    for _ in range(20):
        q = [rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(0.5, 10), rng.uniform(-0.6, 0.6), rng.uniform(-0.6, 0.6)]
        qd = list(rng.uniform(-0.5, 0.5, 5))
        pose, rate, acc = (list(rng.uniform(-0.3, 0.3, 3)) for _ in range(3))
        args = (*q, *qd, *pose, *rate, *acc)
        m = np.asarray(f_mass(*args), dtype=float)
        h = np.asarray(f_bias(*args), dtype=float).ravel()
        states.append({
            "q": q, "q_dot": qd,
            "heave_roll_pitch": pose, "rates": rate, "accelerations": acc,
            "mass_matrix": m.ravel().tolist(),
            "bias_inertial": h.tolist(),
        })
    accel = ref.make_rhs(f_mass, f_bias)
    q_final, _, steps = ref.hand_rk4(accel, 2.0, 1e-3)
    out = {
        "generator": "crates/dynamics/tests/reference/boom_3d_sympy.py",
        "model": "boom_3d with thesis Sec. 6.3.2 parameters; bias without friction",
        "states": states,
        "exercise_rk4": {"seconds": 2.0, "dt_s": 1e-3, "steps": steps, "final_q": q_final.tolist()},
    }
    with open(os.path.join(HERE, "boom_3d_sympy.json"), "w") as f:
        json.dump(out, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main()
