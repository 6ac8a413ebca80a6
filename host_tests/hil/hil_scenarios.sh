#!/usr/bin/env bash
# HIL scenarios on a real SocketCAN bus (run under scripts/with-vcan): kiwi-fw
# in HIL mode, kiwi-plant in lock-step, kiwi-ctl (or a python-can client)
# commanding. One scenario per call, each grouping the checks that share a
# setup, so the suite needs few user-mode-linux boots.
#
# usage: hil_scenarios.sh BUILD_DIR SOURCE_DIR SCENARIO
#   twist-timeout   (1) a commanded twist is reached and reported back;
#                   (2) a silent commander stops the drive within the timeout
#                       and latches command_timeout;
#                   (4) the candump log of the run decodes against the DBC;
#                   (6) one lost lock-step answer is recovered by the plant's
#                       retransmit before the drive's sample timeout: no tick
#                       without a sample
#   flood           (3) cangen floods the bus (to its capacity) for 10 s while
#                       the drive holds a twist: no crash, no change of motion,
#                       bad frames counted
#   docs-client     (5) a client written from docs/protocol.md and the DBC
#                       alone (python-can) follows the documented enable
#                       sequence (no motion frame before the heartbeat shows
#                       operation enabled) against a fresh drive,
#                       KIWI_DOCS_CLIENT_RUNS times (default 5; the evidence run in docs/hil.md sets 20)
#   lockstep-60s    60 s simulated at 1 kHz: no lost, repeated or out-of-order
#                   exchange; prints the wall-clock rate and round-trip latency
#   lockstep-load   unpaced lock-step (the highest exchange rate the host
#                   sustains) with every telemetry frame at its fastest
#                   configurable period, for KIWI_HIL_LOAD_SECONDS of wall time
#                   (default 60; the 10-minute benchmark sets 600): no lost,
#                   repeated or out-of-order exchange, no dropped transmission
set -euo pipefail
build_dir="$1"
source_dir="$2"
scenario="$3"
# shellcheck source=hil_common.sh
. "$(dirname "${BASH_SOURCE[0]}")/hil_common.sh"

