"""Notebook-style: the noise study of §6.2 at several noise levels, plotted with matplotlib.

Each `ts.study("noise", ...)` call is `trifocal-servo study noise` (the same dict as its
study.json); the GIL is released while it runs, on every core.

    pip install matplotlib
    python examples/study_plot.py [out.png] [runs]
"""

import sys

import matplotlib

matplotlib.use("Agg")  # files only; drop this line in a notebook
import matplotlib.pyplot as plt

import trifocal_servo as ts

out = sys.argv[1] if len(sys.argv) > 1 else "noise_study.png"
runs = int(sys.argv[2]) if len(sys.argv) > 2 else 20
methods = ["trifocal", "2.5d", "ibvs", "pbvs"]
sigmas = [0.25, 0.5, 1.0, 2.0]

# %% run: one study per noise level, the same seed for each
results = {s: ts.study("noise", noise_px=s, runs=runs, methods=methods) for s in sigmas}

# %% tabulate: the final translation error (mean over the runs that kept every point) of each
# arm; the study adds "trifocal-eq3" and "trifocal-eq3-paper-selection" (the paper's linear
# estimator, with either selection of Algorithm 2) and "trifocal-real-points" beside "trifocal".
# An arm whose every run lost a point has no mean (None).
arms = sorted(results[sigmas[0]]["methods"])


def mean(study, arm, what):
    value = study["methods"][arm][what]["mean"]
    return float("nan") if value is None else value


print("sigma_px " + " ".join(f"{m:>28}" for m in arms))
for s, study in results.items():
    print(f"{s:8} " + " ".join(f"{mean(study, m, 'e_t_m'):28.4f}" for m in arms))

# %% plot (NaN: no point drawn)
fig, (ax_t, ax_r) = plt.subplots(1, 2, figsize=(10, 3.8), constrained_layout=True)
for m in arms:
    ax_t.plot(sigmas, [mean(results[s], m, "e_t_m") for s in sigmas], "o-", label=m)
    ax_r.plot(sigmas, [mean(results[s], m, "e_r_rad") for s in sigmas], "o-", label=m)
for ax, what in ((ax_t, "translation error eT (m)"), (ax_r, "rotation error eR (rad)")):
    ax.set(xlabel="pixel noise sigma (px)", ylabel=what, xscale="log", yscale="log")
    ax.grid(True, which="both", alpha=0.3)
ax_t.legend(fontsize=7)
scenario = results[sigmas[0]]["config"]["scenario"]
fig.suptitle(f"Noise study (§6.2) on {scenario}, {runs} runs per level")
fig.savefig(out, dpi=120)
print(f"wrote {out}")
