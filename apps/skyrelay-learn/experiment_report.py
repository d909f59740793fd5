#!/usr/bin/env python3
"""Figures 2-5 and REPORT.md of a skyrelay experiment folder, from its CSVs.

`skyrelay experiment` runs this after collecting; it can be rerun by hand:
    python3 experiment_report.py --dir results/

Reads profile.toml, data/dataset.json, summary.csv, results.csv, episodes.csv and
timings.csv; writes fig2_coverage.png, fig3_breakdown.png, fig4_time_to_feasible.png,
fig5_latent_ablation.png and REPORT.md (each atomically: temp file, then rename).
The claims table follows fixed rules on the 95 % bootstrap CIs (docs/evaluation.md).
"""
import argparse
import csv
import math
import os
import tomllib
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

BASELINES = ["random", "centroid", "coverage", "oracle", "oracle-steer", "oracle-standing"]
REPR_LABEL = {"raw": "raw", "pca": "PCA", "ae": "AE", "vae": "VAE"}


def atomic_write(path, text):
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def save_fig(fig, path):
    tmp = path + ".tmp.png"
    fig.savefig(tmp, dpi=130, bbox_inches="tight")
    plt.close(fig)
    os.replace(tmp, path)


def fnum(s):
    return float("nan") if s in ("nan", "") else float(s)


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


class Summary:
    def __init__(self, rows):
        self.rows = {(r["method"], r["metric"]): r for r in rows}
        self.methods = []
        self.repr = {}
        self.latent = {}
        for r in rows:
            if r["method"] not in self.methods:
                self.methods.append(r["method"])
                self.repr[r["method"]] = r["repr"]
                self.latent[r["method"]] = int(r["latent"])

    def get(self, method, metric):
        r = self.rows[(method, metric)]
        return fnum(r["mean"]), fnum(r["ci95_lo"]), fnum(r["ci95_hi"]), int(r["n"])

    def learned(self):
        return [m for m in self.methods if self.repr[m] != "baseline"]

    def baselines(self):
        return [m for m in self.methods if self.repr[m] == "baseline"]


def fmt_ci(s, method, metric, digits=3):
    mean, lo, hi, n = s.get(method, metric)
    if math.isnan(mean):
        return "n/a"
    return f"{mean:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]"


def compare_less(s, a, b, metric):
    """'less' if a's CI lies wholly below b's, 'greater' if wholly above, else 'overlap'."""
    ma, la, ha, _ = s.get(a, metric)
    mb, lb, hb, _ = s.get(b, metric)
    if any(math.isnan(x) for x in (ha, lb, la, hb)):
        return "undefined"
    if ha < lb:
        return "less"
    if la > hb:
        return "greater"
    return "overlap"


MIN_TTF_SEEDS = 3


def compare_faster(s, a, b):
    """Time to >= 1 user served: 'yes' if a is faster than b, 'no' if slower, else 'open'.

    The steps are a mean over the reached episodes only, so a method that rarely reaches
    feasibility can look fast. A verdict needs both methods' step CIs over at least
    MIN_TTF_SEEDS seeds (seeds with no reached episode drop out of them), the step CIs
    apart, and the faster method not reaching feasibility less often (its reached-share
    CI not wholly below the other's)."""
    n_a, n_b = s.get(a, "ttf_one_steps")[3], s.get(b, "ttf_one_steps")[3]
    if min(n_a, n_b) < MIN_TTF_SEEDS:
        return "open"
    steps = compare_less(s, a, b, "ttf_one_steps")
    reached = compare_less(s, a, b, "ttf_one_reached")
    if steps == "less" and reached != "less":
        return "yes"
    if steps == "greater" and reached != "greater":
        return "no"
    return "open"


def ttf_evidence(s, m):
    n = s.get(m, "ttf_one_steps")[3]
    reached = s.get(m, "ttf_one_reached")[0]
    return f"{m} {fmt_ci(s, m, 'ttf_one_steps', 1)} over {n} seeds (reached {reached:.2f})"


