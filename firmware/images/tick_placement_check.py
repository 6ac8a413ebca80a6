#!/usr/bin/python3
"""Checks that a tick and everything it calls run from a given memory region.

    tick_placement_check.py --objdump arm-none-eabi-objdump --elf IMAGE.elf \
        --region 0x10000000:0x10008000 --root SYMBOL [--root SYMBOL ...] [--expect-outside]

Disassembles the image, walks the call graph from each root (bl/blx/b.w to a
named function, tail calls; the same walk as tick_disassembly_check.py) and
fails if a reached function's address lies outside [start, end), or if one
calls through a linker veneer (a long branch out of the region, e.g. to a
library function left in flash). Roots are demangled-name prefixes; every
function matching one is a root (a virtual HAL call cannot be followed, so
the board's implementations are roots of their own). Prints each reached
function with its address. With --expect-outside the verdict is inverted
(proves the check can fail).
"""
import argparse
import re
import shutil
import subprocess
import sys

from tick_disassembly_check import BRANCHES, TARGET

FUNCTION = re.compile(r"^([0-9a-f]+) <(.+)>:$")


def disassemble(objdump, elf):
    text = subprocess.run([objdump, "-d", "-C", "--no-show-raw-insn", elf], check=True, capture_output=True,
                          text=True).stdout
    functions, addresses, current = {}, {}, None
    for line in text.splitlines():
        match = FUNCTION.match(line)
        if match:
            current = match.group(2)
            addresses[current] = int(match.group(1), 16)
            functions[current] = []
            continue
        if current is None:
            continue
        parts = line.strip().split("\t")
        if len(parts) >= 3 and parts[0].endswith(":"):
            functions[current].append((parts[1].strip(), parts[2].strip()))
    return functions, addresses


def veneer_target(objdump, veneer):
    """The demangled function a linker veneer ("___ZN...E_veneer") jumps to."""
    mangled = veneer[2:-len("_veneer")] if veneer.startswith("__") else veneer[:-len("_veneer")]
    filt = shutil.which(objdump.replace("objdump", "c++filt")) or shutil.which("c++filt")
    if filt is None or not mangled.startswith("_Z"):
        return mangled
    return subprocess.run([filt, mangled], check=True, capture_output=True, text=True).stdout.strip()


def callees(instructions):
    for mnemonic, operands in instructions:
        base = mnemonic.split(".")[0] if mnemonic not in BRANCHES else mnemonic
        if mnemonic in BRANCHES or base in ("bl", "blx"):
            target = TARGET.match(operands)
            if target and target.group(2) is None:
                yield target.group(1)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--objdump", required=True)
    parser.add_argument("--elf", required=True)
    parser.add_argument("--region", required=True, help="START:END, hexadecimal")
    parser.add_argument("--root", action="append", required=True)
    parser.add_argument("--expect-outside", action="store_true")
    arguments = parser.parse_args()
    start, end = (int(bound, 16) for bound in arguments.region.split(":"))

    functions, addresses = disassemble(arguments.objdump, arguments.elf)
    stack = []
    for prefix in arguments.root:
        matches = [name for name in functions if name.startswith(prefix)]
        if not matches:
            print(f"error: no function named {prefix}... in {arguments.elf}")
            return 1
        stack.extend(matches)
    reached, outside = set(), []
    while stack:
        name = stack.pop()
        if name in reached:
            continue
        reached.add(name)
        if not start <= addresses[name] < end:
            outside.append(f"{name} at {addresses[name]:#010x}")
        for callee in callees(functions[name]):
            if callee.endswith("_veneer"):
                target = veneer_target(arguments.objdump, callee)
                outside.append(f"{name} calls {target} through {callee} (a long branch out of the region)")
            elif callee in functions and callee != name:
                stack.append(callee)
    print(f"{len(reached)} functions reached; region {start:#010x}..{end:#010x}:")
    for name in sorted(reached, key=lambda n: addresses[n]):
        print(f"  {addresses[name]:#010x} {name}")
    for finding in outside:
        print(f"outside the region: {finding}")
    if arguments.expect_outside:
        print("code outside the region found, as expected" if outside else "error: expected code outside, found none")
        return 0 if outside else 1
    print(f"{len(outside)} functions outside the region")
    return 1 if outside else 0


if __name__ == "__main__":
    sys.exit(main())
