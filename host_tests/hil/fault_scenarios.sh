#!/usr/bin/env bash
# HIL fault scenarios (issue 7, "Faults") on a real SocketCAN bus, run under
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
iface="${KIWI_CAN:-vcan0}"
params="${source_dir}/model/params/ethon-realistic.csv"
fw="${build_dir}/tools/kiwi-fw/kiwi-fw"
plant="${build_dir}/tools/kiwi-plant/kiwi-plant"
ctl="${build_dir}/tools/kiwi-ctl/kiwi-ctl"
work="$(mktemp -d "${TMPDIR:-/tmp}/kiwi-hil-fault.XXXXXX")"
pids=()
cleanup() {
  for pid in "${pids[@]}"; do kill -CONT "$pid" 2>/dev/null || true; kill -TERM "$pid" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do wait "$pid" 2>/dev/null || true; done
  rm -rf "$work"
}
trap cleanup EXIT

"$fw" --params "$params" --write-gains "$work/gains.txt" >/dev/null

stop_all() {
  for pid in "${pids[@]}"; do kill -CONT "$pid" 2>/dev/null || true; kill -TERM "$pid" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do wait "$pid" 2>/dev/null || true; done
  pids=()
  echo "--- kiwi-fw"; cat "$work/fw.log"
  echo "--- kiwi-plant"; cat "$work/plant.log"
}
fail() {
  echo "FAIL: $*"
  for log in "$work"/ctl-*.log; do [ -f "$log" ] && { echo "--- $log"; cat "$log"; }; done
  stop_all
  exit 1
}
wait_enabled() {  # wait_enabled LABEL: the commander's enable went through (up to 15 s wall on a loaded machine)
  for _ in $(seq 30); do
    "$ctl" --can "$iface" expect-state operation_enabled >"$work/ctl-$1-enabled.log" 2>&1 && return 0
    sleep 0.5
  done
  fail "($1) the drive was not enabled"
}
alive() {  # alive PID NAME: the process has not crashed
  kill -0 "$1" 2>/dev/null || fail "$2 is no longer running"
}

case "$scenario" in
  cable-pulled)
    "$fw" --can "$iface" --plant hil --params "$params" --gains "$work/gains.txt" --flash "$work/flash.bin" \
      >"$work/fw.log" 2>&1 &
    fw_pid=$!
    pids+=("$fw_pid")
    sleep 0.5
    "$plant" --can "$iface" --params "$params" >"$work/plant.log" 2>&1 &
    plant_pid=$!
    pids+=("$plant_pid")
    # Ready once the exchange runs: 0.1 s of drive time reported (gives up after 6 s wall).
    "$ctl" --can "$iface" monitor 0.1 >"$work/ctl-ready.log" 2>&1 || fail "the drive and the plant did not start exchanging"

    # (a) The commander dies mid-motion: its frames stop at once.
    "$ctl" --can "$iface" enable twist 0.3 0 0.5 60 >"$work/ctl-a.log" 2>&1 &
    ctl_pid=$!
    pids+=("$ctl_pid")
    wait_enabled a
    sleep 1  # in motion
    kill -KILL "$ctl_pid"
    "$ctl" --can "$iface" monitor 0.8 expect-fault command_timeout expect-state fault expect-twist 0 0 0 0.02 \
      fault-reset >"$work/ctl-a-check.log" 2>&1 || fail "(a) no command_timeout stop after the commander's frames stopped"
    cat "$work/ctl-a-check.log"
    alive "$fw_pid" kiwi-fw

    # (b) The plant's sensor frames stop mid-motion, the commander still sending.
    "$ctl" --can "$iface" enable twist 0.3 0 0.5 60 >"$work/ctl-b.log" 2>&1 &
    ctl_pid=$!
    pids+=("$ctl_pid")
    wait_enabled b
    sleep 1  # in motion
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
