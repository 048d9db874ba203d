"""Writes statsmodels' Ljung-Box statistics on fixed series as the reference the model tests hold
`calibrate::adequacy::ljung_box` to (crates/stewart-model/tests/model/reference/ljung_box.json).

Run by scripts/ljung_box_compare.sh, which makes its own venv with statsmodels. The series are
made here from a fixed seed and stored in the file with the statistics, so the Rust test needs no
Python: white noise, AR(1) at phi = 0.5 and 0.9, and a sine with noise (a hum), at several lags.
"""
import json
import sys

import numpy as np
import statsmodels
from statsmodels.stats.diagnostic import acorr_ljungbox


def series():
    rng = np.random.default_rng(20261224)
    n = 500
    white = rng.standard_normal(n)
    out = {"white": white}
    for phi in (0.5, 0.9):
        e = rng.standard_normal(n)
        x = np.zeros(n)
        for t in range(1, n):
            x[t] = phi * x[t - 1] + e[t]
        out[f"ar1_{phi}"] = x
    t = np.arange(n) * 1e-3
    out["hum"] = 0.3 * np.sin(2 * np.pi * 50 * t) + rng.standard_normal(n)
    return out


def main():
    path = sys.argv[1] if len(sys.argv) > 1 else "crates/stewart-model/tests/model/reference/ljung_box.json"
    cases = []
    for name, x in series().items():
        lags = [1, 5, 10, 20, 40]
        df = acorr_ljungbox(x, lags=lags, return_df=True)
        cases.append(
            {
                "name": name,
                "series": [float(v) for v in x],
                "lags": lags,
                "q": [float(v) for v in df["lb_stat"]],
                "p": [float(v) for v in df["lb_pvalue"]],
            }
        )
    doc = {
        "source": "statsmodels.stats.diagnostic.acorr_ljungbox",
        "statsmodels": statsmodels.__version__,
        "numpy": np.__version__,
        "cases": cases,
    }
    with open(path, "w") as f:
        json.dump(doc, f, indent=1)
    print(f"wrote {path}: {len(cases)} series, statsmodels {statsmodels.__version__}")


if __name__ == "__main__":
    main()
