#!/usr/bin/python3
"""Throughput of the slcan bridge of `scripts/with-vcan --slcan`, both ways.

The host opens the bridge's pseudo-terminal with python-can's slcan interface
(3 Mbaud, as a USB adapter); inside user-mode-linux cangen and candump work on
vcan0. Out of UML: cangen sends FRAMES numbered frames as fast as it can and
the host counts what arrives, in order; into UML: the host sends FRAMES
numbered frames as fast as the line takes them and candump counts them.
Prints frames/s and losses of each direction; exits 1 when fewer than
--min-fraction of the frames arrive (0 by default: a benchmark, not a check).

usage: slcan_throughput.py [--frames N] [--gap-ms G] [--min-fraction F]
"""

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import can

SOURCE = Path(__file__).resolve().parents[2]


def wait_for(path, timeout_s, what):
    deadline = time.monotonic() + timeout_s
    while not path.exists():
        if time.monotonic() > deadline:
            sys.exit(f"slcan_throughput: {what} did not happen within {timeout_s} s")
        time.sleep(0.05)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--frames", type=int, default=5000)
    parser.add_argument("--gap-ms", type=float, default=0.0, help="cangen gap between frames out of UML")
    parser.add_argument("--min-fraction", type=float, default=0.0)
    args = parser.parse_args()
    work = Path(tempfile.mkdtemp(prefix="slcan-throughput."))
    inside = work / "inside.sh"
    inside.write_text(f"""#!/bin/bash
# Inside UML: wait for the host, send {args.frames} numbered frames out, then count frames coming in.
until [ -f {work}/host-ready ]; do sleep 0.05; done
echo inside: start >&2
cangen vcan0 -I 123 -L 8 -D i -g {args.gap_ms} -n {args.frames}
: >{work}/out-done
candump -L vcan0,321:7FF >{work}/in.log &
dump=$!
sleep 0.3
: >{work}/dump-ready
until [ -f {work}/in-done ]; do sleep 0.05; done
sleep 1
kill $dump
echo "inside: done, $(wc -l <{work}/in.log) frames in" >&2
""")
    inside.chmod(0o755)
    pts_file = work / "pts"
    env = dict(os.environ, KIWI_SLCAN_PTS_FILE=str(pts_file))
    uml = subprocess.Popen([str(SOURCE / "scripts/with-vcan"), "--slcan", str(inside)], env=env)
    wait_for(pts_file, 120, "the slcan bridge")
    pts = pts_file.read_text().strip()
    bus = can.Bus(interface="slcan", channel=pts, ttyBaudrate=3000000, bitrate=1000000)
    (work / "host-ready").touch()

    received, out_of_order, first_s, last_s = 0, 0, None, None
    expected = 0
    while True:
        msg = bus.recv(timeout=2.0)
        if msg is None:
            if (work / "out-done").exists():
                break
            continue
        if msg.arbitration_id != 0x123:
            continue
        now = time.monotonic()
        first_s = first_s or now
        last_s = now
        if msg.data[0] != expected & 0xFF:
            out_of_order += 1
        expected = msg.data[0] + 1
        received += 1
    out_rate = received / (last_s - first_s) if received > 1 else 0.0
    print(f"out of UML: {received} of {args.frames} frames arrived ({args.frames - received} lost, "
          f"{out_of_order} gaps), {out_rate:.0f} frames/s")

    wait_for(work / "dump-ready", 60, "candump inside UML")
    start = time.monotonic()
    for i in range(args.frames):
        bus.send(can.Message(arbitration_id=0x321, data=i.to_bytes(4, "little") + bytes(4), is_extended_id=False))
    in_s = time.monotonic() - start
    bus.shutdown()  # before UML halts: closing writes to the line
    (work / "in-done").touch()
    uml.wait(120)
    lines = (work / "in.log").read_text().splitlines() if (work / "in.log").exists() else []
    numbers = [int.from_bytes(bytes.fromhex(line.split("#")[1][:8]), "little") for line in lines]
    gaps = sum(1 for a, b in zip(numbers, numbers[1:]) if b != a + 1)
    print(f"into UML: {len(numbers)} of {args.frames} frames arrived ({args.frames - len(numbers)} lost, "
          f"{gaps} gaps), sent at {args.frames / in_s:.0f} frames/s")
    fraction = min(received, len(numbers)) / args.frames
    return 0 if fraction >= args.min_fraction else 1


if __name__ == "__main__":
    sys.exit(main())
