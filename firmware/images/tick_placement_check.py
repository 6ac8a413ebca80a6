#!/usr/bin/python3
"""Checks that a tick and everything it calls run from a given memory region.

    tick_placement_check.py --objdump arm-none-eabi-objdump --elf IMAGE.elf \
        --region 0x10000000:0x10008000 --root SYMBOL [--root SYMBOL ...] [--expect-outside]

Disassembles the image, walks the call graph from each root (call_graph.py)
and fails if a reached function's address lies outside [start, end), or if
one calls through a linker veneer (a long branch out of the region, e.g. to a
library function left in flash). Roots are demangled-name prefixes; every
function matching one is a root (a virtual HAL call cannot be followed, so
the board's implementations are roots of their own). Prints each reached
function with its address. With --expect-outside the verdict is inverted
(proves the check can fail).
"""
import argparse
import shutil
import subprocess
import sys

from call_graph import add_arguments, branches, load, verdict, walk


def veneer_target(objdump, veneer):
    """The demangled function a linker veneer ("___ZN...E_veneer") jumps to."""
    mangled = veneer[2:-len("_veneer")] if veneer.startswith("__") else veneer[:-len("_veneer")]
    filt = shutil.which(objdump.replace("objdump", "c++filt")) or shutil.which("c++filt")
    if filt is None or not mangled.startswith("_Z"):
        return mangled
    return subprocess.run([filt, mangled], check=True, capture_output=True, text=True).stdout.strip()


def find_outside(functions, start, region, objdump):
    begin, end = region
    outside = []

    def inspect(name, function):
        if not begin <= function.address < end:
            outside.append(f"{name} at {function.address:#010x}")
        for branch in branches(function):
            if not branch.into_function:
                continue
            if branch.callee.endswith("_veneer"):
                target = veneer_target(objdump, branch.callee)
                outside.append(f"{name} calls {target} through {branch.callee} (a long branch out of the region)")
            else:
                yield branch.callee

    return walk(functions, start, inspect), outside


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_arguments(parser)
    parser.add_argument("--region", required=True, help="START:END, hexadecimal")
    parser.add_argument("--expect-outside", action="store_true")
    arguments = parser.parse_args()
    begin, end = (int(bound, 16) for bound in arguments.region.split(":"))

    image = load(arguments)
    if image is None:
        return 1
    functions, start = image
    reached, outside = find_outside(functions, start, (begin, end), arguments.objdump)
    print(f"{len(reached)} functions reached; region {begin:#010x}..{end:#010x}:")
    for name in sorted(reached, key=lambda n: functions[n].address):
        print(f"  {functions[name].address:#010x} {name}")
    return verdict(outside, "outside the region", arguments.expect_outside, "code outside the region")

if __name__ == "__main__":
    sys.exit(main())
