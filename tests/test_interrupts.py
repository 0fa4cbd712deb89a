"""Real processes, real signals (cli.interrupts): SIGINT / SIGTERM at random moments stop the
command with one line and 130 / 143, leave the old file as it was and no temporary file;
a pipe closed early and a full stdout end quietly or on one line."""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from augerviz.recording.reader import validate_recording

REPO = Path(__file__).resolve().parents[1]
ENTRY = "import sys; from augerviz.cli import main; sys.exit(main())"
SCENARIO = {
    "name": "short",
    "title": "short run",
    "site": "test",
    "duration_s": 40.0,
    "auger_length_m": [[0.0, 1.5]],
    "depth_start_m": 0.5,
    "rate_of_penetration_mm_s": 0.3,
    "rotation_speed_rpm": [[0.0, 20.0]],
}


def spawn(*args: str, cwd: Path, stdout: int | None = subprocess.PIPE) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-c", ENTRY, *args],
        cwd=cwd,
        stdout=stdout,
        stderr=subprocess.PIPE,
        text=True,
    )


def wait_ready(proc: subprocess.Popen[str], timeout_s: float = 60.0) -> bool:
    """Wait until the command has installed its SIGTERM handler (SigCgt bit 15); False if it
    finished first."""
    status = Path(f"/proc/{proc.pid}/status")
    end = time.monotonic() + timeout_s
    while time.monotonic() < end and proc.poll() is None:
        try:
            caught = next(
                line for line in status.read_text().splitlines() if line.startswith("SigCgt:")
            )
        except (OSError, StopIteration):
            return False
        if int(caught.split()[1], 16) & (1 << (signal.SIGTERM - 1)):
            return True
        time.sleep(0.005)
    return False


def hidden(directory: Path) -> list[str]:
    return sorted(p.name for p in directory.iterdir() if p.name.startswith("."))


def report(proc: subprocess.Popen[str], out: str | None, err: str) -> str:
    """What the process said, for an assertion's message: a failure at a random moment is
    rarely reproduced, so it has to explain itself."""
    return f"exit code {proc.returncode}\n--- stderr:\n{err}--- stdout:\n{out or ''}"


@pytest.fixture(scope="module")
def scenario_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = tmp_path_factory.mktemp("sig")
    (d / "short.json").write_text(json.dumps(SCENARIO))
    proc = subprocess.run(
        [sys.executable, "-c", ENTRY, "simulate", "short.json", "-o", "old.h5", "--seed", "1"],
        cwd=d,
        capture_output=True,
        text=True,
        check=True,
    )
    assert proc.returncode == 0
    return d


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_simulate_signals_at_random_moments_keep_the_old_file(
    scenario_dir: Path, signum: int
) -> None:
    old = (scenario_dir / "old.h5").read_bytes()
    rng = random.Random(signum)
    interrupted = 0
    for _ in range(6):
        proc = spawn("simulate", "short.json", "-o", "old.h5", "--seed", "2", cwd=scenario_dir)
        if wait_ready(proc):
            time.sleep(rng.uniform(0.0, 0.4))
            proc.send_signal(signum)
        out, err = proc.communicate(timeout=120)
        said = report(proc, out, err)
        assert hidden(scenario_dir) == [], said
        if proc.returncode == 0:  # the signal came after the file was published
            assert err == "", said
            validate_recording(scenario_dir / "old.h5")
            (scenario_dir / "old.h5").write_bytes(old)
            continue
        interrupted += 1
        assert proc.returncode == 128 + signum, said
        name = signal.Signals(signum).name
        assert err == f"augerviz simulate: interrupted ({name})\n", said
        assert (scenario_dir / "old.h5").read_bytes() == old, said
    assert interrupted >= 3  # most moments fall inside the ~1 s of synthesis