def combine(results):
    """All 'yes' -> confirmed; any 'no' -> refuted; else inconclusive."""
    if results and all(r == "yes" for r in results):
        return "confirmed"
    if any(r == "no" for r in results):
        return "refuted"
    return "inconclusive (CI overlap)"


def claims(s, main_dz):
    learned = s.learned()
    if learned and all(s.get(m, "peak_served")[2] == 0 for m in learned):
        # No learned run served anyone: every comparison between them is between zeros.
        why = "no learned run served any user in any evaluation episode (peak served 0 for every seed)"
        names = ["(a) raw-state CQL has the lowest average and peak served", "(b) CQL+VAE is best overall",
                 "(c) PCA is competitive", "(d) AE/PCA reach feasibility faster than VAE",
                 f"(e) d_z = {main_dz} is the best trade-off", "(f) latent policies reach feasible service faster than raw"]
        return [(n, why, "inconclusive (CI overlap)") for n in names]
    latent_main = [m for m in learned if s.latent[m] == main_dz]
    out = []
    have = lambda m: m in s.methods  # noqa: E731

    def ev(m, metric, digits=3):
        return f"{m} {fmt_ci(s, m, metric, digits)}"

    # (a) raw has the lowest average and peak served.
    if have("raw") and latent_main:
        res, evid = [], []
        for metric in ("avg_served", "peak_served"):
            for m in latent_main:
                c = compare_less(s, "raw", m, metric)
                res.append("yes" if c == "less" else ("no" if c == "greater" else "open"))
            evid.append(metric + ": " + "; ".join(ev(m, metric, 2) for m in ["raw"] + latent_main))
        out.append(("(a) raw-state CQL has the lowest average and peak served", " / ".join(evid), combine(res)))
    # (b) VAE best overall (CS-FUB-normalised return): against the other representations,
    # raw and PCA/AE at the same d_z; the latent sizes are claim (e)'s question.
    vae = f"vae-{main_dz}"
    if have(vae):
        others = [m for m in learned if m != vae and (s.repr[m] == "raw" or s.latent[m] == main_dz)]
        res = []
        for m in others:
            c = compare_less(s, m, vae, "normalised_return")
            res.append("yes" if c == "less" else ("no" if c == "greater" else "open"))
        out.append((f"(b) CQL+VAE is best overall (normalised return, vs raw and the other representations at "
                    f"d_z = {main_dz})",
                    "; ".join(ev(m, "normalised_return") for m in [vae] + others), combine(res)))
    # (c) PCA competitive: not significantly below the best learned method.
    pca = f"pca-{main_dz}"
    if have(pca):
        best = max(learned, key=lambda m: s.get(m, "normalised_return")[0])
        c = compare_less(s, pca, best, "normalised_return") if best != pca else "overlap"
        verdict = "refuted" if c == "less" else ("confirmed" if c in ("overlap", "greater") else "inconclusive (CI overlap)")
        out.append(("(c) PCA is competitive (its normalised-return CI reaches the best learned run's)",
                    f"{ev(pca, 'normalised_return')}; best {ev(best, 'normalised_return')}", verdict))
    # (d) AE and PCA reach feasibility faster than VAE (time to >= 1 user, steps).
    ae = f"ae-{main_dz}"
    if have(vae) and have(ae) and have(pca):
        res = [compare_faster(s, m, vae) for m in (ae, pca)]
        out.append(("(d) AE/PCA reach feasibility faster than VAE (steps to >= 1 user served, reached episodes)",
                    "; ".join(ttf_evidence(s, m) for m in (ae, pca, vae)), combine(res)))
    # (e) d_z = main is the best trade-off: per representation, main_dz not beaten by another size.
    res, evid = [], []
    for r in ("pca", "ae", "vae"):
        sizes = sorted(s.latent[m] for m in learned if s.repr[m] == r)
        if main_dz not in sizes or len(sizes) < 2:
            continue
        main = f"{r}-{main_dz}"
        for d in sizes:
            if d == main_dz:
                continue
            c = compare_less(s, f"{r}-{d}", main, "normalised_return")
            res.append("yes" if c == "less" else ("no" if c == "greater" else "open"))
        evid.append(f"{REPR_LABEL[r]}: " + ", ".join(
            f"{d}: {fmt_ci(s, f'{r}-{d}', 'normalised_return')}" for d in sizes))
    if evid:
        out.append((f"(e) d_z = {main_dz} is the best trade-off (its normalised return beats the other sizes)",
                    "; ".join(evid), combine(res)))
    # (f) latent policies reach feasible service faster than raw.
    if have("raw") and latent_main:
        res = [compare_faster(s, m, "raw") for m in latent_main]
        out.append(("(f) latent policies reach feasible service faster than raw (steps to >= 1 user served)",
                    "; ".join(ttf_evidence(s, m) for m in ["raw"] + latent_main), combine(res)))
    return out


