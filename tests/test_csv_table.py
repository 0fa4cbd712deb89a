"""The CSV parsers under fuzz (recording.csv_table behind ``import csv``; ``--batch``): random
text gives an InputError on one line, or a valid result; never another exception. And the
chunked parse: same values as one table, lines named across chunks and blank lines."""

from __future__ import annotations

import contextlib
import io
import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from augerviz.cli import main
from augerviz.errors import InputError
from augerviz.recording.csv_table import csv_chunks, read_csv_table
from augerviz.recording.importers import ImportOptions, import_csv, read_ldv_csv

CELLS = st.one_of(
    st.sampled_from(["", "nan", "inf", "-inf", "1e400", "0", "1", "-1", "0.001", "x", " 2 "]),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.text(st.characters(exclude_characters="\x00"), max_size=6),
)
SEPARATORS = st.sampled_from([",", ";", "\t", ",,"])


@st.composite
def csv_texts(draw: st.DrawFn, header: list[str]) -> str:
    names = draw(st.lists(st.sampled_from([*header, "extra", ""]), min_size=0, max_size=5))
    names = draw(st.sampled_from([header, names]))
    sep = draw(SEPARATORS)
    rows = draw(st.lists(st.lists(CELLS, min_size=0, max_size=6), max_size=12))
    lines = [sep.join(names)] + [sep.join(r) for r in rows]
    for _ in range(draw(st.integers(0, 3))):
        at = draw(st.integers(0, len(lines)))
        lines.insert(at, draw(st.sampled_from(["", "# comment", "   ", '"', "\ufeff"])))
    prefix = draw(st.sampled_from(["", "\ufeff"]))
    return prefix + "\n".join(lines) + draw(st.sampled_from(["", "\n", "\r\n"]))


def assert_one_line(exc: InputError, path: Path) -> None:
    assert "\n" not in str(exc) and str(path) in str(exc)


FUZZ = settings(
    derandomize=True,  # CI sees the same examples every run; widen locally
    max_examples=200,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)


@FUZZ
@given(text=csv_texts(["time_s", "a", "b"]), uniform=st.booleans())
def test_fuzz_import_csv(
    tmp_path_factory: pytest.TempPathFactory, text: str, uniform: bool
) -> None:
    d = tmp_path_factory.mktemp("csv")
    path = d / "l.csv"
    if uniform:  # mostly valid stamps, so the fuzz also reaches the writer
        text = "time_s,a\n" + "\n".join(
            f"{i / 1000:.3f},{c}" for i, c in enumerate(text.splitlines()[:300])
        )
    path.write_bytes(text.encode("utf-8", "surrogatepass"))  # invalid UTF-8 too
    options = ImportOptions(
        sensor_position_m=0.2, depth_m=0.5, auger_length_m=1.5, rotation_speed_rpm=20.0
    )
    try:
        signals = read_ldv_csv(path)
    except InputError as exc:
        assert_one_line(exc, path)
    else:
        assert np.isfinite(signals.sample_rate_hz) and not np.isinf(signals.samples).any()
    try:
        info = import_csv(path, d / "o.h5", options)
    except InputError as exc:
        assert_one_line(exc, path if str(path) in str(exc) else d / "o.h5")
        assert not (d / "o.h5").exists()
    else:
        assert info.n_samples >= 2 and (d / "o.h5").exists()


@FUZZ
@given(text=csv_texts(["length", "depth", "kd", "fault", "strength"]))
def test_fuzz_batch_csv(tmp_path_factory: pytest.TempPathFactory, text: str) -> None:
    path = tmp_path_factory.mktemp("batch") / "b.csv"
    path.write_bytes(text.encode("utf-8", "surrogatepass"))  # invalid UTF-8 too
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(["frequencies", "--batch", str(path), "--json"])
    if rc == 0:
        assert err.getvalue() == ""
        for line in out.getvalue().splitlines():
            freqs = json.loads(line)["frequencies_hz"]
            assert all(isinstance(f, float) and math.isfinite(f) for f in freqs)
    else:
        assert rc == 2 and out.getvalue() == ""
        assert err.getvalue().count("\n") == 1 and "augerviz frequencies: error: " in err.getvalue()


def test_chunks_equal_the_table_and_name_lines_across_chunks(tmp_path: Path) -> None:
    path = tmp_path / "l.csv"
    body = "\n".join(f"{i},{i * 2}" + ("\n" if i % 7 == 0 else "") for i in range(50))
    path.write_text("# export\ntime_s,a\n" + body + "\n")
    chunks = list(csv_chunks(path, rows=8))
    assert [c.values.shape[0] for c in chunks] == [8] * 6 + [2]
    header, values, lines = read_csv_table(path)
    np.testing.assert_array_equal(np.concatenate([c.values for c in chunks]), values)
    assert header == ["time_s", "a"] and lines[:3] == [3, 5, 6] and lines[-1] == 59
    path.write_text("time_s,a\n" + "\n".join(f"{i},1" for i in range(20)) + "\n\n20,x\n")
    with pytest.raises(InputError, match=r"line 23, column 'a': 'x' is not a number"):
        list(csv_chunks(path, rows=8))
