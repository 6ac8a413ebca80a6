# Shared by the HIL scenario scripts (sourced, not run): the programs, a work
# directory, process bookkeeping and the start/stop of drive and plant.
#
# The sourcing script sets build_dir and source_dir first; this file sets
# iface, params, dbc, fw, plant, ctl, as_hardware, work and the drive's node id, designs
# the gains once (about a second) and removes everything again on exit.
iface="${KIWI_CAN:-vcan0}"
params="${source_dir}/model/params/ethon-realistic.csv"
dbc="${source_dir}/firmware/protocol/kiwidrive.dbc"
fw="${build_dir}/tools/kiwi-fw/kiwi-fw"
plant="${build_dir}/tools/kiwi-plant/kiwi-plant"
ctl="${build_dir}/tools/kiwi-ctl/kiwi-ctl"
# Lock-step HIL on a loaded shared machine may run at 2 % of real time, with
# stalls of seconds: kiwi-ctl waits this long (wall) for a silent drive.
export KIWI_CTL_SILENT_DRIVE_S="${KIWI_CTL_SILENT_DRIVE_S:-30}"
as_hardware="${source_dir}/host_tests/hil/as-hardware"
work="$(mktemp -d "${TMPDIR:-/tmp}/kiwi-hil.XXXXXX")"
pids=()

# Signals every process we started; CONT first, so a stopped plant can exit.
signal_all() {
  for pid in "${pids[@]}"; do
    kill -CONT "$pid" 2>/dev/null || true
    kill -TERM "$pid" 2>/dev/null || true
  done
  for pid in "${pids[@]}"; do wait "$pid" 2>/dev/null || true; done
  pids=()
}
cleanup() {
  signal_all
  rm -rf "$work"
}
trap cleanup EXIT

"$fw" --params "$params" --write-gains "$work/gains.txt" >/dev/null

# The CAN identifier (hex, as candump prints it) of a frame the DBC names.
frame_id_hex() {
  local id
  id=$(sed -n "s/^BO_ \([0-9]*\) $1:.*/\1/p" "$dbc")
  [ -n "$id" ] || { echo "no frame $1 in $dbc" >&2; exit 2; }
  printf '%03X' "$id"
}

stop_all() {
  signal_all
  echo "--- kiwi-fw"; cat "$work/fw.log"
  if [ -f "$work/plant.log" ]; then echo "--- kiwi-plant"; cat "$work/plant.log"; fi
}
fail() {
  echo "FAIL: $*"
  for log in "$work"/ctl-*.log; do [ -f "$log" ] && { echo "--- $log"; cat "$log"; }; done
  stop_all
  exit 1
}
alive() {  # alive PID NAME: the process has not crashed
  kill -0 "$1" 2>/dev/null || fail "$2 is no longer running"
}
# wait_for_line FILE REGEX PID WHAT: returns once FILE has a line matching
# REGEX (grep -E). Fails with WHAT when the process PID that writes FILE ends
# without it, or after 120 s of wall time (a wedged machine, not a slow one).
wait_for_line() {
  local file="$1" regex="$2" pid="$3" what="$4"
  for _ in $(seq 1200); do
    grep -Eq -- "$regex" "$file" 2>/dev/null && return 0
    if ! kill -0 "$pid" 2>/dev/null; then
      grep -Eq -- "$regex" "$file" 2>/dev/null && return 0
      fail "$what"
    fi
    sleep 0.1
  done
  fail "$what (nothing within 120 s)"
}

start_drive() {  # start_drive sim|hil: sets fw_pid
  "$as_hardware" "$fw" --can "$iface" --plant "$1" --params "$params" --gains "$work/gains.txt" --flash "$work/flash.bin" \
    >"$work/fw.log" 2>&1 &
  fw_pid=$!
  pids+=("$fw_pid")
  # Socket open, parameters loaded and filters set before the plant offers samples.
  wait_for_line "$work/fw.log" '^kiwi-fw: node ' "$fw_pid" "kiwi-fw did not start"
}
start_plant() {  # start_plant [extra kiwi-plant options]: sets plant_pid, returns once the exchange runs
  "$as_hardware" "$plant" --can "$iface" --params "$params" "$@" >"$work/plant.log" 2>&1 &
  plant_pid=$!
  pids+=("$plant_pid")
  # Ready once 0.1 s of drive time has been reported (kiwi-ctl gives up once
  # the drive has been silent for KIWI_CTL_SILENT_DRIVE_S): on a loaded machine the first heartbeat can take longer than
  # a commander's own start-up wait.
  "$ctl" --can "$iface" monitor 0.1 >"$work/ctl-ready.log" 2>&1 ||
    fail "the drive and the plant did not start exchanging"
}
# wait_enabled LABEL PID: the commander PID, logging to ctl-LABEL.log, has
# seen the drive report operation_enabled (fails at once if it gave up).
wait_enabled() {
  wait_for_line "$work/ctl-$1.log" '^kiwi-ctl: operation enabled' "$2" "($1) the drive was not enabled"
}
# drive_time SECONDS: returns after SECONDS of the drive's own (simulated) time.
drive_time() {
  "$ctl" --can "$iface" monitor "$1" >"$work/ctl-drive-time.log" 2>&1 ||
    fail "the drive stopped reporting (waiting for $1 s of drive time)"
}

# After an unpaced lock-step run (kiwi-plant exited with plant_status; its log
# in plant.log, the drive's in fw.log): every exchange arrived once and in
# order, the drive ticked once per exchange with no HIL sequence error or
# dropped transmission (and, with "enabled", stayed in operation enabled
# without faults). EXPECTED is the number of exchanges, or "any" for a
# wall-clock-limited run. Sets exchanges.
check_lockstep_run() {  # check_lockstep_run EXPECTED [enabled]
  local expected="$1" ticks
  [ "$plant_status" -eq 0 ] || fail "kiwi-plant exit status $plant_status"
  exchanges=$(sed -n 's/.*link exchanges \([0-9]*\), retransmits 0, late duplicates 0, out of order 0, undecodable 0.*/\1/p' "$work/plant.log")
  [ -n "$exchanges" ] || fail "the plant saw lost, repeated or out-of-order exchanges"
  [ "$expected" = any ] || [ "$exchanges" = "$expected" ] || fail "$exchanges exchanges, expected $expected"
  grep -q 'hil sequence 0, tx dropped 0' "$work/fw.log" ||
    fail "the drive counted HIL sequence errors or dropped transmissions"
  # Once the plant has gone the drive ticks on without samples until it is
  # stopped; those ticks are not exchanges.
  ticks=$(sed -n 's/^kiwi-fw: lock-step ticks \([0-9]*\),.*/\1/p' "$work/fw.log")
  [ "$ticks" = "$exchanges" ] || fail "the drive ticked $ticks times on samples for $exchanges exchanges"
  if [ "${2:-}" = enabled ]; then
    grep -q "^kiwi-fw: [0-9]* ticks, 0 overruns, .*, state 4, faults 0x0000" "$work/fw.log" ||
      fail "the drive did not stay in operation enabled without faults"
  fi
}
