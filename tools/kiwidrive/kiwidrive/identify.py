"""The identification procedure over CAN, in order (docs/identification.md):
commissioning, then the electrical, blocks, floor and validation phases, then
kiwi-ident's fit and validation.

The drive runs every excitation itself and records it; this module only
chains the runs, streams the keep-alive voltages (the command timeout still
applies), downloads each capture (drive.capture) and appends it to one
capture file with its phase. The wiring check, the fit and the validation are
kiwi-ident's (`commission`, `fit`, `validate`), run as a program: this module
identifies nothing itself.

A phase longer than the drive's capture buffer is split into runs that fit,
all at one sample period; each run starts at rest after the drive's quiet
lead-in, and the fit leaves the samples around each seam out. An electrical
phase recorded slower than the PWM rate leaves L at the base file's value
(kiwi-ident says so in the file's header).

`electrical_only` stops after the electrical phase (R, L, k_e; at a 50 us
tick its runs are at the PWM rate, the only rate that gives L) and fits it
alone; `electrical_from` leaves the electrical phase out and fits the rest
with the R, L, k_e of such a file (a drive ticking slower than the PWM rate
gives no L); `skip_commissioning` leaves the wiring check out, for a robot
already commissioned.
"""

import math
import os
import shlex
import subprocess
import sys
from dataclasses import dataclass, field

from .capture import CaptureError
from .errors import KiwidriveError, TransitionRefused

LIFTED, FLOOR = "lifted", "floor"
PLACEMENT_PROMPTS = {
    LIFTED: "Lift the robot so that no wheel touches anything (on blocks), wheels free to turn both ways.",
    FLOOR: "Put the robot down on a flat, clean floor with 0.5 m free all around it.",
}
MECHANICAL_SAMPLE_S = 1e-3  # blocks, floor and validation: decimated to about 1 ms
REST_RAD_S = 0.5  # a run starts once every wheel turns slower than this (telemetry)
BRAKED_RAD_S = 0.2  # the drive's brake ends below its standstill_speed_rad_s (0.2 by default)
EXIT_WIRING = 5  # commissioning found wiring faults: nothing identified


class IdentifyError(KiwidriveError):
    """The procedure stopped; the message says why and what to do."""

    def __init__(self, message, exit_code=1):
        super().__init__(message)
        self.exit_code = exit_code


@dataclass
class Run:
    """One excitation the drive runs: waveform on target at amplitude_v for duration_ms."""
    phase: str
    waveform: str
    target: int
    amplitude_v: float
    duration_ms: float
    ticks_per_sample: int = 1
    option: str = ""  # the command-line option that sets its amplitude (for the user's fix)

    def describe(self):
        return (f"{self.phase} run '{self.waveform}' on {target_name(self.waveform, self.target)} at "
                f"{self.amplitude_v:g} V for {self.duration_ms:g} ms")


def target_name(waveform, target):
    if waveform == "motion":
        return ("the xi axis", "the eta axis", "the zeta axis (turning)")[target]
    if waveform == "pulses":
        return "every motor in turn"
    return "every motor" if target == 3 else f"motor {target + 1}"


@dataclass
class Settings:
    base: str
    out: str
    capture: str = "identify-capture.csv"
    kiwi_ident: str = "kiwi-ident"
    plot_dir: str = ""
    tick_us: float = 1000.0
    capture_samples: int = 21844
    commissioning_v: float = 6.0
    electrical_v: float = 4.0
    blocks_v: float = 5.5
    floor_v: float = 8.0
    turn_v: float = 3.0
    time_scale: float = 1.0
    yes: bool = False
    setup_command: str = ""
    run_wait_s: float = 60.0
    retries: int = 2  # a motion that went beyond its bound runs again at 0.6 x the amplitude
    electrical_only: bool = False  # commissioning and the electrical phase; R, L, k_e only
    electrical_from: str = ""  # a file of --electrical-only: no electrical runs, its R, L, k_e fitted with
    skip_commissioning: bool = False  # a robot already commissioned: its wiring is not checked again
    log: object = field(default=sys.stdout)


def sample_ticks(tick_us, sample_s):
    return max(1, min(255, round(sample_s * 1e6 / tick_us)))


def most_samples_ms(settings, ticks_per_sample):
    return math.floor(settings.capture_samples * settings.tick_us * ticks_per_sample / 1000.0)


