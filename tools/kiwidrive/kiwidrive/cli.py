"""The kiwidrive command line: kiwidrive [--can CH] [--node-id N] COMMAND ...

Exit status: 0 done; 1 the drive refused (a state transition, a parameter)
or a check failed; 2 usage error; 3 no heartbeat or no answer from the node;
4 the CAN interface cannot be opened or refuses frames; 5 identify found
wiring faults (nothing identified); 130 interrupted.
"""

import argparse
import os
import sys
import time

from . import protocol
from .capture import PHASES, CaptureError
from .drive import Network
from .errors import BusError, NoHeartbeat, NoResponse, ParameterRefused, TransitionRefused
from .gains import HINTS, SLOT, GainUploadError
from .protocol import ProtocolError
from .recorder import Recorder

EXIT_OK, EXIT_REFUSED, EXIT_USAGE, EXIT_NO_NODE, EXIT_BUS, EXIT_INTERRUPTED = 0, 1, 2, 3, 4, 130


def _open(args):
    options = {"tty_baudrate": args.tty_baudrate, "hil_frames": getattr(args, "hil_frames", False)}
    if args.bitrate:
        options["bitrate"] = args.bitrate
    network = Network(args.can, interface=args.interface, **options)
    return network, network.drive(args.node_id, state_timeout_s=args.state_timeout,
                                  heartbeat_timeout_s=args.heartbeat_timeout,
                                  parameter_timeout_s=max(1.0, args.state_timeout / 3))


def cmd_ui(args, network, drive):
    from . import console

    def ready(url):
        print(f"kiwidrive ui: node {drive.node_id} on {args.can}, console at {url}", flush=True)
        if args.url_file:
            with open(args.url_file + ".tmp", "w", encoding="utf-8") as stream:
                stream.write(url + "\n")
            os.replace(args.url_file + ".tmp", args.url_file)

    try:
        console.serve(network, drive, host=args.host, port=args.port, ready=ready)
    except console.KiwidriveError as error:
        print(f"kiwidrive: {error}", file=sys.stderr)
        return EXIT_USAGE
    return EXIT_OK


def _fmt(values, digits=3):
    return "—" if values is None else " ".join(f"{v:+.{digits}f}" for v in values)


def cmd_status(args, network, drive):
    drive.wait_heartbeat()
    # Diagnostics come once a second by default: wait for them (bounded), not a fixed time.
    wanted = {"Heartbeat", "BusTiming", "DiagnosticsInput", "DiagnosticsProtocol", "DiagnosticsBus"}
    deadline = time.monotonic() + args.wait
    wanted.discard("Heartbeat")
    for frame in drive.frames(timeout_s=args.wait):
        wanted.discard(frame.name)
        if not wanted or time.monotonic() > deadline:
            break
    t = drive.telemetry
    beat = t.frames["Heartbeat"].values
    flags = [name for name in ("voltage_saturated", "command_limited", "hil_mode", "parameters_from_defaults",
                               "motion_command_seen") if beat[name]]
    print(f"node {drive.node_id} on {network.channel} ({network.interface})")
    print(f"  state     {t.state} (mode {t.mode})")
    print(f"  faults    {', '.join(t.faults) if t.faults else 'none'}")
    print(f"  flags     {', '.join(flags) if flags else 'none'}")
    timing = t.bus_timing
    if timing:
        print(f"  bus       {timing['bus_voltage_v']:.2f} V")
        print(f"  tick      mean {timing['tick_time_us']:.1f} us, max {timing['tick_time_max_us']:.1f} us, "
              f"overruns {timing['overrun_count']}")
    print(f"  twist     {_fmt(t.twist)}  (xi m/s, eta m/s, omega rad/s)")
    print(f"  wheels    {_fmt(t.wheel_speeds_rad_s, 2)} rad/s")
    print(f"  currents  {_fmt(t.motor_currents_a)} A")
    print(f"  voltages  {_fmt(t.motor_voltages_v)} V")
    print(f"  pose      {_fmt(t.pose)}  (x m, y m, heading rad)")
    counters = t.counters
    if counters:
        print("  counters  " + ", ".join(f"{k.removesuffix('_count')} {v}" for k, v in counters.items()))
    print(f"  bad input total {beat['bad_input_total']}, bus load {100 * network.bus_load():.1f} %")
    if wanted:
        print(f"  (not received within {args.wait:g} s: {', '.join(sorted(wanted))}; their period may be 0 = off)")
    return EXIT_OK


