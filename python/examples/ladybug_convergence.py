"""Adjusts Ladybug (a BAL problem) with sba and plots the convergence.

    python3 ladybug_convergence.py [problem-49-7776-pre.txt] [out.png]

The callback records each iteration's cost; the plot shows the mean
squared reprojection error per observation against the iteration and the
time, with and without a robust cost (docs/python.md)."""
import sys

import matplotlib
matplotlib.use("Agg")  # a file, no window
import matplotlib.pyplot as plt

import sba

path = sys.argv[1] if len(sys.argv) > 1 else "problem-49-7776-pre.txt"
out = sys.argv[2] if len(sys.argv) > 2 else "ladybug.png"
cameras, points, cam_index, point_index, observations = sba.read_bal(path)
nobs = len(observations)

fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
for label, robust in (("squared error", None), ("Huber, 2 px", ("huber", 2.0))):
    history = []
    cams, pts, res = sba.adjust(cameras, points, cam_index, point_index,
                                observations, model="bal", robust=robust,
                                callback=history.append)
    print("%s: %d iterations, %s; mean squared error %.6g -> %.6g px^2, "
          "%.2f s" % (label, res.iterations, res.stop_text,
                      res.initial_sqerror / nobs, res.final_sqerror / nobs,
                      res.time_total))
    err = [it.sqerror / nobs for it in history]
    ax1.semilogy([it.iteration for it in history], err, marker=".",
                 label=label)
    ax2.semilogy([it.elapsed for it in history], err, marker=".",
                 label=label)
ax1.set_xlabel("iteration")
ax2.set_xlabel("seconds")
for ax in (ax1, ax2):
    ax.set_ylabel("mean squared error, px$^2$")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
fig.suptitle("Ladybug (49 cameras, 7776 points): sba.adjust")
fig.tight_layout()
fig.savefig(out, dpi=80)
print("wrote", out)
