#!/usr/bin/python3
"""Plots a kiwi-ctl CSV recording: commanded vs driven path, and the twists.

usage: plot_run.py RUN.csv OUT.png [TRUTH.csv]

The commanded path integrates the commanded body twist in the global frame
at the reported heading; the driven path is the drive's odometry
pose (OdometryPose frames); TRUTH.csv (kiwi-plant --csv) adds the simulated
robot's true path. Twists: commanded vs EstimatedTwist, per component.
Drawn by gnuplot (Debian's gnuplot-nox, pngcairo terminal): a tenth of the
install of python3-matplotlib, whose dependencies (SciPy, Pythran, Boost
headers) were most of the demo's set-up time on a fresh machine.
"""

import csv
import math
import os
import subprocess
import sys
import tempfile


def load(path):
    with open(path, newline="", encoding="utf-8") as stream:
        rows = list(csv.DictReader(stream))
    if not rows:
        sys.exit(f"{path}: no samples")
    return {key: [float(row[key]) for row in rows] for key in rows[0]}


def commanded_path(data):
    # The commanded body twist integrated at the robot's reported heading:
    # where the commands would have taken it had the twist been tracked exactly.
    x, y = [data["pose_x_m"][0]], [data["pose_y_m"][0]]
    t = data["t_s"]
    for k in range(1, len(t)):
        dt = t[k] - t[k - 1]
        xi, eta = data["cmd_xi_m_s"][k - 1], data["cmd_eta_m_s"][k - 1]
        heading = data["pose_heading_rad"][k - 1]
        c, s = math.cos(heading), math.sin(heading)
        x.append(x[-1] + (c * xi - s * eta) * dt)
        y.append(y[-1] + (s * xi + c * eta) * dt)
    return x, y


def write_columns(path, *columns):
    with open(path, "w", encoding="utf-8") as stream:
        for row in zip(*columns):
            stream.write(" ".join("%.6g" % value for value in row) + "\n")


def gnuplot_script(out_png, work, have_truth):
    path_plots = [
        f"'{work}/commanded.dat' with lines dt 2 lc rgb 'gray40' title 'commanded (integrated twist)'",
        f"'{work}/driven.dat' with lines lw 2 lc rgb '#1f77b4' title 'driven (drive odometry)'",
    ]
    if have_truth:
        path_plots.append(f"'{work}/truth.dat' with lines dt 3 lw 2 lc rgb '#2ca02c' title 'driven (plant truth)'")
    lines = [
        "set terminal pngcairo size 1200,700 font ',10'",
        f"set output '{out_png}'",
        "set multiplot",
        "set grid",
        "set key top left box opaque",
        # Left: the path, equal scales on both axes.
        "set origin 0,0; set size 0.52,1",
        "set size ratio -1",
        "set title 'path in the global frame'",
        "set xlabel 'x / m'; set ylabel 'y / m'",
        "plot " + ", ".join(path_plots),
        "set size noratio",
        "set key top right box opaque",
    ]
    # Right: the three twist components, commanded vs estimated.
    panels = (("2", "5", "ξ̇ / m/s", "body twist"), ("3", "6", "η̇ / m/s", ""), ("4", "7", "ω / rad/s", ""))
    for row, (cmd, est, label, title) in enumerate(panels):
        lines += [
            f"set origin 0.52,{0.66 - 0.33 * row:.2f}; set size 0.48,0.34",
            f"set title '{title}'",
            "set xlabel '" + ("drive time / s" if row == 2 else "") + "'",
            f"set ylabel '{label}'",
            ("unset key" if row > 0 else "set key top right box opaque"),
            f"plot '{work}/twist.dat' using 1:{cmd} with lines dt 2 lc rgb 'gray40' title 'commanded', "
            f"'' using 1:{est} with lines lw 2 lc rgb '#ff7f0e' title 'estimated'",
        ]
    lines.append("unset multiplot")
    return "\n".join(lines) + "\n"


def main():
    if len(sys.argv) not in (3, 4):
        sys.exit(__doc__)
    data = load(sys.argv[1])
    out_png = os.path.abspath(sys.argv[2])
    with tempfile.TemporaryDirectory(prefix="kiwi-plot.") as work:
        write_columns(f"{work}/commanded.dat", *commanded_path(data))
        write_columns(f"{work}/driven.dat", data["pose_x_m"], data["pose_y_m"])
        have_truth = len(sys.argv) == 4
        if have_truth:
            truth = load(sys.argv[3])
            write_columns(f"{work}/truth.dat", truth["x_m"], truth["y_m"])
        write_columns(f"{work}/twist.dat", data["t_s"], data["cmd_xi_m_s"], data["cmd_eta_m_s"],
                      data["cmd_omega_rad_s"], data["est_xi_m_s"], data["est_eta_m_s"], data["est_omega_rad_s"])
        result = subprocess.run(["gnuplot"], input=gnuplot_script(out_png, work, have_truth), text=True,
                                capture_output=True, check=False)
        if result.returncode != 0:
            sys.exit(f"plot: gnuplot failed: {result.stderr.strip()}")
    print(f"plot: wrote {sys.argv[2]}")


if __name__ == "__main__":
    main()