def cmd_monitor(args, network, drive):
    drive.wait_heartbeat()
    end = None if args.seconds is None else time.monotonic() + args.seconds
    while end is None or time.monotonic() < end:
        t = drive.telemetry
        print(f"{time.strftime('%H:%M:%S')} {t.state:<22} faults {','.join(t.faults) or 'none':<16} "
              f"twist {_fmt(t.twist)} wheels {_fmt(t.wheel_speeds_rad_s, 2)} currents {_fmt(t.motor_currents_a)} "
              f"load {100 * network.bus_load():4.1f}%", flush=True)
        time.sleep(1.0 / args.rate)
    return EXIT_OK


def cmd_params(args, network, drive):
    drive.wait_heartbeat()
    if args.action == "dump":
        values = drive.params.backup(args.file) if args.file else drive.params.dump()
        for entry in protocol.PARAMETERS:
            print(f"{entry['index']:3d} {entry['name']:<32} {values[entry['name']]:>10g} {entry['unit']:<8} "
                  f"[{entry['min']:g} .. {entry['max']:g}]")
    elif args.action == "load":
        drive.params.restore(args.file, save=args.save)
        print(f"loaded {args.file}" + (" and saved" if args.save else ""))
    elif args.action == "get":
        print(drive.params.read(args.name))
    elif args.action == "set":
        print(drive.params.write(args.name, args.value))
    elif args.action == "save":
        drive.params.save()
        print("saved")
    elif args.action == "restore":
        drive.params.restore_defaults()
        print("defaults restored (not saved; `kiwidrive params save` keeps them)")
    return EXIT_OK


def cmd_capture(args, network, drive):
    drive.wait_heartbeat()
    if args.action == "status":
        values = drive.capture.status()
        print(f"capture {values['capture_id']}: {values['state']}, {values['sample_count']} samples of "
              f"{values['ticks_per_sample']} tick(s), last excitation {values['excitation']}"
              + (f", CRC {values['crc32']:#010x}" if values["crc_ready"] else ""))
        return EXIT_OK
    if args.action == "excite":
        # The drive runs the waveform; the stream of zero voltages keeps the command alive.
        drive.enable("open_loop_voltage")
        try:
            drive.voltages(0.0, 0.0, 0.0)
            drive.capture.excite(args.waveform, args.target, args.amplitude, args.duration_ms, args.ticks_per_sample)
            values = drive.capture.wait_excitation(args.duration_ms / 1000.0 + args.wait)
        finally:
            drive.disable()
        print(f"excitation {args.waveform}: {values['excitation']}, capture {values['capture_id']} "
              f"{values['state']} with {values['sample_count']} samples")
        return EXIT_OK if values["excitation"] == "done" else EXIT_REFUSED
    capture = drive.capture.download(timeout_s=args.wait)
    period_s = args.period_s
    capture.write_csv(args.out, args.phase, period_s, append=args.append,
                      comments=[] if args.append else [f"Downloaded from node {drive.node_id} on {args.can} "
                                                       f"(capture {capture.capture_id})"])
    print(f"capture {capture.capture_id}: {len(capture)} samples written to {args.out} as phase {args.phase} "
          f"({drive.capture.requests} requests, {drive.capture.ignored_frames} frames ignored)")
    return EXIT_OK


def cmd_gains(args, network, drive):
    drive.wait_heartbeat()
    if args.action == "upload":
        crc = drive.gains.upload_file(args.file, args.slot)
        print(f"gain set {args.file} stored in slot {args.slot} of node {drive.node_id} (CRC-32 {crc:#010x}, "
              f"{drive.gains.rounds} windows)")
        if args.select:
            drive.params.write("gain_set", args.slot)
            drive.params.save()
            print(f"gain_set = {args.slot} saved: the next enable_operation runs it")
        return EXIT_OK
    status = drive.gains.status()
    in_use = drive.gains.in_use()
    reason = status["reason"]
    print(f"upload: {status['state']}"
          + (f" ({reason}" + (f": {HINTS[reason]}" if reason in HINTS else "") + ")" if reason != "none" else "")
          + f", slot {status['slot']}, next frame {status['next_frame']}, {status['refused_count']} refused, "
          + ("a set stored" if status["stored"] else "nothing stored"))
    print(f"running: gain_set {in_use['gain_set']}, "
          + (f"uploaded (format {in_use['format']}, CRC-32 {in_use['payload_crc']:#010x})" if in_use["uploaded"]
             else "compiled in"))
    return EXIT_OK


def cmd_identify(args, network, drive):
    from . import identify
    drive.wait_heartbeat()  # a drive it cannot reach: NoHeartbeat, what to check, before any prompt
    return identify.main(args, network, drive)


