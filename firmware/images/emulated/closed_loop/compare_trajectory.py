#!/usr/bin/python3
"""Runs the closed-loop scenario on the target and on the host and compares.

    compare_trajectory.py --target "scripts/run-qemu MACHINE IMAGE.elf" \
                          --reference "closed_loop_reference float" [--target-log FILE] \
                          (--exact | --tolerance speed=...,current=...,voltage=...,twist=...)
    compare_trajectory.py --check-log FILE --worst-tick-ceiling N [--mean-tick-ceiling M]
                          [--worst-can-poll-ceiling P]

Both must report 'closed-loop: passed' (no fault, no bad input, state
operation_enabled at the end) and exit 0. Their 'trace' lines (tick, state,
wheel speeds rad/s, currents A, applied voltages V, body twist) and the
'result' line are compared: --exact requires identical text (fixed point),
--tolerance bounds the absolute difference of each column group (float, whose
rounding differs: the target fuses multiply-adds, the host does not). Prints
the largest difference per group and the target's 'instructions' lines, and
the wall time of each run. --target-log keeps the target's output; the second
form reads such a log and fails if the worst whole tick exceeds N instructions,
the mean M, or the worst CAN poll P (deterministic under -icount shift=0, so a
regression fails).
"""
import argparse
import os
import re
import shlex
import subprocess
import sys
import time

# Columns of a trace line: "trace", tick, state, then three of each group.
GROUPS = {"speed": range(3, 6), "current": range(6, 9), "voltage": range(9, 12), "twist": range(12, 15)}


def run(command):
    arguments = shlex.split(command)
    if not os.path.exists(arguments[0]):
        return 127, [], f"error: {arguments[0]} does not exist (build the host preset first: scripts/test does)"
    start = time.monotonic()
    completed = subprocess.run(arguments, capture_output=True, text=True)
    print(f"{arguments[0]}: {time.monotonic() - start:.1f} s wall time")
    return completed.returncode, completed.stdout.splitlines(), completed.stderr


WHOLE_TICK = re.compile(r"^instructions whole tick.*: mean (\d+) worst (\d+) ")
CAN_POLL = re.compile(r"^instructions CAN poll.*: mean (\d+) worst (\d+) ")


def check_ceiling(log, worst_ceiling, mean_ceiling, worst_poll_ceiling=None):
    with open(log, encoding="utf-8") as file:
        lines = file.read().splitlines()
    sections = {"whole tick": WHOLE_TICK, "CAN poll": CAN_POLL}
    counts = {}
    for section, pattern in sections.items():
        found = [(int(m.group(1)), int(m.group(2))) for m in map(pattern.match, lines) if m]
        if len(found) != 1:
            print(f"error: {log} has {len(found)} {section} lines, expected 1")
            return 1
        counts[section] = found[0]
    ok = True
    for section, name, value, ceiling in (("whole tick", "worst", counts["whole tick"][1], worst_ceiling),
                                          ("whole tick", "mean", counts["whole tick"][0], mean_ceiling),
                                          ("CAN poll", "worst", counts["CAN poll"][1], worst_poll_ceiling)):
        if ceiling is None:
            continue
        verdict = "within" if value <= ceiling else "ABOVE"
        print(f"{name} {section} {value} instructions: {verdict} the ceiling of {ceiling}")
        ok = ok and value <= ceiling
    return 0 if ok else 1


def lines_with(prefix, lines):
    return [line for line in lines if line.startswith(prefix + " ")]


def parse_tolerance(text):
    tolerance = {}
    for item in text.split(","):
        name, value = item.split("=")
        if name not in GROUPS:
            raise SystemExit(f"unknown tolerance group {name}; groups: {', '.join(GROUPS)}")
        tolerance[name] = float(value)
    missing = set(GROUPS) - set(tolerance)
    if missing:
        raise SystemExit(f"tolerance missing for {', '.join(sorted(missing))}")
    return tolerance


