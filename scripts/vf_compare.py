"""Same data, same run: `stewart fit` (relaxed vector fitting) vs scikit-rf's VectorFitting.

Usage: vf_compare.py STEWART_BINARY [--skrf-only] [--repeats N] [--motor-origin MODE[,MODE...]]
                     [--init-spacing log|lin] [--noise LEVEL] [--keep-csv DIR] [--write-reference DIR]

--write-reference DIR writes each data set's CSV and scikit-rf's fitted model (poles, residues, d, with the
settings used) to DIR/skrf_vector_fit.json: `crates/stewart-cli/tests/reference/vf/`, which the CLI's tests
compare `stewart fit --weight uniform` against in every CI run, without Python.

Data sets (generated here in numpy, independently of the Rust code, each written to a CSV
`frequency_hz,re,im`):
  1. the paper's motor, Table III: T(s) = (a3 s^3 + a2 s^2 + a1 s + a0) / ((s^3 + b2 s^2 + b1 s + b0) s),
     400 log-spaced points 0.01 .. 1000 Hz (|T| spans ~8 decades; poles 0, ~-1.288, ~-43.62, ~-743.5 rad/s);
  2. a lightly damped synthetic system: complex pairs zeta 0.02 at 5 Hz and 0.05 at 40 Hz, a real pole at
     -30 rad/s, known residues, d = 0.1; 500 log-spaced points 0.1 .. 200 Hz;
  3. data set 2 with 1 % relative complex gaussian noise (seeded; --noise sets the level, 0 skips 3 and 4);
  4. data set 1 with the same noise: here the weighting decides the result (uniform weighting drowns the
     high-frequency tail, |H| ~ 1e-6 of its low-frequency value, in the low-frequency noise).

Both models are evaluated here, from the returned poles / residues / d, as sum r/(s-p) + d at s = j 2 pi f
(scikit-rf stores one member of each complex pair, with positive imaginary part, and its residue; the
conjugate term is added here). Neither tool's own error figure is used.

Notes on scikit-rf (read from skrf/vectorFitting.py, version printed in the output):
  * poles are in rad/s (it evaluates at s = 2j*pi*f), residues in the same units as H times rad/s;
  * no frequency weighting: the only weight is one scalar per response (its 2-norm), which for a 1-port is a
    constant, i.e. uniform weighting; it minimises the absolute error, not the relative error;
  * no s = 0 pole: every pole's real part is forced to -|re| after each relocation, and there is no way to fix
    a pole, so an integrator can only come out as a small negative real pole;
  * n_poles_real / n_poles_cmplx are only the starting counts; the model order is kept but complex pairs may
    turn into two real poles and vice versa.

Times: skrf = best of --repeats calls of vector_fit, both its own internal timer (wall_clock_time, fitting
only) and time.perf_counter around the call; ours = best of --repeats runs of the CLI, `elapsed_ms` from the
JSON (fitting only, measured in-process) and the whole process wall time.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
import warnings

import numpy as np
from scipy.optimize import linear_sum_assignment  # scipy is a dependency of scikit-rf

import skrf
from skrf.vectorFitting import VectorFitting


# ---------------------------------------------------------------- data sets

SEED = 12345

def motor_set(n=400):
    a0, a1, a2, a3 = 3.789479e5, 8.5989e3, -17.6187, 1.87467e-2
    b0, b1, b2 = 4.17849e4, 3.34462e4, 788.3805
    f = np.geomspace(0.01, 1000.0, n)
    s = 2j * np.pi * f
    num = ((a3 * s + a2) * s + a1) * s + a0
    den = ((s + b2) * s + b1) * s + b0
    h = num / (den * s)
    cubic = np.roots([1.0, b2, b1, b0])
    if np.max(np.abs(cubic.imag)) > 1e-9 * np.max(np.abs(cubic)):
        raise SystemExit(f"motor: expected real roots of the cubic, got {cubic}")
    poles = np.concatenate([[0.0], np.sort(cubic.real)[::-1]]).astype(complex)
    # true residues: N(p) / D'(p) with D(s) = s^4 + b2 s^3 + b1 s^2 + b0 s
    dpoly = np.polyder(np.array([1.0, b2, b1, b0, 0.0]))
    res = np.polyval([a3, a2, a1, a0], poles) / np.polyval(dpoly, poles)
    return dict(name="1. Motor, paper Table III (8 decades of |T|)", key="motor", f=f, h=h, h_exact=h,
                poles=poles, residues=res, d=0.0, n_real=4, n_cmplx=0, fit_constant=True, has_origin=True)


def resonant_truth():
    def pair(fn, zeta):
        w = 2 * np.pi * fn
        return complex(-zeta * w, w * np.sqrt(1 - zeta ** 2))
    p1, p2, p3 = pair(5.0, 0.02), pair(40.0, 0.05), complex(-30.0, 0.0)
    r1, r2, r3 = complex(0.5, -3.0), complex(-2.0, 8.0), complex(20.0, 0.0)
    poles = np.array([p3, p1, np.conj(p1), p2, np.conj(p2)])
    res = np.array([r3, r1, np.conj(r1), r2, np.conj(r2)])
    return poles, res, 0.1


def resonant_set(noise=0.0, n=500, seed=SEED):
    poles, res, d = resonant_truth()
    f = np.geomspace(0.1, 200.0, n)
    h_exact = eval_model(f, poles, res, d)
    h = h_exact
    name = "2. Lightly damped synthetic (zeta 0.02 @ 5 Hz, 0.05 @ 40 Hz, real -30 rad/s, d = 0.1)"
    key = "resonant"
    ds = dict(name=name, key=key, f=f, h=h, h_exact=h_exact, poles=poles, residues=res, d=d,
              n_real=1, n_cmplx=2, fit_constant=True, has_origin=False)
    return with_noise(ds, noise, seed, "3. Data set 2", "noisy") if noise > 0 else ds


def with_noise(ds, noise, seed, title, key):
    """Relative complex gaussian noise: H * (1 + noise * e), e ~ CN(0, 1), so the relative RMS of the noise is
    `noise`."""
    rng = np.random.default_rng(seed)
    n = len(ds["f"])
    e = (rng.standard_normal(n) + 1j * rng.standard_normal(n)) / np.sqrt(2)
    return dict(ds, h=ds["h_exact"] * (1 + noise * e), key=key,
                name=f"{title} with {noise * 100:g} % relative complex gaussian noise (seed {seed})")


# ---------------------------------------------------------------- evaluation

def eval_model(f, poles, residues, d):
    """sum_k r_k / (s - p_k) + d at s = j 2 pi f; poles/residues must be the full (conjugate-expanded) set."""
    s = 2j * np.pi * np.asarray(f)
    return (np.asarray(residues)[None, :] / (s[:, None] - np.asarray(poles)[None, :])).sum(axis=1) + d


def rel_rms(model, data):
    return float(np.sqrt(np.mean(np.abs(model - data) ** 2 / np.abs(data) ** 2)))


def abs_rms_norm(model, data):
    """RMS of the absolute error over RMS of |data| (what a uniform weighting minimises)."""
    return float(np.sqrt(np.mean(np.abs(model - data) ** 2) / np.mean(np.abs(data) ** 2)))


def pole_errors(true_poles, fitted):
    """Optimal one-to-one matching (Hungarian) of true to fitted poles; cost = relative distance, absolute for
    a true pole at 0. Returns (max relative error over non-zero true poles, abs error of the origin pole or None,
    number of unmatched true poles)."""
    tp = np.asarray(true_poles)
    fp = np.asarray(fitted)
    if len(fp) == 0:
        return np.inf, (np.inf if np.any(tp == 0) else None), len(tp)
    dist = np.abs(tp[:, None] - fp[None, :])
    scale = np.where(np.abs(tp) > 0, np.abs(tp), 1.0)
    cost = dist / scale[:, None]
    rows, cols = linear_sum_assignment(cost)
    rel = [cost[r, c] for r, c in zip(rows, cols) if tp[r] != 0]
    origin = [dist[r, c] for r, c in zip(rows, cols) if tp[r] == 0]
    unmatched = len(tp) - len(rows)
    max_rel = max(rel) if rel else 0.0
    if unmatched:
        max_rel = np.inf
    return max_rel, (origin[0] if origin else (np.inf if np.any(tp == 0) else None)), unmatched


def fmt_poles(poles):
    """Sorted by |p|; a conjugate pair is shown once as a±bj. Flags a set that is not conjugate-symmetric."""
    p = np.asarray(poles, dtype=complex)
    scale = max(np.max(np.abs(p)), 1e-300) if len(p) else 1.0
    tol = 1e-9 * scale
    upper = [z for z in p if z.imag > tol]
    lower = [z for z in p if z.imag < -tol]
    real = [z for z in p if abs(z.imag) <= tol]
    symmetric = len(upper) == len(lower) and all(np.min(np.abs(np.conj(u) - np.array(lower))) <= 1e-6 * abs(u)
                                                 for u in upper)
    items = sorted(real + upper, key=lambda z: (abs(z), z.imag))
    out = []
    for z in items:
        if abs(z.imag) <= tol:
            out.append(f"{z.real:.6g}")
        else:
            out.append(f"{z.real:.6g}±{z.imag:.6g}j")
    text = ", ".join(out)
    if not symmetric:
        text += " (NOT conjugate-symmetric: " + ", ".join(f"{z:.4g}" for z in lower) + ")"
    return text


# ---------------------------------------------------------------- scikit-rf

def skrf_fit(ds, repeats, spacing):
    freq = skrf.Frequency.from_f(ds["f"], unit="Hz")
    nw = skrf.Network(frequency=freq, s=ds["h"].reshape(-1, 1, 1), name=ds["key"])
    best_call, best_internal, vf, caught = np.inf, np.inf, None, []
    for _ in range(repeats):
        vf = VectorFitting(nw)
        with warnings.catch_warnings(record=True) as w:
            warnings.simplefilter("always")
            t0 = time.perf_counter()
            vf.vector_fit(n_poles_real=ds["n_real"], n_poles_cmplx=ds["n_cmplx"], init_pole_spacing=spacing,
                          parameter_type="s", fit_constant=ds["fit_constant"], fit_proportional=False)
            t = time.perf_counter() - t0
        caught = [str(x.message).splitlines()[0] for x in w]
        best_call = min(best_call, t)
        best_internal = min(best_internal, vf.wall_clock_time)
    # expand conjugate pairs: skrf keeps only the member with positive imaginary part
    p, r = [], []
    for pk, rk in zip(vf.poles, vf.residues[0]):
        p.append(pk)
        r.append(rk)
        if pk.imag != 0.0:
            p.append(np.conj(pk))
            r.append(np.conj(rk))
    return dict(poles=np.array(p), residues=np.array(r), d=float(np.real(vf.constant_coeff[0])),
                iterations=len(vf.d_res_history), fit_ms=best_internal * 1e3, process_ms=best_call * 1e3,
                warnings=caught)


# ---------------------------------------------------------------- ours

def write_csv(path, f, h):
    with open(path, "w") as fh:
        fh.write("frequency_hz,re,im\n")
        for fi, hi in zip(f, h):
            fh.write(f"{float(fi):.17g},{float(hi.real):.17g},{float(hi.imag):.17g}\n")


def ours_fit(stewart, csv, n_poles, weight, origin, repeats):
    cmd = [stewart, "fit", "--input", csv, "--poles", str(n_poles), "--weight", weight,
           "--origin-pole", origin, "--json"]
    best_fit, best_proc, v = np.inf, np.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True)
        t = time.perf_counter() - t0
        if proc.returncode != 0:
            print(f"`{' '.join(cmd)}` failed with exit code {proc.returncode}; stderr:", file=sys.stderr)
            print(proc.stderr.rstrip(), file=sys.stderr)
            sys.exit(proc.returncode if proc.returncode > 0 else 1)
        try:
            v = json.loads(proc.stdout)
            poles = np.array([complex(q["re"], q["im"]) for q in v["poles"]])
            residues = np.array([complex(q["re"], q["im"]) for q in v["residues"]])
            d = float(v["d"])
            fit_ms = float(v["elapsed_ms"])
        except (ValueError, KeyError, TypeError) as e:
            print(f"`{' '.join(cmd)}`: cannot read its JSON ({type(e).__name__}: {e}); stdout was:", file=sys.stderr)
            print(proc.stdout[:2000], file=sys.stderr)
            sys.exit(1)
        if len(poles) != len(residues):
            print(f"`{' '.join(cmd)}`: {len(poles)} poles but {len(residues)} residues", file=sys.stderr)
            sys.exit(1)
        best_fit = min(best_fit, fit_ms)
        best_proc = min(best_proc, t * 1e3)
    return dict(poles=poles, residues=residues, d=d, iterations=v.get("iterations", "?"), fit_ms=best_fit,
                process_ms=best_proc, own_rms=v.get("rms_error"), warnings=[])


# ---------------------------------------------------------------- report

def fmt_err(x, digits=3):
    if x is None:
        return "—"
    if not np.isfinite(x):
        return "unmatched"
    return f"{x:.{digits}e}"


def report(ds, rows):
    noisy = ds["h"] is not ds["h_exact"]
    print(f"\n### {ds['name']}\n")
    hdr = ["model", "poles (rad/s, sorted by |p|)", "max rel. pole err"]
    if ds["has_origin"]:
        hdr.append("origin pole err (rad/s)")
    hdr += ["rel. RMS vs data"]
    if noisy:
        hdr.append("rel. RMS vs noise-free H")
    hdr += ["abs. RMS / RMS|H|", "d", "iters", "fit ms", "call/process ms", "skrf / this (fit ms)"]
    print("| " + " | ".join(hdr) + " |")
    print("|" + "|".join([":---", ":---"] + ["---:"] * (len(hdr) - 2)) + "|")
    skrf_ms = next((r["fit_ms"] for label, r in rows if label.startswith("skrf")), None)
    for label, r in rows:
        model = eval_model(ds["f"], r["poles"], r["residues"], r["d"])
        max_rel, origin, _ = pole_errors(ds["poles"], r["poles"])
        cells = [label, fmt_poles(r["poles"]), fmt_err(max_rel)]
        if ds["has_origin"]:
            cells.append(fmt_err(origin))
        cells.append(f"{rel_rms(model, ds['h']):.3e}")
        if noisy:
            cells.append(f"{rel_rms(model, ds['h_exact']):.3e}")
        cells.append(f"{abs_rms_norm(model, ds['h']):.3e}")
        cells.append(f"{r['d']:.6g}")
        is_truth = label == "true"
        cells.append("—" if is_truth else str(r["iterations"]))
        cells.append("—" if is_truth else f"{r['fit_ms']:.3f}")
        cells.append("—" if is_truth else f"{r['process_ms']:.3f}")
        if is_truth or label.startswith("skrf") or skrf_ms is None:
            cells.append("—")
        else:
            cells.append(f"{skrf_ms / r['fit_ms']:.3g}x" if r["fit_ms"] > 0 else "inf")
        print("| " + " | ".join(cells) + " |")
    for label, r in rows:
        for w in r.get("warnings", []):
            print(f"\n{label} warning: {w}")
        if r.get("own_rms") is not None:
            model = eval_model(ds["f"], r["poles"], r["residues"], r["d"])
            mine = rel_rms(model, ds["h"])
            if abs(r["own_rms"] - mine) > 1e-6 + 1e-3 * mine:
                print(f"\nnote: {label} reports rms_error {r['own_rms']:.6e}, recomputed here {mine:.6e}")
    ours = [(label, r) for label, r in rows if label.startswith("ours")]
    skrf_row = next((r for label, r in rows if label.startswith("skrf")), None)
    if ours and skrf_row:
        like = next(((l, r) for l, r in ours if "uniform" in l and ("none" in l or not ds["has_origin"])),
                    next(((l, r) for l, r in ours if "uniform" in l), ours[0]))
        l, r = like
        print(f"\nSpeed ratio skrf/ours (like-for-like: {l} vs skrf, best of runs): "
              f"fit only {skrf_row['fit_ms'] / r['fit_ms']:.3g}x "
              f"({skrf_row['fit_ms']:.3f} ms vs {r['fit_ms']:.3f} ms); "
              f"skrf vector_fit call vs whole stewart process {skrf_row['process_ms'] / r['process_ms']:.3g}x "
              f"({skrf_row['process_ms']:.3f} ms vs {r['process_ms']:.3f} ms)")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("stewart")
    ap.add_argument("--skrf-only", action="store_true", help="do not run `stewart fit` (skrf side alone)")
    ap.add_argument("--repeats", type=int, default=5, help="runs per tool and data set; best time is reported")
    ap.add_argument("--motor-origin", default="fitted,prescribed",
                    help="comma-separated --origin-pole modes for our fit of the motor data (one row each)")
    ap.add_argument("--init-spacing", default="log", choices=["log", "lin"], help="skrf initial pole spacing")
    ap.add_argument("--keep-csv", metavar="DIR", help="write the CSVs to DIR instead of a temp directory")
    ap.add_argument("--noise", type=float, default=0.01,
                    help="relative noise level of data sets 3 and 4 (0 skips them); default 0.01")
    ap.add_argument("--write-reference", metavar="DIR",
                    help="write the data sets' CSVs and scikit-rf's fits to DIR (the CLI tests' reference)")
    args = ap.parse_args()
    if args.write_reference:
        args.keep_csv = args.write_reference
    reference = {"scikit-rf": skrf.__version__, "numpy": np.__version__,
                 "method": f"skrf.VectorFitting.vector_fit(parameter_type='s', fit_constant=True, "
                           f"fit_proportional=False, init_pole_spacing='{args.init_spacing}'), uniform weighting",
                 "sets": []}

    if not args.skrf_only and not os.access(args.stewart, os.X_OK):
        sys.exit(f"{args.stewart}: not an executable (build it, or pass --skrf-only)")

    print(f"scikit-rf {skrf.__version__}, numpy {np.__version__}; skrf init_pole_spacing='{args.init_spacing}', "
          f"fit_constant=True, fit_proportional=False; best of {args.repeats} runs each. "
          "skrf weighting is uniform (no option for anything else); ours default is relative (1/|H|).")
    sets = [motor_set(), resonant_set()]
    if args.noise > 0:
        sets.append(resonant_set(noise=args.noise))
        sets.append(with_noise(motor_set(), args.noise, SEED, "4. Motor (data set 1)", "motor_noisy"))

    tmp = None
    outdir = args.keep_csv
    if outdir:
        os.makedirs(outdir, exist_ok=True)
    else:
        tmp = tempfile.TemporaryDirectory(prefix="vf_compare_")
        outdir = tmp.name
    try:
        for ds in sets:
            csv = os.path.join(outdir, f"{ds['key']}.csv")
            write_csv(csv, ds["f"], ds["h"])
            truth = dict(poles=ds["poles"], residues=ds["residues"], d=ds["d"])
            rows = [("true", truth)]
            n_poles = len(ds["poles"])
            if not args.skrf_only:
                origins = args.motor_origin.split(",") if ds["has_origin"] else ["none"]
                for weight in ("relative", "uniform"):
                    for origin in origins:
                        label = f"ours, {weight}" + (f", origin {origin}" if ds["has_origin"] else "")
                        rows.append((label, ours_fit(args.stewart, csv, n_poles, weight, origin, args.repeats)))
            theirs = skrf_fit(ds, args.repeats, args.init_spacing)
            rows.append(("skrf, uniform (only option)", theirs))
            report(ds, rows)
            reference["sets"].append({
                "name": ds["name"], "csv": f"{ds['key']}.csv", "n_real": ds["n_real"], "n_cmplx": ds["n_cmplx"],
                "has_origin": ds["has_origin"],
                "poles": [{"re": float(p.real), "im": float(p.imag)} for p in theirs["poles"]],
                "residues": [{"re": float(r.real), "im": float(r.imag)} for r in theirs["residues"]],
                "d": theirs["d"], "iterations": theirs["iterations"]})
        if args.write_reference:
            path = os.path.join(args.write_reference, "skrf_vector_fit.json")
            with open(path, "w") as fh:
                json.dump(reference, fh, indent=1)
                fh.write("\n")
            print(f"\nwrote {path}")
    finally:
        if tmp:
            tmp.cleanup()


if __name__ == "__main__":
    main()
