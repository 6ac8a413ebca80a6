"""The host-asan run plan (scripts/asan): reads CTest's JSON listing of the
selected tests on stdin and prints three lines: the build targets their
commands (and environments) need, a regex selecting exactly those tests, and their number.

usage: ctest --show-only=json-v1 ... | asan_plan.py BUILD_DIR
"""
import json, os, re, shlex, subprocess, sys
build = os.path.realpath(sys.argv[1])
data = json.load(sys.stdin)
# The build system's targets: a name taken from a test is kept only if it is one.
known = {line.split(":")[0] for line in subprocess.run(
    ["ninja", "-C", build, "-t", "targets", "all"], check=True, capture_output=True, text=True).stdout.splitlines()}
# A test whose program is not built yet has no resolved command in the CTest
# listing; the generated CTestTestfile.cmake files still name it.
declared = {}
for directory, _, files in os.walk(build):
    if "CTestTestfile.cmake" in files:
        text = open(os.path.join(directory, "CTestTestfile.cmake"), encoding="utf-8").read()
        for name, program in re.findall(r"add_test\(\[=\[(.+?)\]=\] \"([^\"]+)\"", text):
            declared[name] = [program]
tests, targets = [], set()
for test in data["tests"]:
    tests.append(test["name"])
    # Programs named on the command line, also inside a "sh -c '...'" string,
    # and those handed over in the test's environment (NAME=program).
    words = list(test.get("command") or declared.get(test["name"], []))
    for prop in test.get("properties", []):
        if prop.get("name") == "ENVIRONMENT":
            words += [value.split("=", 1)[1] for value in prop["value"] if "=" in value]
    for arg in words:
        for word in shlex.split(arg) if " " in arg else [arg]:
            path = os.path.realpath(word) if os.path.isabs(word) else ""
            if path.startswith(build + os.sep):
                targets.add(os.path.relpath(path, build))
missing = sorted(t for t in targets if t not in known and os.path.basename(t) not in known)
targets = {t if t in known else os.path.basename(t) for t in targets if t in known or os.path.basename(t) in known}
print("asan: not build targets (data files or unknown): " + " ".join(missing), file=sys.stderr)
print(" ".join(sorted(targets)))
print("^(" + "|".join(t.replace(".", "\\.") for t in tests) + ")$")
print(len(tests))
