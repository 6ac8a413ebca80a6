"""MIMO vs per-wheel PI, side by side: kiwi-sim --plot writes both CSVs and calls this."""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def load(path):
    data = np.genfromtxt(path, delimiter=",", names=True)
    return data


def main():
    mimo_csv, pi_csv, out_png, title = sys.argv[1:5]
    runs = [("MIMO (observer + LQR)", load(mimo_csv)), ("per-wheel cascaded PI", load(pi_csv))]
    fig, axes = plt.subplots(4, 2, figsize=(12, 10), sharex=True, sharey="row")
    for col, (name, d) in enumerate(runs):
        t = d["t_s"]
        ax = axes[0][col]
        for key, label in (("xi", "ξ̇ m/s"), ("eta", "η̇ m/s")):
            ax.plot(t, d[key], label=label)
            ax.plot(t, d["ref_" + key], "--", color="gray", linewidth=0.8)
        ax.set_title(name)
        ax.legend(loc="best")
        ax.grid(True)
        ax = axes[1][col]
        ax.plot(t, d["omega"], label="ω rad/s", color="tab:green")
        ax.plot(t, d["ref_omega"], "--", color="gray", linewidth=0.8)
        ax.legend(loc="best")
        ax.grid(True)
        ax = axes[2][col]
        for k in (1, 2, 3):
            ax.plot(t, d["u%d" % k], label="u%d V" % k)
        ax.legend(loc="best")
        ax.grid(True)
        ax = axes[3][col]
        for k in (1, 2, 3):
            ax.plot(t, d["i%d" % k], label="i%d A" % k)
        ax.set_xlabel("t [s]")
        ax.legend(loc="best")
        ax.grid(True)
    fig.suptitle("kiwi-sim " + title)
    fig.tight_layout()
    fig.savefig(out_png, dpi=64)


if __name__ == "__main__":
    main()
