"""Acceleration between samples of a quantised heave, as a delayed twin sees it.

A TSS1 heave (0.3 m at a 6 s period, quantised to 1 cm) at 50 Hz goes
through a causal Savitzky-Golay fit (order 2, 15 samples, evaluated at the
newest sample: what `rate_estimator` does). Between two fitted samples a
run behind its feed evaluates either the quintic Hermite segment through
both (pose, rate, acceleration met exactly) or the blend of the two
samples' local models (`crates/twin/src/track.rs`, `Between::LocalModels`).
Prints the errors against the true sea; BENCHMARKS.md, "Live feeds with a
playout delay", quotes them.

    python3 bench/quantised_heave_between_samples.py
"""
import numpy as np

A, PERIOD, H, Q, W = 0.3, 6.0, 0.02, 0.01, 15
w = 2 * np.pi / PERIOD
t = np.arange(0, 40, H) + 0.0037
fq = np.round(A * np.sin(w * t) / Q) * Q


def fit(i):
    """Pose, rate, acceleration of the order-2 fit over samples i-W+1..i, at t[i]."""
    idx = np.arange(i - W + 1, i + 1)
    c = np.polynomial.polynomial.polyfit(t[idx] - t[i], fq[idx], 2)
    return c[0], c[1], 2 * c[2]


def quintic_acceleration(t0, k0, t1, k1, tt):
    h = t1 - t0
    s = (tt - t0) / h
    m = np.array([[1, 0, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0], [0, 0, 2, 0, 0, 0],
                  [1, 1, 1, 1, 1, 1], [0, 1, 2, 3, 4, 5], [0, 0, 2, 6, 12, 20]], float)
    b = np.array([k0[0], k0[1] * h, k0[2] * h * h, k1[0], k1[1] * h, k1[2] * h * h])
    c = np.linalg.solve(m, b)
    return sum(c[j] * j * (j - 1) * s ** (j - 2) for j in range(2, 6)) / h / h


def blend(t0, k0, t1, k1, tt):
    u = (tt - t0) / (t1 - t0)
    def local(k, tk):
        d = tt - tk
        return np.array([k[0] + k[1] * d + k[2] * d * d / 2, k[1] + k[2] * d, k[2] + 0 * d])
    return (1 - u) * local(k0, t0) + u * local(k1, t1)


fits = {i: fit(i) for i in range(W, len(t))}
quintic, blended = [], {0: [], 1: [], 2: []}
for i in range(W, len(t) - 1):
    t0, t1 = t[i], t[i + 1]
    tt = np.linspace(t0, t1, 20, endpoint=False)
    truth = [A * np.sin(w * tt), A * w * np.cos(w * tt), -A * w * w * np.sin(w * tt)]
    quintic.append(quintic_acceleration(t0, fits[i], t1, fits[i + 1], tt) - truth[2])
    b = blend(t0, fits[i], t1, fits[i + 1], tt)
    for d in range(3):
        blended[d].append(b[d] - truth[d])
rms = lambda e: np.sqrt(np.mean(np.concatenate(e) ** 2))
print(f"sea acceleration amplitude {A * w * w:.3f} m/s^2")
print(f"quintic Hermite through the fits: acceleration error rms {rms(quintic):.2f} m/s^2")
print("blend of the local models: "
      f"pose {rms(blended[0]):.2e} m, rate {rms(blended[1]):.2e} m/s, "
      f"acceleration {rms(blended[2]):.3f} m/s^2 rms")
