#!/usr/bin/env bash
# HIL fault scenarios on a real SocketCAN bus, run under
# scripts/with-vcan: kiwi-fw in HIL mode, kiwi-plant in lock-step (paced to
# real time), kiwi-ctl commanding and watching the heartbeat.
#
# usage: fault_scenarios.sh BUILD_DIR SOURCE_DIR SCENARIO
#   cable-pulled   mid-motion, (a) the commander's frames stop at once (process
#                  killed): command_timeout, stop, hold (state fault, twist 0);
#                  (b) the plant's sensor frames stop (process stopped) in
#                  lock-step: the drive faults with hil_sensor_lost instead of
#                  waiting for ever, and keeps reporting; (c) after the plant
#                  is back and a fault reset, the drive follows a twist again
set -euo pipefail
build_dir="$1"
source_dir="$2"
scenario="$3"
# shellcheck source=hil_common.sh
. "$(dirname "${BASH_SOURCE[0]}")/hil_common.sh"

case "$scenario" in
  cable-pulled)
    start_drive hil
    start_plant

    # (a) The commander dies mid-motion: its frames stop at once.
    "$ctl" --can "$iface" enable twist 0.3 0 0.5 60 >"$work/ctl-a.log" 2>&1 &
    ctl_pid=$!
    pids+=("$ctl_pid")
    wait_enabled a "$ctl_pid"
    drive_time 1.0  # in motion
    kill -KILL "$ctl_pid"
    "$ctl" --can "$iface" monitor 0.8 expect-fault command_timeout expect-state fault expect-twist 0 0 0 0.02 \
      fault-reset >"$work/ctl-a-check.log" 2>&1 || fail "(a) no command_timeout stop after the commander's frames stopped"
    cat "$work/ctl-a-check.log"
    alive "$fw_pid" kiwi-fw

    # (b) The plant's sensor frames stop mid-motion, the commander still sending.
    "$ctl" --can "$iface" enable twist 0.3 0 0.5 60 >"$work/ctl-b.log" 2>&1 &
    ctl_pid=$!
    pids+=("$ctl_pid")
    wait_enabled b "$ctl_pid"
    drive_time 1.0  # in motion
    kill -STOP "$plant_pid"
    # --live prints each heartbeat with the wall time since this kiwi-ctl started.
    "$ctl" --can "$iface" --live monitor 1.0 expect-fault hil_sensor_lost expect-state fault \
      >"$work/ctl-b-check.log" 2>&1 || fail "(b) the drive did not report hil_sensor_lost after the plant stopped"
    kill -CONT "$plant_pid"
    kill -KILL "$ctl_pid"
    detected=$(awk '/hil_sensor_lost/ { print $2; exit }' "$work/ctl-b-check.log")
    echo "cable-pulled: plant stopped -> first heartbeat with hil_sensor_lost after ${detected} s wall"
    alive "$fw_pid" kiwi-fw
    alive "$plant_pid" kiwi-plant

    # (c) Fault reset, and the drive follows a twist again.
    "$ctl" --can "$iface" --summary fault-reset enable twist 0.3 0 0.5 1.5 expect-twist 0.3 0 0.5 0.03 disable \
      >"$work/ctl-c.log" 2>&1 || fail "(c) the drive did not drive again after the fault reset"
    cat "$work/ctl-c.log"
    stop_all
    grep -q 'ticking without samples' "$work/fw.log" || { echo "FAIL: kiwi-fw never noticed the missing samples"; exit 1; }
    echo "cable-pulled: (a) command_timeout, (b) hil_sensor_lost, (c) drives again after fault reset"
    ;;
  *)
    echo "unknown scenario $scenario" >&2
    exit 2
    ;;
esac