def test_batch_sigint_stops_with_one_line(tmp_path: Path) -> None:
    rows = "\n".join(f"{1 + i % 3},0.1" for i in range(120_000))
    (tmp_path / "big.csv").write_text("length,depth\n" + rows + "\n")
    rng = random.Random(0)
    interrupted = 0
    for _ in range(5):
        proc = spawn("frequencies", "--batch", "big.csv", "--json", cwd=tmp_path)
        if wait_ready(proc):
            time.sleep(rng.uniform(0.0, 0.5))
            proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=120)
        said = report(proc, out[-2000:], err)
        if proc.returncode == 0:
            assert err == "" and out.count("\n") == 120_000, said
            continue
        interrupted += 1
        assert proc.returncode == 130, said
        assert err == "augerviz frequencies: interrupted (SIGINT)\n", said
    assert interrupted >= 3


def test_import_sigterm_keeps_the_old_output_and_no_temp_file(tmp_path: Path) -> None:
    t = np.arange(200_000) / 1000.0
    v = np.random.default_rng(0).normal(size=(t.size, 2))
    lines = "\n".join(
        f"{a:.3f},{b:.6g},{c:.6g}" for a, b, c in zip(t, v[:, 0], v[:, 1], strict=True)
    )
    (tmp_path / "ldv.csv").write_text("time_s,a,b\n" + lines + "\n")
    (tmp_path / "out.h5").write_bytes(b"the old output")
    args = ("import", "csv", "ldv.csv", "-o", "out.h5", "--sensor-position", "0.2")
    args += ("--depth", "0.5", "--length", "1.5", "--rpm", "20")
    rng = random.Random(1)
    interrupted = 0
    for _ in range(4):
        proc = spawn(*args, cwd=tmp_path)
        if wait_ready(proc):
            time.sleep(rng.uniform(0.0, 1.0))
            proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=120)
        said = report(proc, out, err)
        assert hidden(tmp_path) == [], said
        if proc.returncode == 0:
            assert validate_recording(tmp_path / "out.h5").n_samples == 200_000
            (tmp_path / "out.h5").write_bytes(b"the old output")
            continue
        interrupted += 1
        assert proc.returncode == 143, said
        assert err == "augerviz import: interrupted (SIGTERM)\n", said
        assert (tmp_path / "out.h5").read_bytes() == b"the old output", said
    assert interrupted >= 2


def test_a_pipe_closed_early_ends_quietly(tmp_path: Path) -> None:
    rows = "\n".join(f"{1 + i % 3},0.1" for i in range(50_000))
    (tmp_path / "big.csv").write_text("length,depth\n" + rows + "\n")
    commands = [
        ("frequencies", "--batch", "big.csv", "--json"),
        ("diagnose", str(REPO / "recordings" / "devon2006_jam.h5"), "--json"),
        ("diagnose", str(REPO / "recordings" / "devon2006_jam.h5")),
    ]
    for args in commands:
        proc = spawn(*args, cwd=tmp_path)
        assert proc.stdout is not None
        first = proc.stdout.readline()  # like `| head -1`
        proc.stdout.close()
        _, err = proc.communicate(timeout=300)
        assert first.strip()
        assert (proc.returncode, err) == (0, ""), args


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="no /dev/full")
def test_output_to_dev_full_is_one_line_exit_2(tmp_path: Path) -> None:
    for args in (("frequencies",), ("frequencies", "--json"), ("calibrate",)):
        with open("/dev/full", "w") as full:
            proc = spawn(*args, cwd=tmp_path, stdout=full.fileno())
            _, err = proc.communicate(timeout=120)
        assert proc.returncode == 2
        assert err == f"augerviz {args[0]}: error: No space left on device\n"
    assert os.listdir(tmp_path) == []


#: ``augerviz frequencies`` as the program (``sys.exit(main())``) with its handler replaced by
#: BODY: a command that meets a signal the way a library can make it look.
PROGRAM = """
import os, signal, sys, time
from pathlib import Path
import augerviz.cli.models
from augerviz.cli.interrupts import checkpoint, staged

def signalled():
    signal.raise_signal(signal.SIGINT)  # Ctrl-C, here (the handler runs before this returns)
    time.sleep(0.5)  # work after it (reached only where the signal comes too late)

def handler(args):
{body}
    print("finished")
    return 0

augerviz.cli.models._frequencies = handler
from augerviz.cli import main
rc = main()
{after}
sys.exit(rc)
"""

