"""Same system, same N, same run: scipy.signal.lsim and control.forced_response vs `stewart timing`.

The system is the paper's three-mass model (state x1, x2, x3, v1, v2, v3), a 1 kN step, dt = 1e-5 s.
Each figure is the median of several repetitions; ratios are baseline time / stewart time.
"""
import json
import statistics
import subprocess
import sys
import time

import numpy as np
import scipy.signal
import control

STEWART = sys.argv[1]
m1, m2, m3 = 2167.079, 221.42487, 9.023637933
k1, k2, k3, k4, c1 = 1.667e6, 3.6e8, 7.5037e7, 50787.0, 1e4
M = np.diag([m1, m2, m3])
K = np.array([[k1 + k2, -k2, 0], [-k2, k2 + k3, -k3], [0, -k3, k3 + k4]])
C = np.diag([c1, 0, 0])
Minv = np.linalg.inv(M)
A = np.block([[np.zeros((3, 3)), np.eye(3)], [-Minv @ K, -Minv @ C]])
B = np.vstack([np.zeros((3, 1)), Minv[:, :1]])
Cm = np.hstack([np.eye(3), np.zeros((3, 3))])
D = np.zeros((3, 1))
DT = 1e-5


def median_time(fn, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def stewart(n, repeats):
    out = subprocess.run([STEWART, "timing", "--steps", str(n), "--repeats", str(repeats)],
                         check=True, capture_output=True, text=True).stdout
    v = json.loads(out)
    return v["median_s"], v["median_reused_s"], v["median_streamed_s"]


rows = []
for n in (10_000, 100_000, 1_000_000):
    repeats = 5 if n < 1_000_000 else 3
    t = np.arange(n + 1) * DT
    u = np.full(n + 1, 1000.0)
    sys_ss = scipy.signal.StateSpace(A, B, Cm, D)
    t_scipy, (_, y_scipy, _) = median_time(lambda: scipy.signal.lsim(sys_ss, u, t), repeats)
    ctl = control.ss(A, B, Cm, D)
    t_ctl, resp = median_time(lambda: control.forced_response(ctl, T=t, U=u), repeats)
    t_ours, t_reused, t_stream = stewart(n, repeats)
    rows.append((n, t_ours, t_reused, t_stream, t_scipy, t_ctl))
    # Sanity: same final x3 (python-control integrates with a ZOH/FOH discretisation too).
    y_ctl = np.asarray(resp.outputs)
    print(f"N={n}: final x3 scipy {y_scipy[-1][2]:.6e}, control {y_ctl[2][-1]:.6e}", file=sys.stderr)

print("| steps | scipy.signal.lsim (s) | control.forced_response (s) | stewart streamed (s) | stewart stored, reused buffers (s) | stewart stored, fresh memory (s) | lsim / streamed | lsim / reused | lsim / fresh | control / fresh |")
print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
for n, fresh, reused, stream, sp, ct in rows:
    print(f"| {n:,} | {sp:.4g} | {ct:.4g} | {stream:.4g} | {reused:.4g} | {fresh:.4g} | {sp / stream:.0f}x | {sp / reused:.0f}x | {sp / fresh:.0f}x | {ct / fresh:.0f}x |")


def summary_process(n, repeats):
    """`stewart simulate --format summary` as a whole process: start-up, the run with exact
    energy totals, the peaks and the JSON written."""
    args = [STEWART, "simulate", "--input", "step:1000", "--t-end-s", repr(n * DT), "--dt-s",
            repr(DT), "--format", "summary"]
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        subprocess.run(args, check=True, capture_output=True)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


print()
print("| steps | scipy.signal.lsim (s) | `stewart simulate --format summary`, whole process (s) | lsim / summary |")
print("|---:|---:|---:|---:|")
for n, _fresh, _reused, _stream, sp, _ct in rows:
    s = summary_process(n, 5)
    print(f"| {n:,} | {sp:.4g} | {s:.4g} | {sp / s:.0f}x |")
