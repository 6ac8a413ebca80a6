#!/usr/bin/python3
"""Checks that a function and everything it calls use no floating point.

    tick_disassembly_check.py --objdump arm-none-eabi-objdump --elf IMAGE.elf \
        --root SYMBOL [--root SYMBOL ...] [--expect-float]

Disassembles the image, walks the call graph from each root (call_graph.py),
and fails if any reached function contains a
floating-point instruction (VFP: v<op> mnemonics such as vadd, vmul, vldr,
vmov, vcvt) or calls a soft-float helper of libgcc (__aeabi_f*, __aeabi_d*,
__aeabi_[fd]*cmp*, __addsf3, __muldf3, ...). Prints the reached functions and
the offending instructions. With --expect-float the verdict is inverted: the
test passes only when floating point *is* found (proves the check can fail).
Roots are matched against demangled names by prefix, so "kiwi::Foo::tick(" works.
"""
import argparse
import re
import sys

from call_graph import add_arguments, branches, load, verdict, walk

SOFT_FLOAT = re.compile(
    r"^(__aeabi_(f|d|i2f|i2d|ui2f|ui2d|l2f|l2d|ul2f|ul2d|f2|d2|cf|cd)\w*|"
    r"__(add|sub|mul|div|neg|cmp|eq|ne|lt|le|gt|ge|unord)(sf|df)\d?|"
    r"__(fix|fixuns|float|floatun|extend|trunc)\w*(sf|df)\w*)$")


def is_float_instruction(mnemonic):
    # VFP/FPv4 instructions all start with 'v' in UAL (vadd.f32, vldr, vmov, vcvt, vmrs, ...).
    return mnemonic.startswith("v")


def find_floating_point(functions, start):
    findings = []

    def inspect(name, function):
        for address, mnemonic, operands in function.instructions:
            if is_float_instruction(mnemonic):
                findings.append(f"{name}: {address}: {mnemonic} {operands}")
        for branch in branches(function):
            if branch.callee is None:  # through a register: the callee cannot be checked
                findings.append(f"{name}: {branch.address}: {branch.mnemonic} {branch.operands} (indirect call, unchecked)")
            elif SOFT_FLOAT.match(branch.callee):
                findings.append(f"{name}: {branch.address}: {branch.mnemonic} {branch.callee} (soft-float helper)")
            elif branch.into_function:
                yield branch.callee

    return walk(functions, start, inspect), findings


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_arguments(parser)
    parser.add_argument("--expect-float", action="store_true")
    arguments = parser.parse_args()

    image = load(arguments)
    if image is None:
        return 1
    functions, start = image
    reached, findings = find_floating_point(functions, start)
    instructions = sum(len(functions[name].instructions) for name in reached)
    print(f"{len(reached)} functions ({instructions} instructions) reached from {', '.join(start)}:")
    for name in sorted(reached):
        print(f"  {name}")
    return verdict(findings, "floating point", arguments.expect_float, "floating point")

if __name__ == "__main__":
    sys.exit(main())