def compare_numeric(target, reference, tolerance):
    worst = {name: (0.0, None) for name in GROUPS}
    errors = []
    for target_line, reference_line in zip(target, reference):
        t, r = target_line.split(), reference_line.split()
        if len(t) != len(r) or t[:3] != r[:3]:
            errors.append(f"tick/state differ:\n  target    {target_line}\n  reference {reference_line}")
            continue
        for name, columns in GROUPS.items():
            for column in columns:
                difference = abs(float(t[column]) - float(r[column]))
                if difference > worst[name][0]:
                    worst[name] = (difference, int(t[1]))
                if difference > tolerance[name]:
                    errors.append(f"{name} differs by {difference:g} > {tolerance[name]:g} at tick {t[1]}:\n"
                                  f"  target    {target_line}\n  reference {reference_line}")
    for name, (difference, tick) in worst.items():
        where = f" (tick {tick})" if tick is not None else ""
        print(f"largest {name} difference: {difference:g}{where}, tolerance {tolerance[name]:g}")
    return errors


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--target", help="command running the target image")
    parser.add_argument("--reference", help="command running the host reference")
    parser.add_argument("--target-log", help="file to keep the target's output in")
    parser.add_argument("--perturb-target", action="store_true",
                        help="add 0.1 rad/s to one wheel speed of the target's middle trace line "
                             "(proves a departure fails the comparison)")
    parser.add_argument("--check-log", help="target output to check against --worst-tick-ceiling")
    parser.add_argument("--worst-tick-ceiling", type=int)
    parser.add_argument("--mean-tick-ceiling", type=int)
    parser.add_argument("--worst-can-poll-ceiling", type=int)
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--exact", action="store_true")
    mode.add_argument("--tolerance", type=parse_tolerance)
    arguments = parser.parse_args()
    if arguments.check_log:
        if arguments.worst_tick_ceiling is None:
            parser.error("--check-log needs --worst-tick-ceiling")
        return check_ceiling(arguments.check_log, arguments.worst_tick_ceiling, arguments.mean_tick_ceiling,
                             arguments.worst_can_poll_ceiling)
    if not arguments.target or not arguments.reference or not (arguments.exact or arguments.tolerance):
        parser.error("--target, --reference and --exact or --tolerance are required")

    ok = True
    runs = {}
    for name, command in (("target", arguments.target), ("reference", arguments.reference)):
        status, lines, stderr = run(command)
        runs[name] = lines
        if name == "target" and arguments.target_log:
            with open(arguments.target_log, "w", encoding="utf-8") as file:
                file.write("\n".join(lines) + "\n")
        if name == "target" and arguments.perturb_target:
            trace = [k for k, line in enumerate(lines) if line.startswith("trace ")]
            if trace:
                k = trace[len(trace) // 2]
                columns = lines[k].split()
                columns[3] = f"{float(columns[3]) + 0.1:.5f}"
                lines[k] = " ".join(columns)
                print(f"perturbed target line: {lines[k]}")
        passed = any(line.startswith("closed-loop: passed") for line in lines)
        print(f"{name}: exit status {status}, {len(lines_with('trace', lines))} trace lines, "
              f"{'passed' if passed else 'NOT passed'}")
        for line in lines:
            if not line.startswith("trace "):
                print(f"  {name}| {line}")
        if status != 0 or not passed:
            print(stderr)
            ok = False

    target_trace, reference_trace = lines_with("trace", runs["target"]), lines_with("trace", runs["reference"])
    if not target_trace or len(target_trace) != len(reference_trace):
        print(f"error: {len(target_trace)} target trace lines, {len(reference_trace)} reference lines")
        return 1
    target_result, reference_result = lines_with("result", runs["target"]), lines_with("result", runs["reference"])
    if target_result != reference_result:
        print(f"error: result lines differ:\n  target    {target_result}\n  reference {reference_result}")
        ok = False

    if arguments.exact:
        mismatches = [(t, r) for t, r in zip(target_trace, reference_trace) if t != r]
        if mismatches:
            print(f"error: {len(mismatches)} of {len(target_trace)} trace lines differ; first:\n"
                  f"  target    {mismatches[0][0]}\n  reference {mismatches[0][1]}")
            ok = False
        else:
            print(f"all {len(target_trace)} trace lines bit-identical")
    else:
        errors = compare_numeric(target_trace, reference_trace, arguments.tolerance)
        for error in errors[:5]:
            print(f"error: {error}")
        ok = ok and not errors
    print("trajectories match" if ok else "trajectories DO NOT match")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