def cmd_drive(args, network, drive):
    mode, values = next((m, v) for m, v in (("twist", args.twist), ("wheel_speed", args.wheel_speeds),
                                            ("open_loop_voltage", args.voltages)) if v is not None)
    drive.enable(mode)
    try:
        {"twist": drive.twist, "wheel_speed": drive.wheel_speeds, "open_loop_voltage": drive.voltages}[mode](*values)
        end = time.monotonic() + args.seconds
        while time.monotonic() < end:
            time.sleep(min(0.05, max(0.0, end - time.monotonic())))
            if drive.state != "operation_enabled":
                t = drive.telemetry
                print(f"kiwidrive: the drive left operation_enabled: {t.state}, faults {', '.join(t.faults) or 'none'}",
                      file=sys.stderr)
                return EXIT_REFUSED
        t = drive.telemetry
        print(f"estimated twist {_fmt(t.twist)}, wheels {_fmt(t.wheel_speeds_rad_s, 2)} rad/s")
    finally:
        if drive.state == "operation_enabled":
            drive.quick_stop() if args.stop == "quick_stop" else drive.disable()
    return EXIT_OK


def cmd_log(args, network, drive):
    if not args.csv and not args.candump:
        print("kiwidrive log: give --csv FILE and/or --candump FILE", file=sys.stderr)
        return EXIT_USAGE
    with Recorder(network, args.csv, args.candump, node_ids=None if args.all_nodes else [drive.node_id]) as rec:
        time.sleep(args.seconds)
        frames = rec.frames_written
    print(f"recorded {frames} frames in {args.seconds:g} s")
    return EXIT_OK