#: How a library can hand on the KeyboardInterrupt a signal raised inside it.
DISGUISES = {
    # pybind11 raises ImportError from an exception raised while an extension module
    # initialises: CI's exit 1 (scipy.optimize._highspy._core, imported by simulate).
    "an ImportError from it": """
    try:
        signalled()
    except KeyboardInterrupt as exc:
        raise ImportError("initialization failed") from exc""",
    "another exception, without the chain": """
    try:
        signalled()
    except KeyboardInterrupt:
        failed = True
    if failed:
        raise RuntimeError("something went wrong")""",
    "swallowed, up to the next checkpoint": """
    try:
        signalled()
    except KeyboardInterrupt:
        pass
    checkpoint()""",
    "lost in a finaliser, up to the next checkpoint": """
    class Finalised:
        def __del__(self):
            signalled()

    Finalised()  # Python prints "Exception ignored in …" and goes on
    checkpoint()""",
    "swallowed, up to the publication of a file": """
    try:
        signalled()
    except KeyboardInterrupt:
        pass
    with staged(Path("out.txt")) as stage:
        stage.write_text("new")""",
}


def program(tmp_path: Path, body: str, after: str = "") -> subprocess.CompletedProcess[str]:
    code = PROGRAM.format(body=body, after=after)
    return subprocess.run(
        [sys.executable, "-c", code, "frequencies"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )


@pytest.mark.parametrize("disguise", DISGUISES)
def test_a_signal_a_library_hands_on_as_something_else_is_one_line(
    tmp_path: Path, disguise: str
) -> None:
    (tmp_path / "out.txt").write_text("old")
    proc = program(tmp_path, DISGUISES[disguise])
    said = f"exit code {proc.returncode}\n--- stderr:\n{proc.stderr}--- stdout:\n{proc.stdout}"
    assert proc.returncode == 130, said
    assert proc.stderr == "augerviz frequencies: interrupted (SIGINT)\n", said
    assert proc.stdout == "", said
    assert (tmp_path / "out.txt").read_text() == "old"
    assert hidden(tmp_path) == []


def test_a_signal_lost_in_a_finaliser_stops_the_command_at_its_end(tmp_path: Path) -> None:
    # CI: a SIGTERM during simulate's imports raised in a weakref callback of importlib's.
    body = """
    class Finalised:
        def __del__(self):
            signalled()

    Finalised()"""
    proc = program(tmp_path, body)
    said = f"exit code {proc.returncode}\n--- stderr:\n{proc.stderr}--- stdout:\n{proc.stdout}"
    assert (proc.returncode, proc.stdout) == (130, "finished\n"), said
    assert proc.stderr == "augerviz frequencies: interrupted (SIGINT)\n", said


def test_a_signal_after_the_file_was_published_is_too_late(tmp_path: Path) -> None:
    body = """
    with staged(Path("out.txt")) as stage:
        stage.write_text("new")
    signalled()"""
    proc = program(tmp_path, body)
    assert (proc.returncode, proc.stderr, proc.stdout) == (0, "", "finished\n")
    assert (tmp_path / "out.txt").read_text() == "new"


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_signals_after_the_command_ended_change_nothing(tmp_path: Path, signum: int) -> None:
    # Between main's return and the end of the process the default handlers were back: the
    # program died with a KeyboardInterrupt traceback, or by the signal.
    late = f"signal.raise_signal({signum}); time.sleep(0.1); signal.raise_signal({signum})"
    proc = program(tmp_path, "    pass", after=late)
    assert (proc.returncode, proc.stderr, proc.stdout) == (0, "", "finished\n")
