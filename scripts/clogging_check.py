#!/usr/bin/env python3
"""Tables of docs/clogging.md from the run folders of clogging sweeps (studies/clogging-*.ini).

Usage: scripts/clogging_check.py SWEEP_DIR [SWEEP_DIR ...]

One row per condition (the run folder name without its _rNNN realisation), pooling the
avalanches.csv of its runs, with the estimators of summary.json (docs/outputs.md): mean size of
the clogged avalanches and s/sqrt(n), Kaplan-Meier J50 with Greenwood's error, mean arch size
and s/sqrt(n), mean side-to-side fraction, and the runs' CPU seconds (summary.json cpu_seconds).
Under local restarts a row of size 0 is a failed trigger (docs/model.md): folders written before
that rule have such rows, and they are dropped here (the current program retries the trigger
and records none). Then the exponential tail: the complementary distribution P(S >= s) of the
clogged sizes fitted by least squares as ln P = a - s / s0 over s >= its median, with the
coefficient of determination R^2 of that semi-log line (straight: R^2 near 1), and the
coefficient of variation (1 for an exponential with s0 = mean). Also the arch's y_cm (mean,
s/sqrt(n) and largest, units of d) and the side-to-side fraction with s/sqrt(n).

A second table follows each series of one shape and restart over three or more apertures D:
ln(<s> + 1) at each D with its error (err(<s>) / (<s> + 1)), and the curvature test of
"ln(<s> + 1) linear in D^2": the middle aperture's value minus the straight line through the
first and last (in D^2), with its error; positive means growing less than linearly.
"""
import csv
import json
import math
import os
import re
import sys


def km_j(sizes, censored, n_cut=50):
    """Kaplan-Meier P(s < n_cut) and Greenwood's error (as sf_size_summary_of)."""
    n = len(sizes)
    if n == 0:
        return float("nan"), float("nan")
    surv, green = 1.0, 0.0
    for t in sorted({s for s, c in zip(sizes, censored) if not c and s < n_cut}):
        r = sum(1 for s in sizes if s >= t)
        d = sum(1 for s, c in zip(sizes, censored) if not c and s == t)
        surv *= 1.0 - d / r
        if r > d:
            green += d / (r * (r - d))
    if max(sizes) < n_cut and any(c and s == max(sizes) for s, c in zip(sizes, censored)):
        return float("nan"), float("nan")
    return 1.0 - surv, (surv * math.sqrt(green) if surv > 0 else 0.0)


def mean_se(x):
    if not x:
        return float("nan"), float("nan")
    m = sum(x) / len(x)
    if len(x) < 2:
        return m, float("nan")
    var = sum((v - m) ** 2 for v in x) / (len(x) - 1)
    return m, math.sqrt(var / len(x))