def gap_table(episodes, methods, s):
    """Markdown lines: per method, the share of all its evaluation steps (every episode of every
    seed) with optimality gap g = N* - N_srv, from episodes.csv's gap_histogram column."""
    counts = {}
    for e in episodes:
        if not e.get("gap_histogram"):
            return []  # written by a version without the column
        h = [int(v) for v in e["gap_histogram"].split(";")]
        acc = counts.setdefault(e["method"], [0] * len(h))
        for g, v in enumerate(h):
            acc[g] += v
    width = max((len(h) for h in counts.values()), default=0)
    if width == 0:
        return []
    lines = ["\nOptimality gap N* - N_srv, share of all evaluation steps (every episode of every seed):\n",
             "| method | " + " | ".join(f"gap {g}" for g in range(width)) + " |", "|---|" + "---|" * width]
    for m in methods:
        h = counts.get(m)
        if not h:
            continue
        total = sum(h) or 1
        lines.append(f"| {method_label(s, m)} | " + " | ".join(f"{100 * v / total:.1f} %" for v in h) + " |")
    return lines


def method_label(s, m):
    if s.repr[m] == "baseline":
        return m
    if s.repr[m] == "raw":
        return "CQL raw"
    return f"CQL {REPR_LABEL[s.repr[m]]} {s.latent[m]}"


def fig_coverage(s, methods, path):
    metrics = [("avg_served", "Average served users", "users"), ("peak_served", "Peak served users", "users"),
               ("normalised_return", "CS-FUB-normalised return", "fraction of N*")]
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.8))
    colors = ["#7f7f7f" if s.repr[m] == "baseline" else "#1f77b4" for m in methods]
    for ax, (metric, title, unit) in zip(axes, metrics):
        means, err = [], [[], []]
        for m in methods:
            mean, lo, hi, _ = s.get(m, metric)
            means.append(0 if math.isnan(mean) else mean)
            err[0].append(0 if math.isnan(lo) else mean - lo)
            err[1].append(0 if math.isnan(hi) else hi - mean)
        ax.bar(range(len(methods)), means, yerr=err, color=colors, capsize=3)
        ax.set_xticks(range(len(methods)))
        ax.set_xticklabels([method_label(s, m) for m in methods], rotation=60, ha="right", fontsize=8)
        ax.set_title(title)
        ax.set_ylabel(unit)
        ax.grid(axis="y", alpha=0.3)
    fig.legend(handles=[plt.Rectangle((0, 0), 1, 1, color="#1f77b4"), plt.Rectangle((0, 0), 1, 1, color="#7f7f7f")],
               labels=["CQL (learned)", "baseline"], loc="upper right")
    fig.suptitle("Coverage per method: mean over seeds, bars = bootstrap 95 % CI")
    save_fig(fig, path)


