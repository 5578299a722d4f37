"""The output folder as one unit, the lock, orphans, the cache cap, progress in logs, and the
results.json schema.

The write-failure tests replace the stage graph by one fast cached stage that exports a
controller (so every kind of write happens: cache pickle, controller files, results, report,
manifest, commit journal and swaps) and inject a failure at the k-th ``os.replace`` or
``os.fsync`` of a run, for every k.  The invariant (issue 11): the folder then holds the
previous complete output or the new complete output (checked by the manifest's SHA-256
digests and the run id carried by results.json and report.html), never a mix, and the next run
leaves no orphan.
"""

import io
import json
import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import control
import numpy as np
import pytest

import inferctl.pipeline.run as run_mod
from inferctl.cli.main import main
from inferctl.pipeline.config import load_config
from inferctl.pipeline.outputs import (
    OutputError,
    output_lock,
    recover_output,
    remove_orphans,
    verify_output,
)
from inferctl.pipeline.progress import Reporter
from inferctl.pipeline.results_format import SCHEMA_VERSION, finalize_results
from inferctl.pipeline.stage import Stage
from inferctl.pipeline.store import prune_cache


@dataclass(frozen=True)
class _Out:
    seed: int
    data: np.ndarray


def _compute(inp):
    inp.progress(1, 2)
    return _Out(inp.cfg.seed, np.full(1000, float(inp.cfg.seed)))


FAKE = Stage(
    name="fake", version="1", label="fake stage", thesis="-", what="test stage", needs=(),
    config=("seed",), compute=_compute,
    results=lambda cfg, out: {"fake": {"seed": out["fake"].seed}},
    exports=lambda res: {"K_fake": control.ss([[0.5]], [[1.0]], [[float(res.seed)]], [[0.0]], 1e-3)},
)


@pytest.fixture
def fake_graph(monkeypatch):
    monkeypatch.setattr(run_mod, "stages_until", lambda until=None: (FAKE,))


def _run(out, seed):
    return run_mod.run_pipeline(load_config(overrides={"seed": seed}), out, progress=False)


def _orphans(out: Path) -> list[str]:
    names = [p.name for p in out.iterdir() if p.name.startswith((".staging-", ".old-", ".commit"))]
    for folder in (out, out / "cache", out / "controllers"):
        if folder.is_dir():
            names += [p.name for p in folder.glob(".*.tmp")]
    return names


def _seed_of(out: Path) -> int:
    return json.loads((out / "results.json").read_text())["config"]["seed"]


class _Inject:
    """Make the k-th call of ``os.<name>`` (and, if ``persist``, every later one) fail."""

    def __init__(self, name, k, persist):
        self.name, self.k, self.persist, self.n = name, k, persist, 0
        self.orig = getattr(os, name)

    def __call__(self, *args, **kwargs):
        self.n += 1
        if self.n == self.k or (self.persist and self.n > self.k):
            raise OSError(28, f"injected failure at {self.name} #{self.n}")
        return self.orig(*args, **kwargs)


def _count_calls(monkeypatch, tmp_path, name):
    counter = _Inject(name, 10**9, False)
    monkeypatch.setattr(os, name, counter)
    _run(tmp_path / "count", 5)
    monkeypatch.setattr(os, name, counter.orig)
    return counter.n


@pytest.mark.parametrize("persist", [False, True], ids=["failure", "kill"])
@pytest.mark.parametrize("name", ["replace", "fsync"])
def test_a_failure_at_any_write_leaves_one_complete_output(fake_graph, monkeypatch, tmp_path, name,
                                                           persist):
    n_calls = _count_calls(monkeypatch, tmp_path, name)
    assert n_calls >= (10 if name == "replace" else 6), n_calls  # cache, 2 controller files, results,
    # report, manifest, journal (fsync), plus the swaps (replace)
    for k in range(1, n_calls + 1):
        out = tmp_path / f"o{k}"
        first = _run(out, 1)
        assert verify_output(out) == first.run_id
        inj = _Inject(name, k, persist)
        monkeypatch.setattr(os, name, inj)
        with pytest.raises(OSError, match="injected failure"):
            _run(out, 2)
        monkeypatch.setattr(os, name, inj.orig)
        if persist:  # a killed process: the next run's start-up recovers the folder first
            recover_output(out)
            remove_orphans(out)
        run_id = verify_output(out)  # complete, digests match, one run id everywhere
        # either the previous output (run 1, seed 1) or the new one (seed 2), never a mix
        assert (run_id == first.run_id and _seed_of(out) == 1) or (run_id != first.run_id
                                                                   and _seed_of(out) == 2)
        third = _run(out, 3)
        assert verify_output(out) == third.run_id and _seed_of(out) == 3
        assert _orphans(out) == [], (k, _orphans(out))


def test_a_mix_is_detected_on_read(fake_graph, tmp_path):
    out = tmp_path / "o"
    _run(out, 1)
    report = (out / "report.html").read_text()
    _run(out, 2)
    (out / "report.html").write_text(report)  # the old report beside new results
    with pytest.raises(OutputError, match=r"report\.html differs from the manifest"):
        verify_output(out)


def test_orphan_temporaries_are_removed_at_start(fake_graph, tmp_path):
    out = tmp_path / "o"
    _run(out, 1)
    for p in (out / ".results.json.abc.tmp", out / "cache" / ".fake-1.pkl.x.tmp",
              out / "controllers" / ".K.json.y.tmp"):
        p.write_bytes(b"\0" * 1000)
    (out / ".staging-dead").mkdir()
    (out / ".staging-dead" / "results.json").write_text("{}")
    _run(out, 1)
    assert _orphans(out) == []


