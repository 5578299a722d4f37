"""Fuzz the record files of :mod:`inferctl.experiment.protocol` (``load_record``).

Property (issue 11): a damaged or odd record file (random truncation, byte flips, random
columns and cells) loads into a valid record or raises an inferctl error with a message,
never another exception.  The reference files are written by ``save_record`` from a short
synthetic record (sampling time 1 ms).
"""

import io
import zipfile

import numpy as np
from fuzzing import FUZZ, expect_clean
from hypothesis import given
from hypothesis import strategies as st

from inferctl.experiment.protocol import SIGNALS, SignalRecord, load_record, save_record

_N = 16
_REC = SignalRecord(1e-3, *(np.sin(np.arange(_N) * (k + 1) * 0.3) for k in range(len(SIGNALS))))


def _reference(tmp_path, suffix):
    return save_record(tmp_path / f"ref{suffix}", _REC).read_bytes()


def _check(path):
    res = expect_clean(load_record, path)
    if isinstance(res, SignalRecord):
        assert res.ts_s > 0 and np.isfinite(res.ts_s)
        assert all(np.all(np.isfinite(getattr(res, k))) for k in SIGNALS)
        assert len({getattr(res, k).shape for k in SIGNALS}) == 1


@st.composite
def damage(draw, data: bytes):
    b = bytearray(data)
    for _ in range(draw(st.integers(0, 6))):
        if b:
            i = draw(st.integers(0, len(b) - 1))
            b[i] = draw(st.integers(0, 255))
    cut = draw(st.integers(0, len(b)))
    return bytes(b[:cut]) if draw(st.booleans()) else bytes(b)


@FUZZ
@given(st.data(), st.sampled_from([".npz", ".csv"]))
def test_truncated_or_flipped_files_are_clean(tmp_path_factory, data, suffix):
    d = tmp_path_factory.mktemp("rec")
    ref = _reference(d, suffix)
    path = d / f"damaged{suffix}"
    path.write_bytes(data.draw(damage(ref)))
    _check(path)


_cell = st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr), st.integers(-5, 5).map(str),
                  st.sampled_from(["", "nan", "x", "1e999", "0x1", " ", "1,2", '"3"']))
_names = st.one_of(st.sampled_from(["t_s", *SIGNALS]), st.text(max_size=5))


@FUZZ
@given(st.lists(_names, min_size=0, max_size=9), st.integers(0, 6), st.data())
def test_random_csv_columns_are_clean(tmp_path_factory, header, n_rows, data):
    rows = [",".join(data.draw(st.lists(_cell, min_size=max(len(header) - 1, 0),
                                        max_size=len(header) + 1))) for _ in range(n_rows)]
    path = tmp_path_factory.mktemp("csv") / "r.csv"
    path.write_text("\n".join([",".join(header), *rows]) + "\n")
    _check(path)


_arrays = st.one_of(
    st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=6).map(np.array),
    st.integers(0, 3).map(lambda n: np.zeros((n, 2))),
    st.sampled_from([np.array("text"), np.array([1 + 2j]), np.array([], dtype=int), np.array(True),
                     np.arange(_N, dtype=float), np.array([1e-3]), np.array(-1e-3), np.array(0.0)]),
)


@FUZZ
@given(st.dictionaries(st.sampled_from(["ts_s", *SIGNALS, "extra"]), _arrays, max_size=8))
def test_random_npz_columns_are_clean(tmp_path_factory, arrays):
    path = tmp_path_factory.mktemp("npz") / "r.npz"
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    path.write_bytes(buf.getvalue())
    _check(path)


def test_pickled_npz_is_refused(tmp_path):
    # an object array needs pickle; load_record must refuse it (allow_pickle=False)
    path = tmp_path / "p.npz"
    with zipfile.ZipFile(path, "w") as zf, zf.open("ts_s.npy", "w") as fh:
        np.lib.format.write_array(fh, np.array([object()], dtype=object), allow_pickle=True)
    _check(path)
