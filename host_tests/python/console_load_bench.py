#!/usr/bin/python3
"""Benchmark: how much telemetry the web console carries from bus to page.

The simulated drive (fake_drive.py, python-can's virtual bus, in this process)
sends EstimatedTwist, WheelSpeeds and DiagnosticsInput every PERIOD ms; the
console serves it; headless Chromium holds the page open for SECONDS and
reports frames, sequence gaps, dropped batches and JS heap every 5 s. Prints
figures, asserts nothing (the slcan bridge to the real drive carries far less,
docs/hil.md).

usage: console_load_bench.py [--period-ms 1] [--seconds 60]
"""

import argparse
import json
import os
import queue
import subprocess
import sys
import threading
import uuid
from pathlib import Path

HERE = Path(__file__).resolve().parent
SOURCE = HERE.parents[1]
sys.path.insert(0, str(SOURCE / "tools" / "kiwidrive"))
sys.path.insert(0, str(HERE))
import kiwidrive  # noqa: E402
from kiwidrive import console  # noqa: E402
from fake_drive import FakeDrive  # noqa: E402


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--period-ms", type=float, default=1.0)
    parser.add_argument("--seconds", type=int, default=60)
    args = parser.parse_args()
    channel = "kiwidrive-bench-" + uuid.uuid4().hex
    fake = FakeDrive(channel, telemetry_period_s=args.period_ms / 1000)
    network = kiwidrive.Network(channel, interface="virtual")
    drive = network.drive(1, heartbeat_timeout_s=10)
    drive.wait_heartbeat()
    ready = queue.Queue()
    threading.Thread(target=console.serve, args=(network, drive), kwargs={"port": 0, "ready": ready.put},
                     daemon=True).start()
    url = ready.get(timeout=30)
    received_before = network.frames_received
    browser = subprocess.run(["node", str(HERE / "console_load_bench.cjs"), url, str(args.seconds)],
                             env=dict(os.environ, NODE_PATH=str(SOURCE / "tools/kiwidrive/web/node_modules")),
                             capture_output=True, text=True)
    samples = [json.loads(line) for line in browser.stdout.splitlines() if line.startswith("{")]
    for sample in samples:
        print(sample)
    if browser.returncode != 0 or len(samples) < 2:
        print(browser.stdout, browser.stderr)
        return 1
    first, last = samples[0], samples[-1]
    span = last["t_s"] - first["t_s"]
    print(f"period {args.period_ms} ms: bus {(network.frames_received - received_before) / (span or 1):.0f} frames/s "
          f"into this process over the page's life; page {(last['frames'] - first['frames']) / span:.0f} frames/s, "
          f"{last['gaps']} sequence gaps, {last['dropped']} batches dropped, "
          f"JS heap {first['heap_mb']:.1f} -> {last['heap_mb']:.1f} MB over {span} s")
    network.close()
    fake.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
