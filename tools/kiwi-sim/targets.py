"""The control targets for one parameter file, as a Markdown table (docs/control.md).

    /usr/bin/python3 tools/kiwi-sim/targets.py KIWI_SIM PARAMS.csv [--long-run]

Runs kiwi-sim once per figure (--json) and prints each figure with the
kiwi-sim arguments that produced it. --long-run adds the hour at top speed.
"""
import json
import subprocess
import sys


def run(sim, params, *args):
    cmd = [sim, "--params", params, "--json", *args]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return json.loads(out), " ".join(args)


def main():
    sim, params = sys.argv[1:3]
    long_run = "--long-run" in sys.argv[3:]
    rows = []

    def row(target, figure, *runs):
        rows.append((target, figure, "; ".join("`" + a + "`" for _, a in runs)))

    m, a = run(sim, params, "--controller", "mimo", "--scenario", "step-combined")
    p, b = run(sim, params, "--controller", "pi", "--scenario", "step-combined")
    row("step-combined: twist-direction error, MIMO ≤ 5°, ≥ 5× better than PI at the same rise time",
        "MIMO %.2f° vs PI %.1f° (%.0f×); rise %.3f s vs %.3f s"
        % (m["twist_direction_error_deg"], p["twist_direction_error_deg"],
           p["twist_direction_error_deg"] / max(m["twist_direction_error_deg"], 1e-9),
           m["rise_time_twist_s"], p["rise_time_twist_s"]), (m, a), (p, b))
    m, a = run(sim, params, "--controller", "mimo", "--scenario", "step-saturating")
    c, b = run(sim, params, "--controller", "mimo", "--scenario", "step-saturating", "--saturation", "clip")
    row("step-saturating: direction error ≤ 1° (direction-preserving), clipping beside it",
        "%.2f° (twist %.2f°); clipping %.1f° (twist %.1f°)"
        % (m["direction_error_deg"], m["twist_direction_error_deg"], c["direction_error_deg"],
           c["twist_direction_error_deg"]), (m, a), (c, b))
    m, a = run(sim, params, "--controller", "mimo", "--scenario", "rotating-frame")
    o, b = run(sim, params, "--controller", "mimo", "--scenario", "rotating-frame", "--rotating-ff", "off")
    row("rotating-frame: with feedforward unwanted η̇ ≤ 0.01 m/s, direction error ≤ 5°; without it",
        "with %.4f m/s, %.2f°; without %.4f m/s, %.2f°"
        % (m["peak_unwanted"], m["direction_error_deg"], o["peak_unwanted"], o["direction_error_deg"]),
        (m, a), (o, b))
    m, a = run(sim, params, "--controller", "mimo", "--scenario", "mismatch")
    p, b = run(sim, params, "--controller", "pi", "--scenario", "mismatch")
    row("mismatch: no steady-state error; unwanted motion of both",
        "steady-state max error MIMO %.1e, PI %.1e; unwanted MIMO %.4f, PI %.4f"
        % (max(abs(x) for x in m["steady_state_error"]), max(abs(x) for x in p["steady_state_error"]),
           m["peak_unwanted"], p["peak_unwanted"]), (m, a), (p, b))
    f, a = run(sim, params, "--controller", "mimo", "--scenario", "step-combined", "--scalar", "float")
    x, b = run(sim, params, "--controller", "mimo", "--scenario", "step-combined", "--scalar", "fixed")
    s, c = run(sim, params, "--controller", "mimo", "--scenario", "standstill", "--scalar", "fixed")
    row("fixed point: closed-loop RMS twist error within 1 % of float; standstill limit cycle ≤ 1 count",
        "RMS %.5f vs %.5f (%+.3f %%); standstill %.0f counts peak-to-peak"
        % (x["rms_twist_error"], f["rms_twist_error"],
           100.0 * (x["rms_twist_error"] / f["rms_twist_error"] - 1.0), s["standstill_count_peak"]),
        (f, a), (x, b), (s, c))
    if long_run:
        f, a = run(sim, params, "--controller", "mimo", "--scenario", "long-run", "--scalar", "float")
        d, b = run(sim, params, "--controller", "mimo", "--scenario", "long-run")
        row("long-run: float speed-estimate error after one hour no worse than after one second",
            "float %.5f rad/s (1 s after settling, t = %.1f s) → %.5f rad/s (1 h); double %.5f → %.5f"
            % (f["speed_estimate_rms_start_rad_s"], f["speed_estimate_start_s"],
               f["speed_estimate_rms_end_rad_s"], d["speed_estimate_rms_start_rad_s"],
               d["speed_estimate_rms_end_rad_s"]), (f, a), (d, b))
    print("| target | %s | kiwi-sim arguments |" % params.split("/")[-1])
    print("| --- | --- | --- |")
    for target, figure, args in rows:
        print("| %s | %s | %s |" % (target, figure, args))


if __name__ == "__main__":
    main()
