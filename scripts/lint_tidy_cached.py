#!/usr/bin/python3
"""Runs clang-tidy on one translation unit of a compile database, and skips it
when a clean result for the same input is cached (scripts/lint).

The key is what clang-tidy's result depends on: its version, every
.clang-tidy file, the TU's flags and the TU as clang preprocesses it with
comments kept (NOLINT lives in comments), with the checkout's and build
directory's paths replaced, so a second clean clone on the same machine finds
the first one's entries. Only clean results are cached: a finding always runs
again. Where the TU does not preprocess, clang-tidy runs uncached.

usage: lint_tidy_cached.py DATABASE_DIR REPO_ROOT CACHE_DIR FILE
       (CACHE_DIR empty: no cache). Exit status and output are clang-tidy's.
"""

import hashlib
import json
import os
import shlex
import subprocess
import sys
import time

EXTRA_ARGS = ["--extra-arg=-Wno-unknown-warning-option"]
ENTRY_LIFETIME_S = 30 * 86400  # entries unused this long are pruned


def tidy(database_dir, path):
    return subprocess.run(["clang-tidy", "--quiet", "-p", database_dir, *EXTRA_ARGS, path]).returncode


def preprocessed(entry):
    """The TU through clang's preprocessor with comments, or None."""
    args = shlex.split(entry["command"]) if "command" in entry else list(entry["arguments"])
    command, skip = ["clang++"], False
    for arg in args[1:]:
        if skip:
            skip = False
        elif arg in ("-o", "-MF", "-MT", "-MQ"):
            skip = True
        elif arg not in ("-c", "-MD", "-MMD") and arg != entry["file"]:
            command.append(arg)
    command += ["-Wno-unknown-warning-option", "-E", "-C", entry["file"]]
    result = subprocess.run(command, cwd=entry["directory"], capture_output=True)
    return result.stdout if result.returncode == 0 else None


def cache_key(repo_root, database_dir, entry, text):
    digest = hashlib.sha256()
    version = subprocess.run(["clang-tidy", "--version"], capture_output=True).stdout
    digest.update(version)
    configs = subprocess.run(["git", "-C", repo_root, "ls-files", "-co", "--exclude-standard", "*.clang-tidy",
                              ".clang-tidy"], capture_output=True, text=True).stdout.split()
    for config in sorted(set(configs)):
        digest.update(config.encode())
        with open(os.path.join(repo_root, config), "rb") as f:
            digest.update(f.read())
    build_dir = os.path.dirname(os.path.abspath(database_dir))
    for value in (json.dumps(entry, sort_keys=True).encode(), text):
        for path, placeholder in ((build_dir, b"@BUILD@"), (repo_root, b"@ROOT@")):
            value = value.replace(path.encode(), placeholder)
        digest.update(value)
    return digest.hexdigest()


def prune(cache_dir):
    now = time.time()
    for name in os.listdir(cache_dir):
        entry = os.path.join(cache_dir, name)
        if now - os.path.getmtime(entry) > ENTRY_LIFETIME_S:
            os.remove(entry)


def main():
    database_dir, repo_root, cache_dir, path = sys.argv[1:5]
    repo_root = os.path.abspath(repo_root)
    if not cache_dir:
        return tidy(database_dir, path)
    with open(os.path.join(database_dir, "compile_commands.json")) as f:
        entry = next((e for e in json.load(f) if os.path.normpath(os.path.join(e["directory"], e["file"])) == path),
                     None)
    text = preprocessed(entry) if entry is not None else None
    if text is None:
        return tidy(database_dir, path)
    marker = os.path.join(cache_dir, cache_key(repo_root, database_dir, entry, text))
    if os.path.exists(marker):
        os.utime(marker)
        print(f"lint: cached {os.path.relpath(path, repo_root)}", flush=True)
        return 0
    status = tidy(database_dir, path)
    if status == 0:
        try:  # a cache that cannot be written only costs the next run time
            os.makedirs(cache_dir, exist_ok=True)
            open(marker, "w").close()
            prune(cache_dir)
        except OSError as error:
            print(f"lint: clang-tidy cache not written ({error})", file=sys.stderr)
    return status


if __name__ == "__main__":
    sys.exit(main())