def tail_fit(sizes):
    """Least-squares ln P(S >= s) = a - s / s0 over the distinct sizes s >= the median."""
    if len(sizes) < 10:
        return float("nan"), float("nan")
    xs = sorted(sizes)
    med = xs[len(xs) // 2]
    pts = []
    for s in sorted(set(xs)):
        if s < med:
            continue
        p = sum(1 for v in xs if v >= s) / len(xs)
        pts.append((s, math.log(p)))
    if len(pts) < 3:
        return float("nan"), float("nan")
    n = len(pts)
    mx = sum(p[0] for p in pts) / n
    my = sum(p[1] for p in pts) / n
    sxx = sum((p[0] - mx) ** 2 for p in pts)
    sxy = sum((p[0] - mx) * (p[1] - my) for p in pts)
    syy = sum((p[1] - my) ** 2 for p in pts)
    if sxx == 0 or syy == 0:
        return float("nan"), float("nan")
    slope = sxy / sxx
    r2 = sxy * sxy / (sxx * syy)
    return -1.0 / slope if slope < 0 else float("inf"), r2


def fmt(v, digits=3):
    if v is None or (isinstance(v, float) and (math.isnan(v) or math.isinf(v))):
        return "-"
    return f"{v:.{digits}g}"


def main(dirs):
    groups = {}
    for top in dirs:
        runs = os.path.join(top, "runs")
        for name in sorted(os.listdir(runs)) if os.path.isdir(runs) else []:
            d = os.path.join(runs, name)
            summ = os.path.join(d, "summary.json")
            if not os.path.exists(summ):
                continue
            with open(summ) as f:
                s = json.load(f)
            restart = s["config"]["protocol"]["restart"]
            key = (os.path.basename(os.path.normpath(top)), re.sub(r"_r\d+$", "", name), restart)
            g = groups.setdefault(key, {"runs": 0, "cpu": 0.0, "rows": [], "failed": 0,
                                        "d": s["config"]["silo"]["d"],
                                        "D": s["config"]["silo"]["aperture"],
                                        "shape": s["config"]["grains"]["shape"]})
            g["runs"] += 1
            g["cpu"] += s.get("cpu_seconds") or float("nan")
            with open(os.path.join(d, "avalanches.csv")) as f:
                for row in csv.DictReader(f):
                    size = int(row["size"])
                    if restart == "local" and size == 0 and row["end"] == "clogged":
                        g["failed"] += 1
                        continue
                    g["rows"].append(row)
    print("| sweep | condition | restart | runs | avalanches (censored) | failed triggers dropped "
          "| <s> +- err | J50 +- err | arch size +- err | side-to-side +- err | y_cm +- err (max), d "
          "| tail s0 (R^2) | CV | CPU s (per avalanche) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    series = {}
    for (sweep, cond, restart), g in sorted(groups.items()):
        rows = g["rows"]
        sizes = [int(r["size"]) for r in rows]
        cens = [r["end"] != "clogged" for r in rows]
        clogged = [s for s, c in zip(sizes, cens) if not c]
        m, m_se = mean_se(clogged)
        j, j_se = km_j(sizes, cens)
        arch = [float(r["arch_size"]) for r in rows if r["arch_size"]]
        a, a_se = mean_se(arch)
        sts = [float(r["side_to_side_fraction"]) for r in rows if r["side_to_side_fraction"]]
        st, st_se = mean_se(sts)
        ycm = [float(r["arch_ycm"]) / g["d"] for r in rows if r["arch_ycm"]]
        y, y_se = mean_se(ycm)
        s0, r2 = tail_fit(clogged)
        cv = (math.sqrt(sum((v - m) ** 2 for v in clogged) / (len(clogged) - 1)) / m
              if len(clogged) > 1 and m > 0 else float("nan"))
        n = len(rows)
        print(f"| {sweep} | {cond} | {restart} | {g['runs']} | {n} ({sum(cens)}) | {g['failed']} "
              f"| {fmt(m)} +- {fmt(m_se, 2)} | {fmt(j)} +- {fmt(j_se, 2)} "
              f"| {fmt(a)} +- {fmt(a_se, 2)} | {fmt(st, 2)} +- {fmt(st_se, 1)} "
              f"| {fmt(y)} +- {fmt(y_se, 2)} ({fmt(max(ycm) if ycm else float('nan'))}) "
              f"| {fmt(s0)} ({fmt(r2, 2)}) "
              f"| {fmt(cv, 2)} | {fmt(g['cpu'], 3)} ({fmt(g['cpu'] / n if n else float('nan'), 2)}) |")

        series.setdefault((sweep, g["shape"], restart), []).append((g["D"], m, m_se, len(clogged)))
    print()
    print("| sweep | shape | restart | D (clogged avalanches): ln(<s> + 1) +- err "
          "| middle minus chord +- err |")
    print("|---|---|---|---|---|")
    for (sweep, shape, restart), pts in sorted(series.items()):
        pts.sort()
        if len(pts) < 3:
            continue
        ln = [(D, math.log(m + 1.0), se / (m + 1.0), n) for D, m, se, n in pts]
        cells = ", ".join(f"{D:g} ({n}): {fmt(v)} +- {fmt(e, 2)}" for D, v, e, n in ln)
        (d0, v0, e0, _), (d1, v1, e1, _) = ln[0], ln[-1]
        dev = []
        for D, v, e, _ in ln[1:-1]:
            w = (D * D - d0 * d0) / (d1 * d1 - d0 * d0)
            err = math.sqrt(e * e + ((1 - w) * e0) ** 2 + (w * e1) ** 2)
            dev.append(f"D = {D:g}: {fmt(v - ((1 - w) * v0 + w * v1))} +- {fmt(err, 2)}")
        print(f"| {sweep} | {shape} | {restart} | {cells} | {'; '.join(dev)} |")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
