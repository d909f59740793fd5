#!/usr/bin/env python3
"""The claims rules of experiment_report.py on hand-made summaries (docs/evaluation.md).

Time to feasibility is a mean over reached episodes only: a method that rarely reaches
feasible service, measured on few seeds, must not be judged faster for it.
Usage: check_experiment_claims.py <path to apps/skyrelay-learn>
"""
import sys

sys.path.insert(0, sys.argv[1])
import experiment_report as er  # noqa: E402

METHODS = {"raw": ("raw", 5136), "pca-64": ("pca", 64), "ae-64": ("ae", 64), "vae-64": ("vae", 64)}


def summary(ttf):
    """ttf: method -> (steps mean, lo, hi, n seeds, reached share mean, lo, hi)."""
    rows = []
    for m, (repr_, latent) in METHODS.items():
        def row(metric, mean, lo, hi, n):
            rows.append({"method": m, "repr": repr_, "latent": str(latent), "metric": metric, "mean": str(mean),
                         "ci95_lo": str(lo), "ci95_hi": str(hi), "n": str(n)})
        for metric in ("avg_served", "peak_served", "normalised_return"):
            row(metric, 1.0, 0.5, 1.5, 5)
        steps, lo, hi, n, reached, rlo, rhi = ttf[m]
        row("ttf_one_steps", steps, lo, hi, n)
        row("ttf_one_reached", reached, rlo, rhi, 5)
    return er.Summary(rows)


def verdict(s, prefix):
    return next(v for name, _, v in er.claims(s, 64) if name.startswith(prefix))


failures = []


def expect(what, got, want):
    if got != want:
        failures.append(f"{what}: got '{got}', expected '{want}'")


vae_slow = (294, 200, 383, 5, 0.67, 0.6, 0.75)
raw_slow = (300, 250, 350, 5, 0.6, 0.5, 0.7)
# The committed quick run's case: "faster" from 2 seeds that reached feasibility at all.
few = (167, 139, 195, 2, 0.33, 0.2, 0.45)
s = summary({"raw": raw_slow, "pca-64": few, "ae-64": few, "vae-64": vae_slow})
expect("(d), 2 seeds", verdict(s, "(d)"), "inconclusive (CI overlap)")
expect("(f), 2 seeds", verdict(s, "(f)"), "inconclusive (CI overlap)")
# Faster on enough seeds, but reaching feasibility less often: no verdict either.
rare = (167, 139, 195, 5, 0.33, 0.2, 0.45)
s = summary({"raw": raw_slow, "pca-64": rare, "ae-64": rare, "vae-64": vae_slow})
expect("(d), reached less often", verdict(s, "(d)"), "inconclusive (CI overlap)")
# Faster on enough seeds and reaching it as often: confirmed; slower: refuted.
fast = (167, 139, 195, 5, 0.7, 0.6, 0.8)
s = summary({"raw": raw_slow, "pca-64": fast, "ae-64": fast, "vae-64": vae_slow})
expect("(d), faster", verdict(s, "(d)"), "confirmed")
raw_fast = (100, 90, 110, 5, 0.7, 0.6, 0.8)
s = summary({"raw": raw_fast, "pca-64": fast, "ae-64": fast, "vae-64": vae_slow})
expect("(f), slower than raw", verdict(s, "(f)"), "refuted")
# Slower, but reaching feasibility more often: not refuted.
often = (294, 200, 383, 5, 0.95, 0.9, 1.0)
s = summary({"raw": raw_fast, "pca-64": often, "ae-64": often, "vae-64": often})
expect("(f), slower but reaching it more often", verdict(s, "(f)"), "inconclusive (CI overlap)")

for f in failures:
    print("FAIL", f)
print(f"{len(failures)} failure(s)")
sys.exit(1 if failures else 0)
