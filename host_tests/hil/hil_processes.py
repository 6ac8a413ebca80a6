"""The processes a Python HIL test starts (kiwi-fw, kiwi-plant): each logs to
a file in the test's own work directory and runs below the test's priority
(as-hardware: they stand in for hardware); close() stops them all and prints
their logs, so a failing test shows what the drive and the plant said."""

import shutil
import subprocess
import sys
import tempfile
from pathlib import Path


AS_HARDWARE = Path(__file__).resolve().parent / "as-hardware"


class Processes:
    def __init__(self, prefix):
        self.work = Path(tempfile.mkdtemp(prefix=prefix))
        self._started = []

    def start(self, name, *argv):
        log = open(self.work / f"{name}.log", "w+")
        process = subprocess.Popen([str(AS_HARDWARE)] + [str(a) for a in argv], stdout=log, stderr=subprocess.STDOUT)
        self._started.append((name, process, log))
        return process, log

    def stop(self, *names):
        """Stops the named processes (their logs printed), keeping the work directory."""
        for entry in [e for e in self._started if e[0] in names]:
            self._started.remove(entry)
            self._end([entry])

    def close(self):
        self._end(self._started)
        self._started.clear()
        shutil.rmtree(self.work, ignore_errors=True)

    @staticmethod
    def _end(started):
        for _, process, _ in started:
            if process.poll() is None:
                process.terminate()
        for name, process, log in started:
            try:
                process.wait(10)
            except subprocess.TimeoutExpired:
                process.kill()
            log.seek(0)
            print(f"--- {name}\n{log.read()}", file=sys.stderr)
            log.close()