case "$scenario" in
  twist-timeout)
    candump -L "$iface" >"$work/candump.log" &
    pids+=("$!")
    start_drive hil
    # The answer to step 1000 (1 s simulated, during the twist) is lost.
    start_plant --drop-answer-at 1000
    # Command timeout 250 ms (default 100 ms): the commander runs on UML's one
    # CPU beside the drive and the plant, paced to real time, and CI may load
    # the host; a 100 ms scheduling gap in the commander is not what this
    # test is about. The silent commander below (2 s) must still trip it.
    "$ctl" --can "$iface" --summary param-write 1 250 \
      enable twist 0.3 0.1 0.6 3 expect-twist 0.3 0.1 0.6 0.03 expect-no-faults \
      silent 2.0 expect-fault command_timeout expect-state fault expect-twist 0 0 0 0.02
    alive "$fw_pid" kiwi-fw
    drive_time 1.0  # step 1000 is past, however slowly the machine ran
    stop_all
    grep -q 'answers dropped on request 1$' "$work/plant.log" || fail "(6) the plant did not drop the answer to step 1000"
    grep -Eq 'link exchanges [0-9]+, retransmits [1-9]' "$work/plant.log" || fail "(6) the lost answer was not retransmitted"
    grep -q '^kiwi-fw: lock-step ticks [0-9]*, ticks without a sample 0$' "$work/fw.log" ||
      fail "(6) the drive took the plant for gone after one lost answer"
    echo "(6) one lost answer: retransmitted before the drive's sample timeout, no tick without a sample"
    node "${source_dir}/host_tests/hil/decode_candump.cjs" --dbc "$dbc" --log "$work/candump.log" \
      --require Heartbeat,StateCommand,TwistCommand,HilSensorEncoders,HilSensorAnalog,HilActuator,EstimatedTwist,OdometryPose,MotorCurrents
    ;;
  flood)
    start_drive hil
    start_plant
    # Command timeout 500 ms: eight cangen floods share UML's one CPU with
    # the commander, which must not time out for scheduling reasons here.
    "$ctl" --can "$iface" --summary param-write 1 500 \
      enable twist 0.25 0 0.4 2 expect-twist 0.25 0 0.4 0.03 mark \
      twist 0.25 0 0.4 12 expect-steady 0.25 0 0.4 0.05 expect-no-faults expect-bad-input 1000 disable \
      >"$work/ctl-flood.log" 2>&1 &
    ctl_pid=$!
    pids+=("$ctl_pid")
    wait_for_line "$work/ctl-flood.log" '^kiwi-ctl: expect twist .*: yes$' "$ctl_pid" "the drive did not reach the twist"
    # Random payloads and lengths on identifiers the drive must reject: unknown
    # ids, other nodes' command ids, wrong lengths and out-of-range values on
    # this node's command ids. Eight floods of one frame each 2 ms (4000
    # frames/s) beside the HIL exchange (3000 frames/s) and the telemetry fill
    # what a 1 Mbit/s bus carries (docs/protocol.md, bus load); more is a bus
    # no drive could hold a twist on, and on vcan it only starves the senders. (Random ids over all 2048 would also hit valid
    # commands of this node, e.g. a TwistCommand with a fitting alive counter:
    # CAN has no authentication, so those would rightly move the drive.)
    floods=(
      "-I 7E5 -L r -D r" "-I 2A0 -L r -D r" "-I 005 -L r -D r"
      "-I 032 -L 7 -D r" "-I 0A3 -L r -D r"
      "-I 031 -L 3 -D r" "-I 021 -L 2 -D 0000"
      "-I 031 -L 7 -D FF7FFF7FFF7F00"
    )
    flood_pids=()
    # The floods are the bus's load, not the drive's: on a real bus they take
    # bandwidth, not the drive's CPU. Inside UML they share its one CPU, so they
    # run at the lowest priority; else they starve kiwi-fw until its socket
    # overflows and the lock-step exchange loses a frame.
    for flood in "${floods[@]}"; do
      # shellcheck disable=SC2086
      timeout 10 nice -n 19 cangen "$iface" -g 2 -i $flood &
      flood_pids+=("$!")
    done
    for pid in "${flood_pids[@]}"; do wait "$pid" || true; done
    alive "$fw_pid" kiwi-fw
    alive "$plant_pid" kiwi-plant
    status=0
    wait "$ctl_pid" || status=$?
    cat "$work/ctl-flood.log"
    stop_all
    exit "$status"
    ;;
  docs-client)
    # The client of docs/protocol.md (python-can and the DBC, nothing else)
    # against a fresh drive each run, so the enable lands anywhere in the
    # heartbeat period. Lock-step HIL, paced to real time.
    runs="${KIWI_DOCS_CLIENT_RUNS:-5}"
    for run in $(seq "$runs"); do
      rm -f "$work/flash.bin"
      start_drive hil
      start_plant
      /usr/bin/python3 "${source_dir}/host_tests/hil/python_can_client.py" --can "$iface" --dbc "$dbc" \
        --xi 0.3 --eta -0.1 --omega 0.5 --seconds 1.0 --reaction-ms 40 --tolerance 0.03 >"$work/client.log" 2>&1 ||
        { cat "$work/client.log"; fail "docs client run $run of $runs"; }
      alive "$fw_pid" kiwi-fw
      signal_all
      echo "docs client run $run of $runs: $(grep -E 'reported|twist reached|longest gap' "$work/client.log" | tr '\n' ' ')"
    done
    echo "docs client: $runs of $runs runs enabled the drive, streamed after the heartbeat and reached the twist"
    ;;
  lockstep-60s)
    start_drive hil
    "$as_hardware" "$plant" --can "$iface" --params "$params" --duration-s 60 --pace 0 >"$work/plant.log" 2>&1 &
    plant_pid=$!
    # A commander keeps the drive busy. Unpaced, simulated time may outrun it,
    # so the command timeout (parameter 1) is raised to 1 s for this run.
    "$ctl" --can "$iface" param-write 1 1000 enable twist 0.2 0 0.3 100000 >"$work/ctl.log" 2>&1 &
    pids+=("$!")
    plant_status=0
    wait "$plant_pid" || plant_status=$?
    cat "$work/plant.log"
    stop_all >"$work/all.log"
    sed -n '/--- kiwi-fw/,/--- kiwi-plant/p' "$work/all.log"
    check_lockstep_run 60000
    echo "lock-step: 60000 exchanges, 60000 drive ticks, none lost, repeated or out of order"
    ;;
  lockstep-load)
    seconds="${KIWI_HIL_LOAD_SECONDS:-60}"
    start_drive hil
    # Telemetry at its maximum configurable rates (docs/protocol.md), set
    # before the first exchange: the heartbeat at 10 ms, every other periodic
    # frame, the diagnostics too, each 1 ms (every tick at the 1 kHz exchange
    # rate). The command timeout is raised to its maximum, 5 s: the commander
    # shares UML's one CPU with the flood of telemetry it receives and can
    # stall for seconds; this test is about the link, lockstep-60s and
    # twist-timeout test the timeout.
    "$ctl" --can "$iface" param-write 1 5000 param-write 24 10 param-write 25 1 param-write 26 1 \
      param-write 27 1 param-write 28 1 param-write 29 1 param-write 30 1 param-write 31 1 >"$work/ctl-params.log" 2>&1 ||
      { cat "$work/ctl-params.log"; echo "FAIL: the telemetry rates were not accepted"; exit 1; }
    # Only WheelSpeeds and Heartbeat, filtered in the kernel: candump cannot
    # log the whole bus (~10 frames per exchange) inside UML without drops.
    wheel_speeds_id=$(frame_id_hex WheelSpeeds)
    heartbeat_id=$(frame_id_hex Heartbeat)
    response_id=$(frame_id_hex ParameterResponse)
    candump -L -r 16777216 "$iface,${wheel_speeds_id}:7FF,${heartbeat_id}:7FF,${response_id}:7FF" \
      >"$work/candump.log" &
    candump_pid=$!
    pids+=("$candump_pid")
    # candump is listening before the first exchange once it logs the answer to a parameter read.
    for _ in $(seq 100); do
      grep -q " ${response_id}#" "$work/candump.log" && break
      alive "$candump_pid" candump
      "$ctl" --can "$iface" param-read 1 >/dev/null 2>&1 || true
    done
    grep -q " ${response_id}#" "$work/candump.log" || fail "candump logged no ParameterResponse"
    "$as_hardware" "$plant" --can "$iface" --params "$params" --wall-limit-s "$seconds" --pace 0 >"$work/plant.log" 2>&1 &
    plant_pid=$!
    "$ctl" --can "$iface" enable twist 0.2 0 0.3 100000 >"$work/ctl.log" 2>&1 &
    ctl_pid=$!
    pids+=("$ctl_pid")
    plant_status=0
    wait "$plant_pid" || plant_status=$?
    cat "$work/plant.log"
    # The commander and the drive stop (the drive would free-run on its own
    # tick 1.5 s after the last sample); candump may still be working through
    # its receive buffer: let its log stop growing before it is stopped too.
    kill -TERM "$ctl_pid" "$fw_pid" 2>/dev/null || true
    wait "$ctl_pid" "$fw_pid" 2>/dev/null || true
    size=-1
    for _ in $(seq 30); do
      [ "$(stat -c %s "$work/candump.log")" != "$size" ] || break
      size=$(stat -c %s "$work/candump.log")
      sleep 1
    done
    stop_all >"$work/all.log"
    sed -n '/--- kiwi-fw/,/--- kiwi-plant/p' "$work/all.log"
    check_lockstep_run any enabled
    # The telemetry really ran at its maximum rates: count the drive's frames on the bus.
    wheel_speed_frames=$(grep -c " ${wheel_speeds_id}#" "$work/candump.log" || true)
    heartbeats=$(grep -c " ${heartbeat_id}#" "$work/candump.log" || true)
    echo "lock-step load: ${exchanges} exchanges in ${seconds} s wall, ${wheel_speed_frames} WheelSpeeds and ${heartbeats} Heartbeat frames on the bus"
    # WheelSpeeds each tick, heartbeats each 10 ticks (5 % slack: candump starts and stops around the run).
    [ "$wheel_speed_frames" -ge $((exchanges * 95 / 100)) ] ||
      { echo "FAIL: WheelSpeeds not sent every tick ($wheel_speed_frames for $exchanges ticks)"; exit 1; }
    [ "$heartbeats" -ge $((exchanges / 10 * 95 / 100)) ] ||
      { echo "FAIL: heartbeats not at 10 ms ($heartbeats for $exchanges ticks)"; exit 1; }
    echo "lock-step load: none lost, repeated or out of order; telemetry at its maximum rates"
    ;;
  *)
    echo "unknown scenario $scenario" >&2
    exit 2
    ;;
esac