def parser():
    top = argparse.ArgumentParser(prog="kiwidrive", description="Talk to kiwidrive motor controllers over CAN.",
                                  epilog=__doc__.split("\n\n")[1], formatter_class=argparse.RawDescriptionHelpFormatter)
    top.add_argument("--can", default=os.environ.get("KIWI_CAN", "vcan0"),
                     help="SocketCAN interface (vcan0, can0) or slcan serial device (/dev/ttyACM0); default $KIWI_CAN or vcan0")
    top.add_argument("--interface", help="python-can interface (default: slcan for /dev/..., else socketcan)")
    top.add_argument("--node-id", type=int, default=protocol.DEFAULT_NODE_ID,
                     help=f"drive node id {protocol.NODE_ID_MIN}..{protocol.NODE_ID_MAX} (default %(default)s)")
    top.add_argument("--bitrate", type=int, help="bitrate for adapters that set it (slcan; default 1000000)")
    top.add_argument("--tty-baudrate", type=int, default=3000000, help="slcan serial rate (default %(default)s)")
    top.add_argument("--heartbeat-timeout", type=float, default=3.0, metavar="S",
                     help="give up after S s without a heartbeat (default %(default)s)")
    top.add_argument("--state-timeout", type=float, default=3.0, metavar="S",
                     help="wait up to S s for each state transition (default %(default)s)")
    sub = top.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("status", help="one screen: state, faults, bus, tick timing, counters")
    p.add_argument("--wait", type=float, default=3.0, metavar="S",
                   help="wait up to S s for the slower frames (diagnostics: 1 s by default)")
    p.set_defaults(run=cmd_status)

    p = sub.add_parser("monitor", help="live text: state, faults, twist, wheels, currents, bus load")
    p.add_argument("--for", dest="seconds", type=float, metavar="S", help="stop after S s (default: until Ctrl-C)")
    p.add_argument("--rate", type=float, default=5.0, metavar="HZ", help="lines per second (default %(default)s)")
    p.set_defaults(run=cmd_monitor)

    p = sub.add_parser("params", help="parameters: dump|load|get|set|save|restore")
    psub = p.add_subparsers(dest="action", required=True, metavar="ACTION")
    q = psub.add_parser("dump", help="print every parameter with unit and range; --file writes a JSON backup")
    q.add_argument("--file", metavar="JSON")
    q = psub.add_parser("load", help="write the parameters of a JSON backup (from dump --file)")
    q.add_argument("file", metavar="JSON")
    q.add_argument("--save", action="store_true", help="save them to the drive's flash afterwards")
    q = psub.add_parser("get", help="read one parameter")
    q.add_argument("name")
    q = psub.add_parser("set", help="write one parameter (in its unit; not while enabled)")
    q.add_argument("name")
    q.add_argument("value", type=float)
    psub.add_parser("save", help="save the current parameters to flash")
    psub.add_parser("restore", help="restore the defaults (in RAM; save keeps them)")
    p.set_defaults(run=cmd_params)

    p = sub.add_parser("capture", help="the drive's capture: status, an excitation the drive runs, the download")
    csub = p.add_subparsers(dest="action", required=True, metavar="ACTION")
    csub.add_parser("status", help="state, length and CRC of the capture")
    q = csub.add_parser("excite", help="enable in open_loop_voltage, let the drive run a waveform while it records, disable")
    q.add_argument("--waveform", required=True,
                   choices=list(protocol.VALUE_TABLES["ExcitationWaveform"].values()))
    q.add_argument("--target", type=int, default=0, help="motor 0..2 or 3 (all); motion: body axis 0 xi, 1 eta, 2 zeta")
    q.add_argument("--amplitude", type=float, required=True, metavar="V")
    q.add_argument("--duration-ms", type=float, required=True, metavar="MS", help="20 quiet samples included")
    q.add_argument("--ticks-per-sample", type=int, default=1, metavar="N")
    q.add_argument("--wait", type=float, default=30.0, metavar="S", help="beyond the duration (default %(default)s)")
    q = csub.add_parser("download", help="download (CRC-checked, resuming lost frames) and write a CSV")
    q.add_argument("--out", required=True, metavar="CSV")
    q.add_argument("--phase", required=True, choices=PHASES, help="the procedure step the capture belongs to")
    q.add_argument("--period-s", type=float, required=True, metavar="S",
                   help="the capture's sample period: the drive's tick x its ticks per sample")
    q.add_argument("--append", action="store_true", help="add to an existing capture file (another phase)")
    q.add_argument("--wait", type=float, default=30.0, metavar="S", help="for the capture to complete (default %(default)s)")
    p.set_defaults(run=cmd_capture)

    p = sub.add_parser("gains", help="gain sets over CAN: upload one from kiwi-gains --gain-file, status")
    gsub = p.add_subparsers(dest="action", required=True, metavar="ACTION")
    gsub.add_parser("status", help="the upload's state and the gain set the drive runs")
    q = gsub.add_parser("upload", help="upload a gain file into the drive's parameter store (CRC-checked, "
                                       "resuming lost frames; not while enabled)")
    q.add_argument("file", metavar="GAIN_FILE", help="written by kiwi-gains --gain-file")
    q.add_argument("--slot", type=int, default=SLOT, help="the gain_set value that selects it (default %(default)s)")
    q.add_argument("--select", action="store_true", help="then write gain_set = SLOT and save the parameters")
    p.set_defaults(run=cmd_gains)

    p = sub.add_parser("identify", help="the whole identification procedure: commissioning, the drive's excitations, "
                                        "kiwi-ident fit and validate, a parameter file (docs/identification.md)")
    p.add_argument("--base", required=True, metavar="PARAMS",
                   help="nominal parameter file (geometry, gear, encoder, electronics, motor data sheet)")
    p.add_argument("--out", required=True, metavar="PARAMS", help="identified parameter file, written only when "
                   "the fit and the held-out validation are accepted")
    p.add_argument("--capture", default="identify-capture.csv", metavar="CSV",
                   help="capture file of every run (default %(default)s)")
    p.add_argument("--kiwi-ident", default="kiwi-ident", metavar="PROGRAM", help="kiwi-ident (default: on PATH)")
    p.add_argument("--plot-dir", metavar="DIR", help="measured-vs-predicted PNGs of the validation")
    p.add_argument("--tick-us", type=float, default=1000.0, metavar="US",
                   help="the drive's control tick (default %(default)s: kiwi-fw and the HIL images; "
                        "Nucleo-G474RE 50)")
    p.add_argument("--capture-samples", type=int, default=21844, metavar="N",
                   help="the drive's capture buffer (default %(default)s: kiwi-fw; Nucleo-G474RE 2048)")
    p.add_argument("--commissioning-v", type=float, default=6.0, metavar="V", help="pulses (default %(default)s)")
    p.add_argument("--electrical-v", type=float, default=4.0, metavar="V",
                   help="electrical steps and PRBS (default %(default)s)")
    p.add_argument("--blocks-v", type=float, default=5.5, metavar="V",
                   help="lifted-wheel steps; a reversal draws about 2 V / R (default %(default)s)")
    p.add_argument("--floor-v", type=float, default=8.0, metavar="V",
                   help="floor motions along xi and eta (default %(default)s)")
    p.add_argument("--turn-v", type=float, default=3.0, metavar="V",
                   help="floor turn, the held-out turn at 1.15 x (default %(default)s)")
    p.add_argument("--time-scale", type=float, default=1.0, metavar="F",
                   help="every run's duration but the commissioning pulses' times F (default %(default)s)")
    p.add_argument("--run-wait", type=float, default=60.0, metavar="S",
                   help="how long beyond a run's duration to wait for it to end, and for its download "
                        "(default %(default)s): raise it for a drive slower than real time, such as kiwi-fw "
                        "in lock-step with kiwi-plant")
    p.add_argument("--yes", action="store_true", help="do not wait for Enter when the robot must be lifted or "
                   "put down (print only): for a robot already placed, and for tests")
    p.add_argument("--setup-command", metavar="CMD", help="instead of asking, run `CMD lifted` or `CMD floor` "
                   "(a lift on the bench)")
    p.add_argument("--electrical-only", action="store_true",
                   help="commissioning, then the electrical runs only (wheels lifted): R, k_e and, at the PWM "
                        "rate (--tick-us 50), L per motor; every other value is the base file's; no validation")
    p.add_argument("--electrical-from", metavar="CSV",
                   help="leave the electrical runs out and fit the blocks and floor phases with the R, L, k_e of "
                        "this file of --electrical-only (recorded at the PWM rate): for a drive whose tick is "
                        "slower than it, which gives no L")
    p.add_argument("--skip-commissioning", action="store_true",
                   help="leave the wiring check out: only for a robot already commissioned (an earlier identify "
                        "found its wiring as expected and nothing was rewired since)")
    p.set_defaults(run=cmd_identify)

    p = sub.add_parser("drive", help="enable, command a motion for S seconds, then stop")
    motion = p.add_mutually_exclusive_group(required=True)
    motion.add_argument("--twist", nargs=3, type=float, metavar=("XI", "ETA", "OMEGA"), help="m/s m/s rad/s")
    motion.add_argument("--wheel-speeds", nargs=3, type=float, metavar=("W1", "W2", "W3"), help="rad/s")
    motion.add_argument("--voltages", nargs=3, type=float, metavar=("U1", "U2", "U3"), help="open-loop V")
    p.add_argument("--for", dest="seconds", type=float, required=True, metavar="S")
    p.add_argument("--stop", choices=["quick_stop", "disable"], default="quick_stop",
                   help="how to stop at the end (default %(default)s: ramp down)")
    p.set_defaults(run=cmd_drive)

    p = sub.add_parser("log", help="record decoded frames to CSV and raw frames to a candump -L log")
    p.add_argument("--csv", metavar="FILE")
    p.add_argument("--candump", metavar="FILE", help="every frame on the bus (canplayer replays it)")
    p.add_argument("--for", dest="seconds", type=float, required=True, metavar="S")
    p.add_argument("--all-nodes", action="store_true", help="CSV rows of every node id, not only --node-id")
    p.add_argument("--hil-frames", action="store_true",
                   help="also record the HIL lock-step frames (filtered out otherwise)")
    p.set_defaults(run=cmd_log)

    p = sub.add_parser("ui", help="live web console: plots, state and buttons, joystick, parameters, recording")
    p.add_argument("--host", default="127.0.0.1", help="address to serve on (default %(default)s: this machine only)")
    p.add_argument("--port", type=int, default=8080, help="TCP port (default %(default)s; 0 picks a free one)")
    p.add_argument("--url-file", metavar="FILE", help="write the console's URL to FILE once it listens")
    p.set_defaults(run=cmd_ui)

    return top


def main(argv=None):
    args = parser().parse_args(argv)
    if not protocol.NODE_ID_MIN <= args.node_id <= protocol.NODE_ID_MAX:
        print(f"kiwidrive: --node-id must be {protocol.NODE_ID_MIN}..{protocol.NODE_ID_MAX}", file=sys.stderr)
        return EXIT_USAGE
    network = None
    try:
        network, drive = _open(args)
        return args.run(args, network, drive)
    except (TransitionRefused, ParameterRefused, CaptureError, GainUploadError) as error:
        print(f"kiwidrive: {error}", file=sys.stderr)
        return EXIT_REFUSED
    except (NoHeartbeat, NoResponse) as error:
        print(f"kiwidrive: {error}", file=sys.stderr)
        return EXIT_NO_NODE
    except BusError as error:
        print(f"kiwidrive: {error}", file=sys.stderr)
        return EXIT_BUS
    except (ProtocolError, OSError, ValueError, KeyError) as error:
        print(f"kiwidrive: {error}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED
    finally:
        if network is not None:
            network.close()


if __name__ == "__main__":
    sys.exit(main())
