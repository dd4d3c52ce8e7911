#!/usr/bin/env python3
"""Side-by-side: the 60 s 3-D boom exercise in SciPy and in cranetwin.

The same equations, derived independently: SymPy builds the 3-D offshore
boom crane of thesis Sec. 3.4.2 on the moving vessel from the same
kinematics (payload point, tower and boom inertias J_alpha, J_beta as rigid
bodies, vessel T_G^B with heave, roll, pitch), forms M and h symbolically
(M = m J^T J + sum Omega^T I Omega, h = m J^T (a0 + g z) + sum
Omega^T (I alpha0 + omega x I omega) + viscous friction) and lambdifies them
to NumPy. The same documented exercise input as `cranetwin bench engine`
(crates/dynamics/src/exercise.rs) is held for each 1 ms step.

Runs, in one process:
  1. hand-written RK4 at 1 ms in NumPy,
  2. scipy.integrate.solve_ivp (RK45, rtol = atol = 1e-8) with the same
     input evaluated continuously,
  3. `cranetwin bench engine --model boom_3d --seconds 60 --dt 0.001`
     (RK4, the same discrete scheme as 1),
  4. `cranetwin bench engine --model boom_3d --integrator dopri45 --tol 1e-8`
     (the same Dormand-Prince 5(4) pair as 2),
and prints the times, the ratios and how far the final states are apart.

Usage:  pip install numpy scipy sympy
        cargo build --release -p cranetwin
        python3 bench/scipy_boom3d.py [--seconds 60] [--cranetwin target/release/cranetwin]
"""

import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np
import sympy as sp
from scipy.integrate import solve_ivp

# Thesis Sec. 6.3.2 parameters (the cranetwin defaults).
J_ALPHA, J_BETA = 120e3, 20e3
M_P, H_T, L_B, G = 10e3, 10.0, 21.0, 9.8065
BASE = (20.0, 0.0, 10.0)
VISCOUS = np.array([0.1, 0.1, 0.2, 0.1, 0.1])


def derive():
    """Symbolic M(q, vessel) and h(q, q_dot, vessel), lambdified."""
    q = sp.symbols("alpha beta l theta1 theta2")
    qd = sp.symbols("alpha_d beta_d l_d theta1_d theta2_d")
    pose = sp.symbols("zeta phi psi")  # heave, roll, pitch
    rate = sp.symbols("zeta_d phi_d psi_d")
    acc = sp.symbols("zeta_dd phi_dd psi_dd")
    a, b, l, t1, t2 = q
    C, S = sp.cos, sp.sin

    def ddt(expr):
        """Time derivative along the path with q_ddot = 0."""
        out = sum(sp.diff(expr, qi) * qdi for qi, qdi in zip(q, qd))
        out += sum(sp.diff(expr, pi) * ri for pi, ri in zip(pose, rate))
        out += sum(sp.diff(expr, ri) * ai for ri, ai in zip(rate, acc))
        return out

    zeta, phi, psi = pose
    rx = sp.Matrix([[1, 0, 0], [0, C(phi), -S(phi)], [0, S(phi), C(phi)]])
    ry = sp.Matrix([[C(psi), 0, S(psi)], [0, 1, 0], [-S(psi), 0, C(psi)]])
    r_wv = ry * rx
    p0 = sp.Matrix([
        L_B * C(a) * C(b) - l * S(a) * S(t1) * C(t2) + l * C(a) * S(t2),
        L_B * S(a) * C(b) + l * C(a) * S(t1) * C(t2) + l * S(a) * S(t2),
        H_T + L_B * S(b) - l * C(t1) * C(t2),
    ])
    p = sp.Matrix([0, 0, zeta]) + r_wv * (sp.Matrix(BASE) + p0)
    jac = p.jacobian(q)
    a0 = p.applyfunc(lambda e: ddt(ddt(e)))
    mass = M_P * jac.T * jac
    bias = M_P * jac.T * (a0 + sp.Matrix([0, 0, G]))

    def vee(w):
        return sp.Matrix([w[2, 1] - w[1, 2], w[0, 2] - w[2, 0], w[1, 0] - w[0, 1]]) / 2

    rz = sp.Matrix([[C(a), -S(a), 0], [S(a), C(a), 0], [0, 0, 1]])
    ry_mb = sp.Matrix([[C(b), 0, -S(b)], [0, 1, 0], [S(b), 0, C(b)]])
    for rot, inertia in ((r_wv * rz, (0, 0, J_ALPHA)), (r_wv * rz * ry_mb, (0, J_BETA, 0))):
        i_mat = sp.diag(*inertia)
        omega_jac = sp.Matrix.hstack(*[vee(rot.T * sp.diff(rot, qi)) for qi in q])
        rdot = rot.applyfunc(ddt)
        rddot = rdot.applyfunc(ddt)
        omega = vee(rot.T * rdot)
        alpha0 = vee(rot.T * rddot)
        mass += omega_jac.T * i_mat * omega_jac
        bias += omega_jac.T * (i_mat * alpha0 + omega.cross(i_mat * omega))
    args = list(q) + list(qd) + list(pose) + list(rate) + list(acc)
    f_mass = sp.lambdify(args, mass, modules="numpy", cse=True)
    f_bias = sp.lambdify(args, bias, modules="numpy", cse=True)
    return f_mass, f_bias


