"""The tests' side of tests/e2e/programs/line_server.py: start a program that joins a running set,
ask it one line at a time (one JSON reply each), and end it (quit, then its process group by PID)."""

import json
import os
import subprocess

from test_processes import PROGRAMS, VENV_PY, alive


class LineClient:
    def __init__(self, program, *args):
        self.what = program
        self.p = subprocess.Popen(
            [str(VENV_PY), str(PROGRAMS / program), *map(str, args)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            process_group=0,
        )

    def ask(self, line):
        self.p.stdin.write(line + "\n")
        self.p.stdin.flush()
        out = self.p.stdout.readline()
        assert out, f"{self.what} ended (status {self.p.poll()})"
        return json.loads(out)

    def close(self):
        if self.p.poll() is None:
            try:
                self.p.stdin.write("quit\n")
                self.p.stdin.close()
            except OSError:
                pass
            try:
                self.p.wait(10)
            except subprocess.TimeoutExpired:
                os.killpg(self.p.pid, 9)
                self.p.wait(5)
        assert not alive(self.p.pid)
