#!/usr/bin/python3
"""scripts/lint_tidy_cached.py: a clean result is reused by a second checkout
of the same code, a change to a TU or to a header it includes analyses it
again, and a finding is never cached.

usage: lint_tidy_cache_test.py REPO_ROOT
"""

import json
import pathlib
import shutil
import subprocess
import sys
import tempfile
import unittest

SCRIPT = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ".").resolve() / "scripts" / "lint_tidy_cached.py"
CONFIG = SCRIPT.parent.parent / ".clang-tidy"
CLEAN = '#include "value.hpp"\nint next_value(int value) { return value + kStep; }\n'
FINDING = "int read_after_delete(int* value) { delete value; return *value; }\n"


class TidyCache(unittest.TestCase):
    def setUp(self):
        self.work = pathlib.Path(tempfile.mkdtemp(prefix="tidy-cache-test."))
        self.cache = self.work / "cache"

    def tearDown(self):
        shutil.rmtree(self.work)

    def checkout(self, name, source=CLEAN, header="constexpr int kStep = 1;\n"):
        root = self.work / name
        (root / "src").mkdir(parents=True)
        (root / "build" / "lint").mkdir(parents=True)
        shutil.copy(CONFIG, root / ".clang-tidy")
        (root / "src" / "value.hpp").write_text(header)
        (root / "src" / "value.cpp").write_text(source)
        subprocess.run(["git", "init", "-q", str(root)], check=True)
        subprocess.run(["git", "-C", str(root), "add", "-A"], check=True)
        file = root / "src" / "value.cpp"
        entry = {"directory": str(root / "build"), "file": str(file),
                 "command": f"/usr/bin/c++ -std=c++20 -I{root}/src -c {file} -o value.o"}
        (root / "build" / "lint" / "compile_commands.json").write_text(json.dumps([entry]))
        return root

    def lint(self, root):
        result = subprocess.run(["/usr/bin/python3", str(SCRIPT), str(root / "build" / "lint"), str(root),
                                 str(self.cache), str(root / "src" / "value.cpp")], capture_output=True, text=True)
        return result.returncode, "lint: cached" in result.stdout

    def test_a_second_checkout_of_clean_code_is_not_analysed_again(self):
        self.assertEqual((0, False), self.lint(self.checkout("first")))
        self.assertEqual((0, True), self.lint(self.checkout("second")))

    def test_a_changed_header_is_analysed_again(self):
        self.assertEqual((0, False), self.lint(self.checkout("first")))
        self.assertEqual((0, False), self.lint(self.checkout("second", header="constexpr int kStep = 2;\n")))

    def test_a_finding_fails_every_time_and_is_never_cached(self):
        root = self.checkout("first", source=FINDING)
        self.assertEqual((1, False), self.lint(root))
        self.assertEqual((1, False), self.lint(root))
        self.assertFalse(self.cache.exists() and any(self.cache.iterdir()))


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0], "-v"])
