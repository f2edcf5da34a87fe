"""Fuzz test of the sieve-table and record readers through their command lines, in process
(``gradation.__main__.main``, ``dem.__main__.main``): any bytes in — random, or the shipped files
with bytes inserted, replaced or cut — give either a result (exit 0) or one line ``error: ...``
with exit 2; never a traceback, never a hang (each case is stopped by an alarm after
CASE_SECONDS)."""
from __future__ import annotations

import contextlib
import io
import shutil
import signal
import tempfile
from pathlib import Path

from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

REPO = Path(__file__).resolve().parents[1]
FINE = REPO / "data" / "aggregates" / "fine.csv"
RECORD = REPO / "data" / "records" / "batch_A_beam3"
#: the longest one case may take (a real analysis takes milliseconds)
CASE_SECONDS = 10
SETTINGS = dict(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True)


class _Hang(Exception):
    pass


def _alarm(signum, frame):
    raise _Hang(f"a case ran longer than {CASE_SECONDS} s")


def _run(main, argv) -> tuple[int, str]:
    """Exit status and stderr of ``main(argv)``, bounded to CASE_SECONDS."""
    err, out = io.StringIO(), io.StringIO()
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(CASE_SECONDS)
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
            rc = main(argv)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    return rc, err.getvalue()


def _check(rc: int, err: str, named: Path) -> None:
    assert rc in (0, 2), (rc, err)
    if rc == 2:
        lines = [ln for ln in err.splitlines() if ln.strip()]
        assert len(lines) == 1 and lines[0].startswith("error: "), err
        assert str(named.parent) in lines[0], lines[0]


def _mutated(original: bytes):
    """The original with bytes inserted, replaced or cut at a few places."""
    edit = st.tuples(st.integers(0, len(original)), st.integers(0, 8), st.binary(max_size=12))

    def apply(edits):
        b = bytearray(original)
        for pos, cut, ins in edits:
            pos = min(pos, len(b))
            b[pos:pos + cut] = ins
        return bytes(b)

    return st.lists(edit, min_size=1, max_size=4).map(apply)


def _any_bytes(original: bytes):
    return st.one_of(st.binary(max_size=400), _mutated(original),
                     st.text(max_size=300).map(lambda t: t.encode("utf-8", "surrogatepass")))


@settings(**SETTINGS)
@given(data=_any_bytes(FINE.read_bytes()))
def test_sieve_table_any_bytes(data):
    from gradation.__main__ import main

    with tempfile.TemporaryDirectory() as d:
        csv = Path(d) / "t.csv"
        csv.write_bytes(data)
        out = Path(d) / "t.h5"
        rc, err = _run(main, ["analyze", str(csv), "--out", str(out)])
        _check(rc, err, csv)
        assert out.exists() == (rc == 0)


@settings(**SETTINGS)
@given(data=_any_bytes(FINE.with_suffix(".yaml").read_bytes()))
def test_sieve_metadata_yaml_any_bytes(data):
    from gradation.__main__ import main

    with tempfile.TemporaryDirectory() as d:
        csv = Path(d) / "t.csv"
        shutil.copy(FINE, csv)
        csv.with_suffix(".yaml").write_bytes(data)
        rc, err = _run(main, ["analyze", str(csv)])
        _check(rc, err, csv)


@settings(**SETTINGS)
@given(data=_any_bytes((RECORD / "record.yaml").read_bytes()))
def test_record_yaml_any_bytes(data):
    """record.yaml fuzzed with no curve.csv beside it: the YAML is read and checked in full, and
    the record is then refused (no diagnosis runs)."""
    from dem.__main__ import main

    with tempfile.TemporaryDirectory() as d:
        rec = Path(d) / "rec"
        rec.mkdir()
        (rec / "record.yaml").write_bytes(data)
        rc, err = _run(main, ["diagnose", str(rec)])
        assert rc == 2, err
        _check(rc, err, rec / "record.yaml")


@settings(**SETTINGS)
@given(data=st.one_of(st.binary(max_size=400), st.text(max_size=300).map(lambda t: t.encode("utf-8", "surrogatepass")),
                      _mutated(b"time_s,load_N,crosshead_mm\n0,0,0\n1,5,0.001\n")))
@example(data=b"\r\x00")  # found by this test on 2026-12-21: csv's own error escaped as a traceback
def test_record_curve_any_bytes(data):
    """curve.csv fuzzed beside the shipped record.yaml (a curve that short is never a valid record)."""
    from dem.__main__ import main

    with tempfile.TemporaryDirectory() as d:
        rec = Path(d) / "rec"
        rec.mkdir()
        shutil.copy(RECORD / "record.yaml", rec / "record.yaml")
        (rec / "curve.csv").write_bytes(data)
        rc, err = _run(main, ["diagnose", str(rec)])
        assert rc == 2, err
        _check(rc, err, rec / "curve.csv")