def fit_buffer(runs, settings):
    """A phase's runs made to fit the drive's capture buffer, all at one sample period (the fit takes
    one period a phase). Steps and PRBS are split into shorter runs of the same waveform, each from
    rest; the pulses and the motions span their whole run, so the phase is sampled more coarsely."""
    ticks = runs[0].ticks_per_sample
    shaped = [r.duration_ms for r in runs if r.waveform in ("pulses", "motion")]
    while shaped and max(shaped) > most_samples_ms(settings, ticks) and ticks < 255:
        ticks += 1
    most_ms = most_samples_ms(settings, ticks)
    out = []
    for run in runs:
        pieces = max(1, math.ceil(run.duration_ms / most_ms))
        # The request carries whole 10 ms (CaptureRequest duration_ms).
        duration_ms = 10.0 * math.floor(run.duration_ms / pieces / 10.0)
        out += [Run(**{**run.__dict__, "ticks_per_sample": ticks, "duration_ms": duration_ms})
                for _ in range(pieces)]
    return out


def plan(settings):
    """The runs of the procedure, in order, each with where the robot must be."""
    mechanical = sample_ticks(settings.tick_us, MECHANICAL_SAMPLE_S)
    scale = settings.time_scale
    phases = [
        (FLOOR, [Run("commissioning", "pulses", 0, settings.commissioning_v, 3620, mechanical,
                     "--commissioning-v")]),
        # At the PWM rate (a 50 us tick) this phase gives L; slower, R and k_e only.
        (LIFTED, [Run("electrical", "steps", 3, settings.electrical_v, 1200 * scale, 1, "--electrical-v"),
                  Run("electrical", "prbs", 3, settings.electrical_v, 600 * scale, 1, "--electrical-v")]),
        (LIFTED, [Run("blocks", "steps", 3, settings.blocks_v, 2400 * scale, mechanical, "--blocks-v")]),
        (FLOOR, [Run("floor", "motion", 0, settings.floor_v, 2400 * scale, mechanical, "--floor-v"),
                 Run("floor", "motion", 1, settings.floor_v, 2400 * scale, mechanical, "--floor-v"),
                 Run("floor", "motion", 2, settings.turn_v, 1600 * scale, mechanical, "--turn-v")]),
        # Held out: a turn, where every wheel turns well above the encoder's 1 ms quantisation
        # (a translation leaves one wheel near rest, and its fit says little).
        (FLOOR, [Run("validation", "motion", 2, 1.15 * settings.turn_v, 2000 * scale, mechanical, "--turn-v")]),
    ]
    return [(placement, run) for placement, runs in phases if included(runs[0].phase, settings)
            for run in fit_buffer(runs, settings)]


def included(phase, settings):
    """Whether the procedure the settings ask for runs this phase."""
    if phase == "commissioning":
        return not settings.skip_commissioning
    if phase == "electrical":
        return not settings.electrical_from
    return not settings.electrical_only