def fig_breakdown(s, methods, path):
    fig, axes = plt.subplots(1, 2, figsize=(14, 4.8), sharey=True)
    parts = [(["csfub_full", "csfub_partial", "csfub_none"], ["all U achievable", "some achievable", "none achievable"],
              "CS-FUB breakdown (what the bound allows)"),
             (["served_all", "served_some", "served_none"], ["all U served", "some served", "none served"],
              "Realised breakdown (what the policy achieved)")]
    colors = ["#2ca02c", "#ffbf00", "#d62728"]
    for ax, (keys, labels, title) in zip(axes, parts):
        bottom = [0.0] * len(methods)
        for k, lab, c in zip(keys, labels, colors):
            vals = [100 * max(0.0, s.get(m, k)[0]) for m in methods]
            ax.bar(range(len(methods)), vals, bottom=bottom, color=c, label=lab)
            bottom = [b + v for b, v in zip(bottom, vals)]
        ax.set_xticks(range(len(methods)))
        ax.set_xticklabels([method_label(s, m) for m in methods], rotation=60, ha="right", fontsize=8)
        ax.set_title(title)
        ax.set_ylabel("share of evaluation steps, %")
        ax.legend(fontsize=8, loc="lower right")
    save_fig(fig, path)


def fig_ttf(s, episodes, methods, path, horizon):
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.8), sharey=True)
    for ax, (key, title) in zip(axes, [("ttf_one", "Time to >= 1 user served"),
                                       ("ttf_all", "Time to all achievable users served")]):
        for m in methods:
            rows = [e for e in episodes if e["method"] == m and e[key + "_achievable"] == "1"]
            if not rows:
                continue
            steps = sorted(int(e[key + "_steps"]) for e in rows if int(e[key + "_steps"]) >= 0)
            n = len(rows)
            xs, ys = [0], [0.0]
            for i, v in enumerate(steps):
                xs += [v, v]
                ys += [ys[-1], (i + 1) / n]
            xs.append(horizon)  # censored episodes never arrive within the episode
            ys.append(len(steps) / n)
            style = "--" if s.repr[m] == "baseline" else "-"
            ax.step(xs, ys, where="post", linestyle=style, label=method_label(s, m))
        ax.set_title(title + "\n(episodes where it is achievable; lines at 0 never reach it)", fontsize=10)
        ax.set_xlabel("steps since episode start (1 step = 1 s)")
        ax.set_xlim(0, horizon)
        ax.set_ylabel("fraction of episodes reached by then")
        ax.set_ylim(0, 1.02)
        ax.grid(alpha=0.3)
    axes[1].legend(fontsize=7, loc="lower right")
    save_fig(fig, path)


