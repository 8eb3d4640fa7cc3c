"""The hostile-input battery (test/hostile/hostile_inputs.py) against map_builder_cli: every input is
answered, within the time limit and under the memory limit, with a clear one-line message naming
the model file, and never with a signal.

Run by scripts/test with MAP_BUILDER_CLI naming the map_builder_cli of the build; the worker's limits
are lowered (1 GiB, 10 s) so that the battery stays short and a limit that did not hold shows.
"""
import atexit
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import threading
import time

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "test" / "hostile"))
import hostile_inputs  # noqa: E402

CLI = os.environ.get("MAP_BUILDER_CLI", "")
MEMORY_LIMIT_MB = 1024
TIME_LIMIT_S = 10
# The longest a message may be: a value is never echoed whole.
MESSAGE_LIMIT = 2000


# Written once at collection, removed at exit; none without a CLI to run them against.
FOLDER = tempfile.mkdtemp(prefix="map_builder_hostile_battery_") if CLI else ""
CASES = hostile_inputs.make_battery(FOLDER) if CLI else []
if FOLDER:
    atexit.register(shutil.rmtree, FOLDER, True)


def test_the_battery_covers_every_class(tmp_path):
    cases = CASES or hostile_inputs.make_battery(str(tmp_path))
    assert len(cases) >= 60
    assert {c.klass for c in cases} >= {"crash", "hang", "memory", "wrong map", "message", "format"}


def run_cli(case, cache, folder):
    """map_builder_cli --load-only on the case: (exit status or -signal, stdout, stderr, seconds, peak MiB)."""
    env = dict(os.environ, XDG_CACHE_HOME=cache)
    for name, first in case.env.items():
        env[name] = first + os.pathsep + env.get(name, "")
    args = [CLI, "--load-only", "--verbose", "--no-load-cache", "--load-memory-limit-mb", str(MEMORY_LIMIT_MB),
            "--load-time-limit", str(TIME_LIMIT_S)]
    start = time.monotonic()
    with open(os.path.join(folder, "out"), "w+b") as out, open(os.path.join(folder, "err"), "w+b") as err:
        process = subprocess.Popen(args + ["--model", case.model], stdout=out, stderr=err, env=env)
        watchdog = threading.Timer(TIME_LIMIT_S + 30, process.kill)
        watchdog.start()
        # wait4: the peak of this CLI and of its worker (a descendant it waited for), not of earlier children.
        _, status, usage = os.wait4(process.pid, 0)
        watchdog.cancel()
        process.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        err.seek(0)
        return process.returncode, out.read().decode(errors="replace"), err.read().decode(errors="replace"), \
            time.monotonic() - start, usage.ru_maxrss / 1024


@pytest.mark.skipif(not CLI, reason="MAP_BUILDER_CLI is not set (scripts/test sets it)")
@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_each_hostile_input_is_answered_clearly(case, tmp_path):
    name = case.name
    code, out, err, seconds, peak_mib = run_cli(case, str(tmp_path / "cache"), str(tmp_path))
    assert code in (0, 1), "%s: exit status %d (a signal is negative)\n%s" % (name, code, err[-2000:])
    assert seconds < TIME_LIMIT_S + 15, "%s: took %.1f s" % (name, seconds)
    assert peak_mib < MEMORY_LIMIT_MB + 256, "%s: peak %.0f MiB" % (name, peak_mib)
    for line in (out + err).splitlines():
        assert len(line) <= MESSAGE_LIMIT, "%s: a line of %d bytes: %s..." % (name, len(line), line[:300])
    if case.outcome == "loaded":
        assert code == 0, "%s: refused: %s" % (name, err)
    if case.outcome == "refused":
        assert code == 1, "%s: loaded:\n%s" % (name, out)
    if code == 1:
        errors = [line for line in err.splitlines() if not line.startswith("map_builder_cli: warning: ")]
        assert len(errors) == 1, "%s: not one line:\n%s" % (name, err)
        message = errors[0]
        assert os.path.basename(case.model) in message, "%s: the message does not name the file: %s" % (name, message)
        for word in case.words:
            assert word.lower() in message.lower(), "%s: '%s' not in: %s" % (name, word, message)