def vessel(t):
    """zeta = 0.02 sin 1.25t, phi = psi = 0.01 sin 1.25t and derivatives."""
    w = 1.25
    s, c = np.sin(w * t), np.cos(w * t)
    amp = np.array([0.02, 0.01, 0.01])
    return amp * s, amp * w * c, -amp * w * w * s


def exercise_input(q, qd):
    """The documented boom_3d exercise (crates/dynamics/src/exercise.rs)."""
    w = M_P * G
    return np.array([
        1e3,
        w * L_B * np.cos(q[1]) + 2e6 * (0.5 - q[1]) - 0.4e6 * qd[1],
        -w * np.cos(q[3]) * np.cos(q[4]) + 5e3 * (10.0 - q[2]) - 1e3 * qd[2],
    ])


def make_rhs(f_mass, f_bias):
    def accel(t, q, qd, u):
        pose, rate, acc = vessel(t)
        args = (*q, *qd, *pose, *rate, *acc)
        m = np.asarray(f_mass(*args), dtype=float)
        h = np.asarray(f_bias(*args), dtype=float).ravel() + VISCOUS * qd
        tau = np.array([u[0], u[1], u[2], 0.0, 0.0])
        return np.linalg.solve(m, tau - h)

    return accel


def hand_rk4(accel, seconds, dt):
    q = np.array([0.0, 0.5, 10.0, 0.0, 0.0])
    v = np.zeros(5)
    steps = int(round(seconds / dt))
    start = time.perf_counter()
    for k in range(steps):
        t = k * dt
        u = exercise_input(q, v)
        a1 = accel(t, q, v, u)
        q2, v2 = q + 0.5 * dt * v, v + 0.5 * dt * a1
        a2 = accel(t + 0.5 * dt, q2, v2, u)
        q3, v3 = q + 0.5 * dt * v2, v + 0.5 * dt * a2
        a3 = accel(t + 0.5 * dt, q3, v3, u)
        q4, v4 = q + dt * v3, v + dt * a3
        a4 = accel(t + dt, q4, v4, u)
        q = q + dt / 6.0 * (v + 2 * v2 + 2 * v3 + v4)
        v = v + dt / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)
    wall = time.perf_counter() - start
    return q, wall, steps