def test_second_run_stops_naming_the_first_runs_pid(fake_graph, tmp_path):
    out = tmp_path / "o"
    out.mkdir()
    holder = subprocess.Popen(
        [sys.executable, "-c", ("import fcntl, os, sys, time\n"
                                f"f = open({str(out / '.lock')!r}, 'a+'); fcntl.flock(f, fcntl.LOCK_EX)\n"
                                "f.seek(0); f.truncate(); f.write(str(os.getpid())); f.flush()\n"
                                "print('locked', flush=True); time.sleep(60)")],
        stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        with pytest.raises(OutputError, match=rf"in use by another inferctl run \(pid {holder.pid}\)"):
            _run(out, 1)
        assert main(["run", "--out", str(out), "--quiet"]) == 4
    finally:
        holder.kill()
        holder.wait()
    _run(out, 1)  # the kernel released the dead holder's lock
    with output_lock(out):
        assert (out / ".lock").read_text() == str(os.getpid())


def test_cache_cap_and_prune(fake_graph, tmp_path, capsys):
    out = tmp_path / "o"
    for seed in range(4):
        _run(out, seed)
    entries = sorted((out / "cache").glob("fake-*.pkl"))
    assert len(entries) == 4
    size = entries[0].stat().st_size
    # cap of 2.5 entries: the two oldest go, never the last run's
    last = _run(out, 9)
    removed = prune_cache(out / "cache", max_bytes=2.5 * size, keep=frozenset(st for st in
                          [json.loads((out / "results.json").read_text())["stages"][0]["key"]]))
    assert len(removed) == 3
    assert len(list((out / "cache").glob("*.pkl"))) == 2
    assert last.run_id
    assert main(["cache", "prune", "--out", str(out)]) == 0
    left = list((out / "cache").glob("*.pkl"))
    assert len(left) == 1 and "removed 1 entries" in capsys.readouterr().out
    assert main(["cache", "info", "--out", str(out)]) == 0
    assert "1 entries" in capsys.readouterr().out


def test_run_applies_the_size_cap(fake_graph, tmp_path):
    out = tmp_path / "o"
    for seed in range(3):
        run_mod.run_pipeline(load_config(overrides={"seed": seed}), out, progress=False, cache_max_mb=0.0)
    assert len(list((out / "cache").glob("*.pkl"))) == 1  # only the last run's entry


def test_plain_progress_lines_in_logs(fake_graph, tmp_path):
    buf = io.StringIO()  # not a terminal
    rep = Reporter(stream=buf)
    with rep.session(), rep.stage("a stage") as upd:
        upd(5, 10)
    with rep.session(), rep.stage("a stage"):
        rep.mark_cached("a stage")
    with pytest.raises(KeyboardInterrupt), rep.session(), rep.stage("slow stage"):
        raise KeyboardInterrupt
    text = buf.getvalue()
    lines = text.splitlines()
    assert all(len(ln) > 22 and ln[4] == "-" and ln[10] == "T" and ln[19] == "Z" for ln in lines)
    assert "a stage: started" in lines[0] and "a stage: 50 %" in lines[1]
    assert "a stage: done in" in lines[2]
    assert "a stage: cached (loaded in" in text
    assert "slow stage: interrupted" in text and "slow stage: done" not in text
    assert rep.sources == {"a stage": "cached", "slow stage": "interrupted"}


def test_run_table_says_which_stages_came_from_the_cache(fake_graph, tmp_path):
    out = tmp_path / "o"
    _run(out, 1)
    _run(out, 1)
    r = json.loads((out / "results.json").read_text())
    assert r["run"]["stage_sources"]["fake stage"] == "cached"
    html = (out / "report.html").read_text()
    assert "from the cache (time to load)" in html


def test_finalize_results_renames_and_drops():
    f = np.arange(3.0)
    arr = np.arange(9.0).reshape(3, 3) * (1 + 1j)
    r = finalize_results({
        "figures": {"fig4_13": {"freqs_hz": f, "data": arr, "model": arr}},
        "fem_design": {"J": {"K": 1}, "J_model": {"K": 1}},
    })
    assert r["schema_version"] == SCHEMA_VERSION
    assert list(r["figures"]["fig4_13"]["data"]) == ["N_z", "N_y", "D"]
    assert r["figures"]["fig4_13"]["data"]["N_y"] == {"real": [1.0, 4.0, 7.0], "imag": [1.0, 4.0, 7.0]}
    assert "J" not in r["fem_design"] and r["fem_design"]["J_model"] == {"K": 1}
    assert r["units"]["frf.Gy"] == "m/A" and r["units"]["kexp.gain"] == "A/m"
    assert "settling_time_s" in r["notes"]


def test_bars_mark_cached_and_never_complete_an_interrupted_stage():
    buf = io.StringIO()
    rep = Reporter(stream=buf, plain=False)  # the rich bars of a terminal

    def session():
        with rep.session():
            with rep.stage("fast") as upd:
                upd(1, 1)
            with rep.stage("cached one"):
                rep.mark_cached("cached one")
            with rep.stage("slow") as upd:
                upd(3, 10)
                raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        session()
    lines = buf.getvalue().splitlines()
    assert "cached one (cached)" in lines[1] and "100%" in lines[1]
    assert "slow (interrupted)" in lines[2] and "30%" in lines[2] and "100%" not in lines[2]
