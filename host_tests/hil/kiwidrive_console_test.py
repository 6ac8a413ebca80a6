#!/usr/bin/python3
"""The web console in a real browser against kiwi-fw + kiwi-plant (lock-step HIL).

CAN exists only inside user-mode-linux and Chromium only runs on the host:
`scripts/with-vcan --slcan` runs the drive and its plant inside UML and brings
vcan0 out as an slcan pseudo-terminal; on the host this process opens that
as its CAN channel and serves the console from it (console.serve, what
`kiwidrive ui` runs), and console_browser.cjs drives the page in headless
Chromium. The bridge carries a few hundred frames/s out of UML, so only the
frames a host receives cross it (KIWI_SLCAN_FILTERS, from the generated
table), not the lock-step link's three frames a tick, and the telemetry
periods are lowered first. Every wait is on reported state.

usage: kiwidrive_console_test.py BUILD_DIR SOURCE_DIR SCREENSHOT.png
"""

import os
import queue
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from hil_env import FW, PARAMS, PLANT, SOURCE
SCREENSHOT = Path(sys.argv[3]).resolve()
import kiwidrive  # noqa: E402
from kiwidrive import console  # noqa: E402
from kiwidrive import protocol  # noqa: E402

WEB = SOURCE / "tools/kiwidrive/web"
WAIT_S = 120.0
# Fewer frames through the bridge: the estimated twist the test follows at 20 ms, the rest slower.
TELEMETRY_PERIODS_MS = {"twist_period_ms": 20, "wheel_speed_period_ms": 50, "current_period_ms": 50,
                        "voltage_period_ms": 50, "pose_period_ms": 50, "bus_timing_period_ms": 500,
                        "diagnostics_period_ms": 500}


def wait_for(path, what, process):
    deadline = time.monotonic() + WAIT_S
    while not path.exists():
        if process.poll() is not None or time.monotonic() > deadline:
            sys.exit(f"FAIL: {what} did not happen ({'exited' if process.poll() is not None else 'timeout'})")
        time.sleep(0.05)


def main():
    if not (WEB / "node_modules/playwright-core").is_dir():
        sys.exit(f"FAIL: {WEB}/node_modules is missing: run scripts/setup")
    started = time.monotonic()
    work = Path(tempfile.mkdtemp(prefix="kiwi-console."))
    fw, plant, params = FW, PLANT, PARAMS
    inside = work / "inside.sh"
    inside.write_text(f"""#!/bin/bash
# Inside UML: the lock-step pair on vcan0 until the host is done.
cd {work}
{fw} --params {params} --write-gains gains.txt >/dev/null
{fw} --can vcan0 --plant hil --params {params} --gains gains.txt --flash flash.bin >fw.log 2>&1 &
until grep -q 'kiwi-fw: node' fw.log; do sleep 0.05; done
{plant} --can vcan0 --params {params} >plant.log 2>&1 &
: >inside-ready
until [ -f host-done ]; do sleep 0.1; done
kill %1 %2; wait
""")
    inside.chmod(0o755)
    pts_file = work / "pts"
    host_frames = " ".join(f"{m['base']:03X}:{protocol.BASE_ID_MASK:03X}" for m in protocol.table.MESSAGES
                           if "Host" in m["receivers"])
    uml = subprocess.Popen([str(SOURCE / "scripts/with-vcan"), "--slcan", str(inside)],
                           env=dict(os.environ, KIWI_SLCAN_PTS_FILE=str(pts_file), KIWI_SLCAN_FILTERS=host_frames))
    network = None
    try:
        wait_for(pts_file, "the slcan bridge", uml)
        wait_for(work / "inside-ready", "kiwi-fw + kiwi-plant inside UML", uml)
        pts = pts_file.read_text().strip()
        print(f"bridge {pts} after {time.monotonic() - started:.1f} s", flush=True)
        # The pseudo-terminal goes away when its one opener closes it: this process
        # keeps it open and serves the console (what `kiwidrive ui` runs) from it.
        network = kiwidrive.Network(pts)
        drive = network.drive(1, heartbeat_timeout_s=WAIT_S, state_timeout_s=WAIT_S, parameter_timeout_s=5)
        drive.wait_heartbeat()
        for name, period_ms in TELEMETRY_PERIODS_MS.items():
            drive.params.write(name, period_ms)
        ready = queue.Queue()
        threading.Thread(target=console.serve, args=(network, drive), kwargs={"port": 0, "ready": ready.put},
                         daemon=True).start()
        url = ready.get(timeout=WAIT_S)
        print(f"console at {url} after {time.monotonic() - started:.1f} s", flush=True)
        browser = subprocess.run(["node", str(SOURCE / "host_tests/hil/console_browser.cjs"), url, str(SCREENSHOT)],
                                 env=dict(os.environ, NODE_PATH=str(WEB / "node_modules")), timeout=WAIT_S * 2)
        print(f"total {time.monotonic() - started:.1f} s wall", flush=True)
        return browser.returncode
    finally:
        if network is not None:
            network.close()  # before UML halts and the pseudo-terminal goes away
        (work / "host-done").touch()
        try:
            uml.wait(60)
        except subprocess.TimeoutExpired:
            uml.terminate()
        for name in ("fw.log", "plant.log"):
            if (work / name).exists():
                print(f"--- {name}\n{(work / name).read_text()[-2000:]}")


if __name__ == "__main__":
    sys.exit(main())