class Procedure:
    """Runs the plan against a drive (kiwidrive.Drive) and kiwi-ident."""

    def __init__(self, drive, settings, prompt=input, run_program=subprocess.run):
        self.drive = drive
        self.s = settings
        self.prompt = prompt
        self.run_program = run_program
        self.placement = None
        self.commissioning_stopped = ""  # why the drive stopped the wiring check, if it did

    def say(self, text):
        print(text, file=self.s.log, flush=True)

    def ident(self, *argv):
        command = [self.s.kiwi_ident, *[str(a) for a in argv]]
        try:
            result = self.run_program(command, capture_output=True, text=True)
        except FileNotFoundError:
            raise IdentifyError(f"cannot run {self.s.kiwi_ident}: build it (cmake --build build/host --target "
                                f"kiwi-ident) and give its path with --kiwi-ident") from None
        output = (result.stdout + result.stderr).rstrip()
        if output:
            self.say("\n".join("  " + line for line in output.splitlines()))
        return result.returncode

    def place(self, placement):
        if placement == self.placement:
            return
        self.say(f"\n>>> {PLACEMENT_PROMPTS[placement]}")
        if self.s.setup_command:
            command = shlex.split(self.s.setup_command) + [placement]
            if self.run_program(command).returncode != 0:
                raise IdentifyError(f"the setup command {' '.join(command)} failed: the robot may not be {placement}")
        elif not self.s.yes:
            self.prompt("    press Enter when it is, Ctrl-C to stop: ")
        self.placement = placement

    def wait_at_rest(self, timeout_s=10.0, rest_rad_s=REST_RAD_S):
        if self.drive.wait_at_rest(rest_rad_s, timeout_s):
            return
        raise IdentifyError(f"the wheels still turn {timeout_s:g} s after the last run (WheelSpeeds telemetry): "
                            "hold the robot still, or check that the WheelSpeeds frame is on (wheel_speeds_period_ms)")

    def check_no_faults(self, when):
        faults = self.drive.faults
        if faults:
            raise IdentifyError(f"{when}: the drive reports {', '.join(faults)}; nothing identified. Fix the cause "
                                "(`kiwidrive status` shows it), reset the fault and run the procedure again")

    def excite(self, run):
        """Runs one excitation and returns its capture; IdentifyError if it did not run to its end."""
        self.wait_at_rest()
        self.check_no_faults(f"before the {run.describe()}")
        self.drive.enable("open_loop_voltage")
        try:
            self.drive.voltages(0.0, 0.0, 0.0)  # the keep-alive stream: the command timeout applies
            self.drive.capture.excite(run.waveform, run.target, run.amplitude_v, run.duration_ms,
                                      run.ticks_per_sample)
            status = self.drive.capture.wait_excitation(run.duration_ms / 1000.0 + self.s.run_wait_s)
            if status["excitation"] == "excursion":
                # The drive brakes the robot to rest: disabled before the brake ends, it would roll on.
                self.wait_at_rest(rest_rad_s=BRAKED_RAD_S)
        finally:
            self.stop()
        result = status["excitation"]
        # The drive's own open-circuit check stops a pulse into an open winding: what it recorded
        # up to then tells kiwi-ident commission which motor.
        stopped_pulses = result == "fault" and run.phase == "commissioning"
        if result != "done" and not stopped_pulses:
            raise IdentifyError(self.why_ended(run, result))
        capture = self.drive.capture.download(timeout_s=self.s.run_wait_s)
        if stopped_pulses:
            self.commissioning_stopped = self.why_ended(run, result)
            self.say(f"  the drive stopped the pulses on {', '.join(self.drive.faults) or 'a stop'}: "
                     f"checking the {len(capture)} samples it recorded; fault reset")
            self.drive.fault_reset()
        return capture

    def stop(self):
        """Disables after a run; a drive that faulted meanwhile stays in fault (why_ended names it)."""
        try:
            if self.drive.state == "operation_enabled":
                self.drive.disable()
        except TransitionRefused:
            if not self.drive.faults:
                raise

    def why_ended(self, run, result):
        what = run.describe()
        if result == "over_current":
            return (f"the {what} ended: a current passed over_current_a; lower {run.option} (or check for a "
                    "short or a blocked wheel); nothing identified")
        if result == "excursion":
            return (f"the {what} ended: the robot went 0.5 m or 1 rad from its start; lower {run.option} or "
                    "give the robot more room; nothing identified")
        if result == "fault":
            faults = ", ".join(self.drive.faults) or "a stop"
            return (f"the {what} ended on {faults}; nothing identified. `kiwidrive status` shows the fault "
                    "(command_timeout: this host did not keep the command alive; a busy host or bus)")
        if result in ("none", "running"):
            return (f"the {what} did not {'start' if result == 'none' else 'end'} within "
                    f"{run.duration_ms / 1000.0 + self.s.run_wait_s:g} s: the drive refused it (is it in "
                    "open_loop_voltage, does the run fit its capture buffer: --capture-samples, --tick-us?)")
        return f"the {what} ended {result}; nothing identified"

    def record(self, run, first):
        for attempt in range(self.s.retries + 1):
            try:
                capture = self.excite(run)
                break
            except IdentifyError as error:
                if "went 0.5 m or 1 rad" not in str(error) or attempt == self.s.retries:
                    raise
                run = Run(**{**run.__dict__, "amplitude_v": round(0.6 * run.amplitude_v, 2)})
                self.say(f"  beyond the excursion bound: again at {run.amplitude_v:g} V")
        period_s = self.s.tick_us * run.ticks_per_sample * 1e-6
        capture.write_csv(self.s.capture, run.phase, period_s, append=not first,
                          comments=[f"kiwidrive identify: node {self.drive.node_id}, tick {self.s.tick_us:g} us"]
                          if first else ())
        self.say(f"  {run.describe()}: {len(capture)} samples of {period_s * 1e3:g} ms recorded")

    def run(self):
        """The whole procedure; returns 0 with the parameter file written, else raises IdentifyError."""
        if self.s.electrical_only and self.s.electrical_from:
            raise IdentifyError("--electrical-only and --electrical-from exclude each other: the first records "
                                "the electrical phase, the second takes it from a file; nothing run")
        self.drive.wait_heartbeat()
        self.check_no_faults("at the start")
        runs = plan(self.s)
        motion_s = sum(r.duration_ms for _, r in runs) / 1000.0
        self.say(f"kiwidrive identify: node {self.drive.node_id}, {len(runs)} runs, {motion_s:.1f} s of motion "
                 f"(tick {self.s.tick_us:g} us, capture buffer {self.s.capture_samples} samples)")
        if self.s.skip_commissioning:
            self.say("commissioning skipped (--skip-commissioning): this run does not check the wiring")
        if self.s.electrical_from:
            if not os.path.isfile(self.s.electrical_from):
                raise IdentifyError(f"--electrical-from {self.s.electrical_from}: no such file (write it with "
                                    "`kiwidrive identify --electrical-only --tick-us 50`); nothing run")
            self.say(f"electrical phase from {self.s.electrical_from} (--electrical-from): no electrical runs, "
                     "the blocks and floor phases are fitted with its R, L, k_e")
        if self.s.electrical_only:
            self.say("electrical phase only (--electrical-only): per motor what kiwi-ident says below; every "
                     "other value stays the base file's")
            # Whether L is identifiable at this period is kiwi-ident's to say (its is_decimated).
            period_us = next(self.s.tick_us * r.ticks_per_sample for _, r in runs if r.phase == "electrical")
            status = self.ident("identifiable", "--electrical-period-us", f"{period_us:g}")
            if status != 0:
                raise IdentifyError(f"kiwi-ident identifiable failed (exit {status}, above): rebuild "
                                    f"{self.s.kiwi_ident} from this checkout; nothing run")
        for index, (placement, run) in enumerate(runs):
            self.place(placement)
            self.record(run, first=index == 0)
            if run.phase == "commissioning":
                self.say("commissioning (kiwi-ident commission):")
                status = self.ident("commission", self.s.capture, "--base", self.s.base)
                if status == 4:
                    raise IdentifyError("wiring faults found (above): fix them as suggested, then run "
                                        "`kiwidrive identify` again; nothing identified", EXIT_WIRING)
                if self.commissioning_stopped:
                    raise IdentifyError(self.commissioning_stopped)
                if status != 0:
                    raise IdentifyError(f"kiwi-ident commission failed (exit {status}); nothing identified")
        self.say("fit (kiwi-ident fit):")
        candidate = self.s.out + ".candidate"
        only = ["--electrical-only"] if self.s.electrical_only else []
        if self.s.electrical_from:
            only = ["--electrical-from", self.s.electrical_from]
        status = self.ident("fit", self.s.capture, "--base", self.s.base, "--out", candidate, *only)
        if status != 0:
            self.remove(candidate)
            raise IdentifyError(f"the fit was refused (kiwi-ident exit {status}, reason above); nothing written. "
                                f"The capture is in {self.s.capture}")
        if self.s.electrical_only:
            # The held-out run is a floor motion: predicting it needs the mechanical values this run keeps.
            self.say("validation: not run (--electrical-only has no held-out floor motion)")
        else:
            self.say("validation (kiwi-ident validate):")
            argv = ["validate", self.s.capture, "--params", candidate]
            if self.s.plot_dir:
                argv += ["--plot-dir", self.s.plot_dir]
            status = self.ident(*argv)
            if status != 0:
                self.remove(candidate)
                raise IdentifyError(f"validation failed (kiwi-ident exit {status}, above); nothing written")
        os.replace(candidate, self.s.out)
        rate_hz = round(1e6 / self.s.tick_us)
        self.say(f"\nwrote {self.s.out} (how each value was identified is in its header). Next, with the robot "
                 f"disabled:\n  kiwi-gains --params {self.s.out} --rate {rate_hz} --gain-file identified-gains.txt\n"
                 "  kiwidrive gains upload identified-gains.txt --select\n"
                 "From the next enable the drive runs these gains, and its current-sense check compares "
                 "each winding with this robot's own R and k_e, which the uploaded set carries "
                 "(docs/identification.md, \"The drive's own check\").")
        if self.s.electrical_only:
            self.say("Gains designed from this file take the base file's inertias, damping and body: the "
                     "whole procedure (without --electrical-only) identifies them too.")
        return 0

    @staticmethod
    def remove(path):
        try:
            os.remove(path)
        except FileNotFoundError:
            pass


def main(args, network, drive):
    """`kiwidrive identify`: the CLI's entry (cli.py)."""
    settings = Settings(base=args.base, out=args.out, capture=args.capture, kiwi_ident=args.kiwi_ident,
                        plot_dir=args.plot_dir or "", tick_us=args.tick_us, capture_samples=args.capture_samples,
                        commissioning_v=args.commissioning_v, electrical_v=args.electrical_v,
                        blocks_v=args.blocks_v, floor_v=args.floor_v, turn_v=args.turn_v,
                        time_scale=args.time_scale, run_wait_s=args.run_wait, yes=args.yes,
                        setup_command=args.setup_command or "",
                        electrical_only=args.electrical_only, electrical_from=args.electrical_from or "",
                        skip_commissioning=args.skip_commissioning)
    procedure = Procedure(drive, settings)
    try:
        return procedure.run()
    except IdentifyError as error:
        print(f"kiwidrive identify: {error}", file=sys.stderr)
        return error.exit_code
    except CaptureError as error:
        print(f"kiwidrive identify: {error}; nothing identified", file=sys.stderr)
        return 1