def scipy_ivp(accel, seconds):
    def f(t, x):
        q, v = x[:5], x[5:]
        return np.concatenate([v, accel(t, q, v, exercise_input(q, v))])

    x0 = np.array([0.0, 0.5, 10.0, 0.0, 0.0] + [0.0] * 5)
    start = time.perf_counter()
    sol = solve_ivp(f, (0.0, seconds), x0, method="RK45", rtol=1e-8, atol=1e-8)
    wall = time.perf_counter() - start
    return sol.y[:5, -1], wall, sol.nfev, sol.t.size - 1


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--dt", type=float, default=1e-3)
    here = os.path.dirname(os.path.abspath(__file__))
    default_bin = os.path.join(
        os.environ.get("CARGO_TARGET_DIR", os.path.join(here, "..", "target")), "release", "cranetwin"
    )
    ap.add_argument("--cranetwin", default=default_bin)
    args = ap.parse_args()

    t0 = time.perf_counter()
    f_mass, f_bias = derive()
    derive_s = time.perf_counter() - t0
    accel = make_rhs(f_mass, f_bias)

    # RHS alone, at the initial state.
    q0, v0 = np.array([0.0, 0.5, 10.0, 0.0, 0.0]), np.zeros(5)
    u0 = exercise_input(q0, v0)
    n = 2000
    start = time.perf_counter()
    for k in range(n):
        accel(k * 1e-3, q0, v0, u0)
    py_rhs_ns = (time.perf_counter() - start) / n * 1e9

    q_rk4, wall_rk4, steps = hand_rk4(accel, args.seconds, args.dt)
    q_ivp, wall_ivp, nfev, ivp_steps = scipy_ivp(accel, args.seconds)

    def cranetwin(*extra):
        out = subprocess.run(
            [args.cranetwin, "bench", "engine", "--model", "boom_3d",
             "--seconds", str(args.seconds), "--dt", str(args.dt), *extra],
            check=True, capture_output=True, text=True,
        )
        return json.loads(out.stdout)

    ct = cranetwin()
    q_ct = np.array(ct["final_q"])
    ct_step_ns = ct["ns_per_rk4_step"]
    ct_wall = ct["wall_s"]
    cta = cranetwin("--integrator", "dopri45", "--tol", "1e-8")
    q_cta = np.array(cta["final_q"])

    report = {
        "simulated_s": args.seconds,
        "dt_s": args.dt,
        "sympy_derivation_s": round(derive_s, 2),
        "numpy_ns_per_rhs": round(py_rhs_ns),
        "numpy_hand_rk4_us_per_step": round(wall_rk4 / steps * 1e6, 1),
        "numpy_hand_rk4_wall_s": round(wall_rk4, 2),
        "scipy_solve_ivp_rk45_wall_s": round(wall_ivp, 2),
        "scipy_solve_ivp_rhs_evaluations": int(nfev),
        "scipy_solve_ivp_steps": int(ivp_steps),
        "cranetwin_ns_per_rhs": round(ct["ns_per_rhs"]),
        "cranetwin_us_per_rk4_step": round(ct_step_ns / 1e3, 3),
        "cranetwin_wall_s": round(ct_wall, 3),
        "cranetwin_dopri45_wall_s": round(cta["wall_s"], 4),
        "cranetwin_dopri45_rhs_evaluations": cta["rhs_evaluations"],
        "cranetwin_dopri45_steps": cta["steps"],
        "ratio_hand_rk4_over_cranetwin_rk4": round(wall_rk4 / ct_wall, 1),
        "ratio_solve_ivp_over_cranetwin_dopri45": round(wall_ivp / cta["wall_s"], 1),
        "final_q_max_abs_difference_hand_rk4_vs_cranetwin_rk4": float(np.max(np.abs(q_rk4 - q_ct))),
        "final_q_max_abs_difference_solve_ivp_vs_cranetwin_dopri45": float(np.max(np.abs(q_ivp - q_cta))),
        "final_q_max_abs_difference_solve_ivp_vs_cranetwin_rk4": float(np.max(np.abs(q_ivp - q_ct))),
        "final_q_cranetwin": q_ct.tolist(),
    }
    json.dump(report, sys.stdout, indent=2)
    print()


if __name__ == "__main__":
    main()
