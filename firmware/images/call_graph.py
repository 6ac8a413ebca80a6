"""A firmware image's functions and call graph, from its disassembly.

The tick checks (tick_disassembly_check.py, tick_placement_check.py) walk the
graph from the tick's roots: bl/blx/b.w to a named function and tail calls.
Roots are demangled-name prefixes; every function matching one is a root.
"""
import re
import subprocess
from dataclasses import dataclass, field

FUNCTION = re.compile(r"^([0-9a-f]+) <(.+)>:$")
# "8000abc <kiwi::Foo<int>::bar(int)+0x10>": names may contain '<', '>' and '+'.
TARGET = re.compile(r"^(?:0x)?[0-9a-f]+ <(.+?)(\+0x[0-9a-f]+)?>$")
BRANCHES = ("bl", "blx", "b", "b.w", "b.n") + tuple(f"b{c}{w}" for c in (
    "eq", "ne", "cs", "cc", "mi", "pl", "vs", "vc", "hi", "ls", "ge", "lt", "gt", "le")
    for w in ("", ".w", ".n"))


@dataclass
class Function:
    address: int
    instructions: list = field(default_factory=list)  # (address, mnemonic, operands)


@dataclass
class Branch:
    address: str
    mnemonic: str
    operands: str
    callee: str | None  # None: through a register
    into_function: bool  # to the callee's start, not a label inside it


def disassemble(objdump, elf):
    text = subprocess.run([objdump, "-d", "-C", "--no-show-raw-insn", elf], check=True, capture_output=True,
                          text=True).stdout
    functions, current = {}, None
    for line in text.splitlines():
        match = FUNCTION.match(line)
        if match:
            current = Function(int(match.group(1), 16))
            functions[match.group(2)] = current
            continue
        if current is None:
            continue
        parts = line.strip().split("\t")
        if len(parts) >= 2 and parts[0].endswith(":"):
            operands = parts[2].strip() if len(parts) > 2 else ""
            current.instructions.append((parts[0].rstrip(":"), parts[1].strip(), operands))
    return functions


def branches(function):
    for address, mnemonic, operands in function.instructions:
        base = mnemonic.split(".")[0] if mnemonic not in BRANCHES else mnemonic
        if mnemonic in BRANCHES or base in ("bl", "blx"):
            target = TARGET.match(operands)
            if target:
                yield Branch(address, mnemonic, operands, target.group(1), target.group(2) is None)
            elif base == "blx":
                yield Branch(address, mnemonic, operands, None, False)


def add_arguments(parser):
    parser.add_argument("--objdump", required=True)
    parser.add_argument("--elf", required=True)
    parser.add_argument("--root", action="append", required=True)


def load(arguments):
    """The image's functions and the roots (every function matching a --root
    prefix); None, after saying which, when a prefix matches nothing."""
    functions = disassemble(arguments.objdump, arguments.elf)
    roots = []
    for prefix in arguments.root:
        matches = [name for name in functions if name.startswith(prefix)]
        if not matches:
            print(f"error: no function named {prefix}... in {arguments.elf}")
            return None
        roots.extend(matches)
    return functions, roots


def walk(functions, start, inspect):
    """Every function reachable from start. inspect(name, function) looks at one
    and returns the callees to follow; only functions of the image are followed."""
    reached, stack = set(), list(start)
    while stack:
        name = stack.pop()
        if name in reached:
            continue
        reached.add(name)
        stack.extend(callee for callee in inspect(name, functions[name]) if callee in functions and callee != name)
    return reached


def verdict(findings, label, expect_found, found_text):
    """Prints each finding under label; the exit status is 1 on any finding, or,
    when the check is to prove it can fail (expect_found), on none."""
    for finding in findings:
        print(f"{label}: {finding}")
    if expect_found:
        print(f"{found_text} found, as expected" if findings else f"error: expected {found_text}, found none")
        return 0 if findings else 1
    print(f"{len(findings)} findings ({label})")
    return 1 if findings else 0
