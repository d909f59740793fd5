#!/usr/bin/env python3
"""The claims rules of experiment_report.py on hand-made summaries (docs/evaluation.md),
and its run-times table on hand-made timings.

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


INCONCLUSIVE = "inconclusive (CI overlap)"
# (steps mean, lo, hi, seeds, reached share mean, lo, hi)
vae_slow = (294, 200, 383, 5, 0.67, 0.6, 0.75)
raw_slow = (300, 250, 350, 5, 0.6, 0.5, 0.7)
raw_fast = (100, 90, 110, 5, 0.7, 0.6, 0.8)
few = (167, 139, 195, 2, 0.33, 0.2, 0.45)    # the committed quick run's centroid: 2 of 5 seeds reached
rare = (167, 139, 195, 5, 0.33, 0.2, 0.45)   # faster, but reaching feasibility less often
fast = (167, 139, 195, 5, 0.7, 0.6, 0.8)     # faster, reaching it as often
often = (294, 200, 383, 5, 0.95, 0.9, 1.0)   # slower, but reaching it more often
CASES = [  # (what, raw, pca-64 and ae-64, vae-64, claim, verdict)
    ("2 seeds", raw_slow, few, vae_slow, "(d)", INCONCLUSIVE),
    ("2 seeds", raw_slow, few, vae_slow, "(f)", INCONCLUSIVE),
    ("reached less often", raw_slow, rare, vae_slow, "(d)", INCONCLUSIVE),
    ("faster", raw_slow, fast, vae_slow, "(d)", "confirmed"),
    ("slower than raw", raw_fast, fast, vae_slow, "(f)", "refuted"),
    ("slower but reaching it more often", raw_fast, often, often, "(f)", INCONCLUSIVE),
]

failures = []
for what, raw, pca_ae, vae, claim, want in CASES:
    got = verdict(summary({"raw": raw, "pca-64": pca_ae, "ae-64": pca_ae, "vae-64": vae}), claim)
    if got != want:
        failures.append(f"{claim}, {what}: got '{got}', expected '{want}'")


# (b) compares the VAE with raw and the other representations at d_z = 64 only: a larger VAE
# that does better is claim (e)'s business, not a refutation of (b).
rows = []
for m, repr_, latent, ret in [("raw", "raw", 5136, 0.1), ("pca-64", "pca", 64, 0.2), ("ae-64", "ae", 64, 0.2),
                              ("vae-64", "vae", 64, 0.5), ("vae-128", "vae", 128, 0.9)]:
    for metric, mean, half in [("avg_served", 1.0, 0.5), ("peak_served", 1.0, 0.5), ("normalised_return", ret, 0.05),
                               ("ttf_one_steps", 200, 50), ("ttf_one_reached", 0.7, 0.1)]:
        rows.append({"method": m, "repr": repr_, "latent": str(latent), "metric": metric, "mean": str(mean),
                     "ci95_lo": str(mean - half), "ci95_hi": str(mean + half), "n": "5"})
sizes = er.Summary(rows)
for claim, want in [("(b)", "confirmed"), ("(e)", "refuted")]:
    got = verdict(sizes, claim)
    if got != want:
        failures.append(f"{claim}, a larger VAE does better: got '{got}', expected '{want}'")


def timing(job, repr_, train_s, resumed):
    return {"job": job, "repr": repr_, "train_s": str(train_s), "encoder_fit_s": "1", "cql_steps_per_s": "100",
            "eval_s": "2", "resumed": "1" if resumed else "0"}


# Three VAE jobs, one resumed: the table counts all three, averages the two whole ones.
# A kind whose only job was resumed is averaged over it.
lines, rates = er.run_times([timing("vae-64-s0", "vae", 10, False), timing("vae-64-s1", "vae", 20, False),
                             timing("vae-64-s2", "vae", 3, True), timing("raw-s0", "raw", 4, True)], None)
rows = {line.split(" | ")[0].lstrip("| "): line for line in lines if line.startswith("| ") and "---" not in line}
TIMING_CASES = [
    ("vae row", rows.get("vae", "").startswith("| vae | 3 (2 timed whole) | 15.0 |")),
    ("raw row", rows.get("raw", "").startswith("| raw | 1 | 4.0 |")),
    ("vae rate over 2 jobs", rates["vae"][3] == 2),
    ("resumed jobs named", any("2 job(s) resumed" in line and "vae-64-s2" in line for line in lines)),
]
for what, ok in TIMING_CASES:
    if not ok:
        failures.append(f"run times: {what}: {lines}")

for f in failures:
    print("FAIL", f)
print(f"{len(failures)} failure(s) in {len(CASES) + len(TIMING_CASES) + 2} cases")
sys.exit(1 if failures else 0)
