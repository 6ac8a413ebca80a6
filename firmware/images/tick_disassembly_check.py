#!/usr/bin/python3
"""Checks that a function and everything it calls use no floating point.

    tick_disassembly_check.py --objdump arm-none-eabi-objdump --elf IMAGE.elf \
        --root SYMBOL [--root SYMBOL ...] [--expect-float]

Disassembles the image, walks the call graph from each root (bl/blx/b.w to a
named function, and tail calls), and fails if any reached function contains a
floating-point instruction (VFP: v<op> mnemonics such as vadd, vmul, vldr,
vmov, vcvt) or calls a soft-float helper of libgcc (__aeabi_f*, __aeabi_d*,
__aeabi_[fd]*cmp*, __addsf3, __muldf3, ...). Prints the reached functions and
the offending instructions. With --expect-float the verdict is inverted: the
test passes only when floating point *is* found (proves the check can fail).
Roots are matched against demangled names by prefix, so "kiwi::Foo::tick(" works.
"""
import argparse
import re
import subprocess
import sys

SOFT_FLOAT = re.compile(
    r"^(__aeabi_(f|d|i2f|i2d|ui2f|ui2d|l2f|l2d|ul2f|ul2d|f2|d2|cf|cd)\w*|"
    r"__(add|sub|mul|div|neg|cmp|eq|ne|lt|le|gt|ge|unord)(sf|df)\d?|"
    r"__(fix|fixuns|float|floatun|extend|trunc)\w*(sf|df)\w*)$")
FUNCTION = re.compile(r"^([0-9a-f]+) <(.+)>:$")
# "8000abc <kiwi::Foo<int>::bar(int)+0x10>": names may contain '<', '>' and '+'.
TARGET = re.compile(r"^(?:0x)?[0-9a-f]+ <(.+?)(\+0x[0-9a-f]+)?>$")
BRANCHES = ("bl", "blx", "b", "b.w", "b.n") + tuple(f"b{c}{w}" for c in (
    "eq", "ne", "cs", "cc", "mi", "pl", "vs", "vc", "hi", "ls", "ge", "lt", "gt", "le")
    for w in ("", ".w", ".n"))


def disassemble(objdump, elf):
    text = subprocess.run([objdump, "-d", "-C", "--no-show-raw-insn", elf], check=True, capture_output=True,
                          text=True).stdout
    functions = {}
    current = None
    for line in text.splitlines():
        match = FUNCTION.match(line)
        if match:
            current = match.group(2)
            functions[current] = []
            continue
        if current is None:
            continue
        parts = line.strip().split("\t")
        if len(parts) >= 2 and parts[0].endswith(":"):
            mnemonic = parts[1].strip()
            operands = parts[2].strip() if len(parts) > 2 else ""
            functions[current].append((parts[0].rstrip(":"), mnemonic, operands))
    return functions


def is_float_instruction(mnemonic):
    # VFP/FPv4 instructions all start with 'v' in UAL (vadd.f32, vldr, vmov, vcvt, vmrs, ...).
    return mnemonic.startswith("v")


def walk(functions, roots):
    reached, stack, findings = set(), list(roots), []
    while stack:
        name = stack.pop()
        if name in reached:
            continue
        reached.add(name)
        for address, mnemonic, operands in functions.get(name, []):
            if is_float_instruction(mnemonic):
                findings.append(f"{name}: {address}: {mnemonic} {operands}")
            base = mnemonic.split(".")[0] if mnemonic not in BRANCHES else mnemonic
            if mnemonic in BRANCHES or base in ("bl", "blx"):
                target = TARGET.match(operands)
                if not target:
                    if base == "blx":  # through a register: the callee cannot be checked
                        findings.append(f"{name}: {address}: {mnemonic} {operands} (indirect call, unchecked)")
                    continue
                callee = target.group(1)
                if SOFT_FLOAT.match(callee):
                    findings.append(f"{name}: {address}: {mnemonic} {callee} (soft-float helper)")
                    continue
                if target.group(2) is None and callee in functions and callee != name:
                    stack.append(callee)
    return reached, findings


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--objdump", required=True)
    parser.add_argument("--elf", required=True)
    parser.add_argument("--root", action="append", required=True)
    parser.add_argument("--expect-float", action="store_true")
    arguments = parser.parse_args()

    functions = disassemble(arguments.objdump, arguments.elf)
    roots = []
    for prefix in arguments.root:
        matches = [name for name in functions if name.startswith(prefix)]
        if not matches:
            print(f"error: no function named {prefix}... in {arguments.elf}")
            return 1
        roots.extend(matches)
    reached, findings = walk(functions, roots)
    instructions = sum(len(functions.get(name, [])) for name in reached)
    print(f"{len(reached)} functions ({instructions} instructions) reached from {', '.join(roots)}:")
    for name in sorted(reached):
        print(f"  {name}")
    for finding in findings:
        print(f"floating point: {finding}")
    if arguments.expect_float:
        print("floating point found, as expected" if findings else "error: expected floating point, found none")
        return 0 if findings else 1
    print(f"{len(findings)} floating-point instructions or soft-float calls")
    return 1 if findings else 0


if __name__ == "__main__":
    sys.exit(main())
