"""Same data, same run: `stewart calibrate` (our Levenberg-Marquardt on the exact model with analytic
sensitivities) against scipy.optimize.least_squares around scipy.signal.lsim.

Usage: calibrate_compare.py STEWART_BINARY [--repeats N] [--keep-csv DIR] [--write-reference FILE]

--write-reference writes scipy's estimates (with the data sets' arguments and the noise levels used)
as JSON: `crates/stewart-cli/tests/reference/scipy_calibration.json`, which the CLI's tests compare
`stewart calibrate` against in every CI run, without Python.

Data sets are written by `stewart calibrate --synthesize` (the exact simulator plus seeded noise); the scipy
side builds its own state-space model of the paper's equations here in numpy:
  m1 x1'' + c1 x1' + k1 x1 + k2 (x1 - x2) = Fa,  m2 x2'' + k2 (x2 - x1) + k3 (x2 - x3) = 0,
  m3 x3'' + k3 (x3 - x2) + k4 x3 = 0,
simulates it with scipy.signal.lsim (interp=True: Fa linear between samples, the same first-order hold),
starting at rest in static equilibrium under the first Fa sample, and minimises
  sum_c sum_k ((y_model - y_measured) / sigma_c)^2
over ln p of the free parameters with least_squares (method 'trf', the same bounds: 1000 times either side
of the start, tolerances 1e-15). sigma_c are the per-channel noise levels stewart reports having used (it
estimates them from a first pass), so both minimise the same function. Estimates must agree to 1e-6
relative. Times: scipy = best of --repeats calls of least_squares (time.perf_counter); ours = best of
--repeats CLI runs, `elapsed_ms` measured in-process (calibration only), and the process wall time.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
import scipy
from scipy.optimize import least_squares
from scipy.signal import lsim

PAPER = dict(m1=2167.079, m2=221.42487, m3=9.023637933, k1=1.667e6, k2=3.6e8, k3=7.5037e7, k4=50787.0,
             c1=1e4)

SETS = [
    dict(name="chirp 1-30 Hz, x1 + a1, c1 and k4 (the benchmark case)",
         synth=["--experiment", "chirp:1000,1,30,1.6", "--outputs", "x1,a1", "--noise-fraction", "0.02",
                "--true", "c1=2.2e4,k4=6.1e4", "--seed", "3"],
         free=["c1", "k4"]),
    dict(name="release from 1 kN, x1 only, c1",
         synth=["--experiment", "release:1000", "--outputs", "x1", "--noise-fraction", "0.01",
                "--true", "c1=1.6e4", "--seed", "4"],
         free=["c1"]),
    dict(name="chirp 1-60 Hz, f_sensor + a3, c1, k1 and m1",
         synth=["--experiment", "chirp:2000,1,60,1.6", "--outputs", "f_sensor,a3", "--noise-fraction", "0.01",
                "--true", "c1=1.3e4,k1=1.8e6,m1=2100", "--seed", "5"],
         free=["c1", "k1", "m1"]),
]


def matrices(p):
    m = np.diag([p["m1"], p["m2"], p["m3"]])
    k1, k2, k3, k4 = p["k1"], p["k2"], p["k3"], p["k4"]
    K = np.array([[k1 + k2, -k2, 0.0], [-k2, k2 + k3, -k3], [0.0, -k3, k3 + k4]])
    C = np.zeros((3, 3))
    C[0, 0] = p["c1"]
    mi = np.linalg.inv(m)
    A = np.block([[np.zeros((3, 3)), np.eye(3)], [-mi @ K, -mi @ C]])
    B = np.concatenate([np.zeros(3), mi[:, 0]]).reshape(6, 1)
    return A, B, K


def outputs(p, names, A, B):
    rows, d = [], []
    for n in names:
        r, dd = np.zeros(6), 0.0
        i = int(n[1]) - 1 if n[0] in "xva" and n != "f_sensor" else None
        if n.startswith("x"):
            r[i] = 1.0
        elif n.startswith("v"):
            r[3 + i] = 1.0
        elif n.startswith("a"):
            r, dd = A[3 + i].copy(), B[3 + i, 0]
        elif n == "f_sensor":
            r[0], r[1] = p["k2"], -p["k2"]
        rows.append(r)
        d.append([dd])
    return np.array(rows), np.array(d)


def read_csv(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    names = [h.split("_m")[0].replace("f_sensor_n", "f_sensor") for h in header[2:]]
    names = ["f_sensor" if h.startswith("f_sensor") else h.split("_")[0] for h in header[2:]]
    return data[:, 0], data[:, 1], names, data[:, 2:]


def scipy_fit(t, fa, names, y, free, sigma, start):
    theta0 = np.log([start[f] for f in free])
    lo, hi = theta0 - 3 * np.log(10), theta0 + 3 * np.log(10)

    def residuals(theta):
        p = dict(start)
        for f, th in zip(free, theta):
            p[f] = float(np.exp(th))
        A, B, K = matrices(p)
        Cm, D = outputs(p, names, A, B)
        x0 = np.concatenate([np.linalg.solve(K, np.array([fa[0], 0.0, 0.0])), np.zeros(3)])
        _, yout, _ = lsim((A, B, Cm, D), U=fa, T=t, X0=x0, interp=True)
        yout = yout.reshape(len(t), -1)
        return ((yout - y) / sigma).ravel(order="F")

    return least_squares(residuals, theta0, bounds=(lo, hi), method="trf", ftol=1e-15, xtol=1e-15,
                         gtol=1e-15, x_scale=1.0)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("stewart")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--keep-csv")
    ap.add_argument("--write-reference")
    a = ap.parse_args()
    reference = {"scipy": scipy.__version__, "numpy": np.__version__,
                 "method": "scipy.optimize.least_squares (trf, tolerances 1e-15) around scipy.signal.lsim (interp=True)",
                 "sets": []}
    out_dir = a.keep_csv or tempfile.mkdtemp(prefix="stewart-cal-")
    os.makedirs(out_dir, exist_ok=True)
    print(f"scipy {scipy.__version__}, numpy {np.__version__}; data in {out_dir}")
    worst, ratios = 0.0, []
    for n, s in enumerate(SETS, 1):
        path = os.path.join(out_dir, f"set{n}.csv")
        subprocess.run([a.stewart, "calibrate", "--synthesize", path] + s["synth"], check=True,
                       capture_output=True)
        ours, wall = None, []
        for _ in range(a.repeats):
            t0 = time.perf_counter()
            r = subprocess.run([a.stewart, "calibrate", "--input", path, "--free", ",".join(s["free"]),
                                "--json"], check=True, capture_output=True, text=True)
            wall.append(time.perf_counter() - t0)
            v = json.loads(r.stdout)
            if ours is None or v["elapsed_ms"] < ours["elapsed_ms"]:
                ours = v
        t, fa, names, y = read_csv(path)
        sigma = np.array([ours["noise"][c] for c in names])
        best, times = None, []
        for _ in range(a.repeats):
            t0 = time.perf_counter()
            res = scipy_fit(t, fa, names, y, s["free"], sigma, PAPER)
            times.append(time.perf_counter() - t0)
            best = res
        print(f"\n{n}. {s['name']}: {len(t)} samples x {len(names)} channels ({', '.join(names)})")
        print(f"   {'param':<6} {'stewart':>16} {'scipy':>16} {'rel diff':>10} {'std error':>12}")
        for f, th in zip(s["free"], best.x):
            e = ours["parameters"][f]
            mine = e["best_fit"]
            theirs = float(np.exp(th))
            rel = abs(mine - theirs) / abs(theirs)
            worst = max(worst, rel)
            se = e["std_error"]
            print(f"   {f:<6} {mine:>16.9e} {theirs:>16.9e} {rel:>10.2e} {se if se is not None else float('nan'):>12.3e}")
        reference["sets"].append({
            "name": s["name"], "synthesize": s["synth"], "free": s["free"],
            "noise": {c: float(v) for c, v in zip(names, sigma)},
            "estimates": {f: float(np.exp(th)) for f, th in zip(s["free"], best.x)},
        })
        ms_scipy = min(times) * 1e3
        ratio = ms_scipy / ours["elapsed_ms"]
        ratios.append(ratio)
        print(f"   time: stewart {ours['elapsed_ms']:.2f} ms in-process ({min(wall) * 1e3:.1f} ms process), "
              f"scipy {ms_scipy:.1f} ms ({best.nfev} model runs, status {best.status}); "
              f"scipy / stewart = {ratio:.0f}x")
        print(f"   stewart: {ours['iterations']} iterations, converged {ours['converged']}, "
              f"warnings {ours['warnings']}")
    print(f"\nworst relative difference {worst:.2e} (limit 1e-6); speed ratios "
          f"{', '.join(f'{r:.0f}x' for r in ratios)} (aim 50x)")
    if a.write_reference:
        with open(a.write_reference, "w") as f:
            json.dump(reference, f, indent=2)
            f.write("\n")
        print(f"wrote {a.write_reference}")
    if worst > 1e-6:
        print("FAIL: the estimates differ by more than 1e-6")
        sys.exit(1)


if __name__ == "__main__":
    main()