def fig_ablation(s, path):
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    for ax, (metric, title, unit) in zip(axes, [("normalised_return", "CS-FUB-normalised return", "fraction of N*"),
                                                ("avg_served", "Average served users", "users")]):
        for r, marker in (("pca", "s"), ("ae", "^"), ("vae", "o")):
            ms = sorted((s.latent[m], m) for m in s.learned() if s.repr[m] == r)
            if not ms:
                continue
            xs = [d for d, _ in ms]
            vals = [s.get(m, metric) for _, m in ms]
            ax.errorbar(xs, [v[0] for v in vals], yerr=[[v[0] - v[1] for v in vals], [v[2] - v[0] for v in vals]],
                        marker=marker, capsize=3, label=f"CQL {REPR_LABEL[r]}")
        if "raw" in s.methods:
            mean, lo, hi, _ = s.get("raw", metric)
            if not math.isnan(mean):
                ax.axhline(mean, color="k", linestyle=":", label="CQL raw (no latent)")
                ax.axhspan(lo, hi, color="k", alpha=0.08)
        dims = sorted({s.latent[m] for m in s.learned() if s.latent[m] > 0})
        if dims:
            ax.set_xticks(dims)
            ax.set_xlim(dims[0] * 0.8 - 1, dims[-1] * 1.1 + 1)
        ax.set_xlabel("latent dimension d_z")
        ax.set_ylabel(unit)
        ax.set_title(title + " vs d_z (bars: 95 % CI)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    save_fig(fig, path)


def run_times(timings, dataset):
    """The "Measured run times" section of REPORT.md from timings.csv rows: its lines, and
    the per-kind means (encoder fit s, CQL steps/s, eval s, jobs averaged) that the paper
    profile's cost is extrapolated from."""
    L = []
    # Jobs whose training was stopped and resumed are timed from the resume on: the means
    # leave them out where jobs of the same kind ran whole.
    resumed = [t["job"] for t in timings if t.get("resumed", "0") == "1"]
    by = defaultdict(list)
    for t in timings:
        by[t["repr"] if t["repr"] != "baseline" else "baseline"].append(t)
    jobs_of = {k: len(ts) for k, ts in by.items()}  # every job of the kind, resumed or not
    for k, ts in by.items():
        whole = [t for t in ts if t.get("resumed", "0") != "1"]
        if whole:
            by[k] = whole
    total_train = sum(float(t["train_s"]) for t in timings)
    total_eval = sum(float(t["eval_s"]) for t in timings)
    L.append("## Measured run times\n")
    L.append("| kind | jobs | train s / job | of it encoder fit s | CQL steps/s | eval s / job |")
    L.append("|---|---|---|---|---|---|")
    rates = {}
    for k in ("raw", "pca", "ae", "vae", "baseline"):
        ts = by.get(k)
        if not ts:
            continue
        n = len(ts)
        tr = sum(float(t["train_s"]) for t in ts) / n
        fit = sum(float(t["encoder_fit_s"]) for t in ts) / n
        sps = sum(float(t["cql_steps_per_s"]) for t in ts) / n
        ev = sum(float(t["eval_s"]) for t in ts) / n
        rates[k] = (fit, sps, ev, n)
        jobs = str(n) if n == jobs_of[k] else f"{jobs_of[k]} ({n} timed whole)"
        L.append(f"| {k} | {jobs} | {tr:.1f} | {fit:.1f} | {sps:.0f} | {ev:.1f} |")
    L.append(f"\nTotal: training {total_train / 60:.1f} min, evaluation {total_eval / 60:.1f} min"
             + (f", dataset {dataset['seconds'] / 60:.1f} min." if dataset else "."))
    if resumed:
        L.append(f"\n{len(resumed)} job(s) resumed a stopped training ({', '.join(resumed[:4])}"
                 + (", ..." if len(resumed) > 4 else "") + "): their times cover only the part after the "
                 "resume (timings.csv, `resumed`), and the per-job means above leave them out where other "
                 "jobs of their kind ran whole.")
    return L, rates


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--dir", required=True, help="experiment folder")
    a = ap.parse_args()
    d = a.dir
    with open(os.path.join(d, "profile.toml"), "rb") as f:
        profile = tomllib.load(f)
    with open(os.path.join(d, "profile.toml")) as f:
        profile_text = f.read()
    dataset = {}
    dj = os.path.join(d, "data", "dataset.json")
    if os.path.exists(dj):
        import json
        with open(dj) as f:
            dataset = json.load(f)
    s = Summary(read_csv(os.path.join(d, "summary.csv")))
    episodes = read_csv(os.path.join(d, "episodes.csv"))
    timings = read_csv(os.path.join(d, "timings.csv"))
    dims = sorted({s.latent[m] for m in s.learned() if s.latent[m] > 0})
    main_dz = 64 if 64 in dims else (dims[len(dims) // 2] if dims else 0)

    methods = s.learned() + s.baselines()
    fig_coverage(s, methods, os.path.join(d, "fig2_coverage.png"))
    fig_breakdown(s, methods, os.path.join(d, "fig3_breakdown.png"))
    ttf_methods = [m for m in s.learned() if s.repr[m] == "raw" or s.latent[m] == main_dz] + \
                  [m for m in ("centroid", "oracle", "oracle-standing") if m in s.methods]
    fig_ttf(s, episodes, ttf_methods, os.path.join(d, "fig4_time_to_feasible.png"), profile["eval_steps"])
    fig_ablation(s, os.path.join(d, "fig5_latent_ablation.png"))

    L = []
    L.append(f"# skyrelay experiment: profile `{profile.get('name')}`\n")
    L.append("CQL on raw, PCA, AE and VAE representations of the observations, evaluated greedily in the simulator "
             "(exact CS-FUB at every step) on held-out user trajectories, against the behaviour policies and the "
             "oracles. Every number is a mean over training seeds with its percentile-bootstrap 95 % CI "
             "(10,000 resamples); each seed also draws its own held-out episodes.\n")
    L.append("## Setup\n")
    L.append(f"- scenario `{profile['scenario']}`; dataset {profile['transitions']} transitions "
             f"(seed {profile['dataset_seed']}); {profile['seeds']} seeds; CQL {profile['cql_steps']} gradient steps "
             f"per run; AE/VAE {profile['encoder_epochs']} epochs on "
             f"{profile['fit_rows'] or 'all'} rows; {profile['eval_episodes']} evaluation episodes of "
             f"{profile['eval_steps']} steps per run.")
    if dataset:
        L.append(f"- dataset: {dataset['transitions']} transitions in {dataset['episodes']} episodes, "
                 f"{dataset['observation_dim']} dims, {dataset['file_bytes'] / 1e6:.1f} MB, generated in "
                 f"{dataset['seconds']:.0f} s.")
    L.append("")
    # Run times.
    lines, rates = run_times(timings, dataset)
    L += lines
    # Paper-profile cost from these rates.
    if profile.get("name") != "paper" and rates:
        paper = dict(transitions=320000, cql_steps=1000000, seeds=3, epochs=10, eval_episodes=10, eval_steps=600)
        fit_rows = profile["fit_rows"] or profile["transitions"]
        fit_scale = (paper["transitions"] * paper["epochs"]) / (fit_rows * profile["encoder_epochs"])
        ev_scale = (paper["eval_episodes"] * paper["eval_steps"]) / (profile["eval_episodes"] * profile["eval_steps"])
        L.append("\n### Cost of the paper profile (320k transitions, 10^6 CQL steps, d_z 32/64/128, 3 seeds)\n")
        L.append("Extrapolated from the rates measured above, not from a paper-sized run: CQL time = 10^6 / the "
                 "measured steps/s (a step's cost does not depend on the dataset's size); encoder fits scale with "
                 f"rows x epochs (x{fit_scale:.0f}); evaluation with episodes x steps (x{ev_scale:.1f}); the dataset "
                 "with its transitions. PCA's fit is a randomised SVD on at most 20k rows and is scaled the same way, "
                 "which overstates it.\n")
        L.append("| kind | runs | hours per run |")
        L.append("|---|---|---|")
        total_h = 0.0
        n_dims = 3
        for k in ("raw", "pca", "ae", "vae"):
            if k not in rates:
                continue
            fit, sps, ev, _ = rates[k]
            h = (fit * fit_scale + (paper["cql_steps"] / sps if sps > 0 else float("nan")) + ev * ev_scale) / 3600
            runs = paper["seeds"] * (1 if k == "raw" else n_dims)
            total_h += h * runs
            L.append(f"| {k} | {runs} | {h:.2f} |")
        if "baseline" in rates:
            h = rates["baseline"][2] * ev_scale / 3600
            runs = paper["seeds"] * len(BASELINES)
            total_h += h * runs
            L.append(f"| baselines | {runs} | {h:.2f} |")
        ds_h = dataset["seconds"] * paper["transitions"] / dataset["transitions"] / 3600 if dataset else 0.0
        L.append(f"\nTotal on one such machine: about {total_h + ds_h:.0f} h ({ds_h:.1f} h of it the dataset). "
                 + "With N shards (`--shard K/N`, each preparing or sharing the dataset): about "
                 + ", ".join(f"{n}: {total_h / n + ds_h:.1f} h" for n in (4, 16, 64)) + ".")
    L.append("")
    # Calibration.
    L.append("## Calibration\n")
    if "oracle-standing" in s.methods:
        L.append(f"- the standing oracle (UAV at p*(t) every step) scores a normalised return of "
                 f"{fmt_ci(s, 'oracle-standing', 'normalised_return', 6)}; it must be exactly 1.")
    worst = max((s.get(m, "normalised_return")[0] for m in methods if m != "oracle-standing"
                 and not math.isnan(s.get(m, "normalised_return")[0])), default=float("nan"))
    L.append(f"- the highest mean normalised return of any other policy: {worst:.4f} (N_srv <= N*(t) is checked at "
             "every step, so no policy can exceed 1).")
    L.append("")
    # Tables.
    L.append("## Results (mean [95 % CI] over seeds)\n")
    cols = [("avg_served", "avg served", 2), ("peak_served", "peak served", 2),
            ("normalised_return", "normalised return", 3), ("normalised_ratio", "undiscounted ratio", 3),
            ("avg_gap", "gap N*-N_srv", 2), ("ttf_one_steps", "steps to >=1 served", 0),
            ("ttf_one_reached", "reached >=1", 2), ("ttf_all_steps", "steps to all achievable", 0)]
    L.append("| method | " + " | ".join(c[1] for c in cols) + " |")
    L.append("|---|" + "---|" * len(cols))
    for m in methods:
        L.append(f"| {method_label(s, m)} | " + " | ".join(fmt_ci(s, m, k, dg) for k, _, dg in cols) + " |")
    L.append("\nFeasibility breakdown, share of evaluation steps (mean over seeds):\n")
    L.append("| method | CS-FUB full | partial | none | served all | some | none |")
    L.append("|---|---|---|---|---|---|---|")
    for m in methods:
        L.append(f"| {method_label(s, m)} | " + " | ".join(
            f"{100 * s.get(m, k)[0]:.1f} %" for k in ("csfub_full", "csfub_partial", "csfub_none", "served_all",
                                                      "served_some", "served_none")) + " |")
    L += gap_table(episodes, methods, s)
    L.append("")
    # Claims.
    L.append("## The paper's claims\n")
    L.append(f"Rules: learned methods are compared at d_z = {main_dz}; 'A below B' holds when A's 95 % CI lies "
             "wholly below B's, and fails when it lies wholly above; a claim is confirmed when every comparison it "
             "needs holds, refuted when one fails, and otherwise inconclusive. Time-to-feasible comparisons ((d), "
             f"(f)) also need both methods measured on at least {MIN_TTF_SEEDS} seeds that reached feasibility, "
             "and the faster one not reaching it less often (reached-share CIs). Nothing was tuned toward a claim.\n")
    if profile["seeds"] <= 3:
        L.append(f"With {profile['seeds']} seeds, each percentile-bootstrap '95 % CI' is the [min, max] of the seed "
                 f"values, which covers the seeds' median only {100 * (1 - 2 * 0.5 ** profile['seeds']):.0f} % of the "
                 "time (docs/evaluation.md).\n")
    L.append("| claim | measured evidence | verdict |")
    L.append("|---|---|---|")
    for c, e, v in claims(s, main_dz):
        L.append(f"| {c} | {e} | **{v}** |")
    L.append("")
    L.append("## Figures\n")
    for f, cap in (("fig1_csfub_map.png", "CS-FUB map of one held-out step: candidates, p*, served and unserved "
                                           "users, the tau_a contour of p*"),
                   ("fig2_coverage.png", "average served, peak served and CS-FUB-normalised return per method"),
                   ("fig3_breakdown.png", "feasibility breakdown per method"),
                   ("fig4_time_to_feasible.png", "CDF of time-to-feasible"),
                   ("fig5_latent_ablation.png", "latent-dimension ablation")):
        if os.path.exists(os.path.join(d, f)):
            L.append(f"![{cap}]({f})\n")
    L.append("## Resolved configs\n")
    L.append("profile.toml:\n\n```toml\n" + profile_text.strip() + "\n```\n")
    seen = set()
    for t in timings:
        r = t["repr"]
        if r == "baseline" or r in seen:
            continue
        seen.add(r)
        cfg = os.path.join(d, "runs", t["job"], "train", "config.toml")
        if os.path.exists(cfg):
            with open(cfg) as f:
                L.append(f"Training config of `{t['job']}`:\n\n```toml\n" + f.read().strip() + "\n```\n")
    atomic_write(os.path.join(d, "REPORT.md"), "\n".join(L) + "\n")


if __name__ == "__main__":
    main()
