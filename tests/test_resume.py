"""The one resume mechanism (``infra.resume``): identities, differences, the directory's lock
and its data checkpoint, without simulating."""

from __future__ import annotations

import json

import pytest

from hexagait.infra.lock import LockedError
from hexagait.infra.parallel import make_executor
from hexagait.infra.resume import (
    ResumableRun,
    RunDirectory,
    differences,
    refuse_other_settings,
    run_identity,
    run_resumable,
)


def test_differences_name_every_setting_that_differs_by_its_dotted_name():
    saved = {"seed": 0, "evolution": {"sigma": 0.1, "alpha": 2}, "gone": 1}
    current = {"seed": 0, "evolution": {"sigma": 0.2, "alpha": 2}, "new": 1}
    assert differences(saved, current) == ["evolution.sigma", "gone", "new"]
    assert differences(saved, saved) == []
    with pytest.raises(ValueError, match=r"differing: evolution\.sigma, gone, new\)"):
        refuse_other_settings("somewhere", saved, current)
    refuse_other_settings("somewhere", saved, json.loads(json.dumps(saved)))


def test_an_identity_is_what_reads_back_from_json():
    ident = run_identity({"legs": (0, 3), "x": 1.5})
    assert ident == {"legs": [0, 3], "x": 1.5}
    assert json.loads(json.dumps(ident)) == ident


def _dir(out, identity, **kw):
    return RunDirectory(out, "checkpoint.json", "test/1", "evolution", identity, **kw)


def test_a_run_directory_locks_refuses_overwrites_and_resumes_only_its_identity(tmp_path):
    ident = {"seed": 0, "budget": 5}
    first = _dir(tmp_path, ident)
    assert first.open(resume=True) is None and first.started_fresh
    with pytest.raises(LockedError, match="in use"):  # with or without --resume
        _dir(tmp_path, ident).open(resume=True)
    first.save({"state": [1, 2]})
    first.close()
    with pytest.raises(ValueError, match="already holds an evolution run; pass `resume`"):
        _dir(tmp_path, ident).open(resume=False)
    again = _dir(tmp_path, ident)
    assert again.open(resume=True) == {"format": "test/1", "identity": ident, "state": [1, 2]}
    assert not again.started_fresh
    again.close()
    with pytest.raises(ValueError, match=r"differing: seed\)"):
        _dir(tmp_path, {**ident, "seed": 1}).open(resume=True)
    # a part of the identity may be left out of the comparison (a map's budget may grow)
    grown = _dir(tmp_path, {**ident, "budget": 9}, comparable=lambda d: d["seed"])
    assert grown.open(resume=True) is not None
    grown.close()
    (tmp_path / "checkpoint.json").write_text('{"format": "test/1", "identity": ')
    damaged = _dir(tmp_path, ident)
    with pytest.raises(ValueError, match="not a readable evolution checkpoint"):
        damaged.open(resume=True)
    assert not damaged.lock.held  # a refused open leaves the directory free


def test_a_legacy_checkpoint_is_refused_unread(tmp_path):
    (tmp_path / "checkpoint.pkl").write_bytes(b"\x80\x04 not to be unpickled")
    d = _dir(tmp_path, {}, legacy={"checkpoint.pkl": "old pickle checkpoint: start afresh"})
    with pytest.raises(ValueError, match=r"checkpoint\.pkl: old pickle checkpoint: start afresh"):
        d.open(resume=True)
    with pytest.raises(ValueError, match="old pickle"):
        d.open(resume=False)
    assert not d.lock.held


def _square_all(batch):
    return [x * x for x in batch]


class _Counting(ResumableRun):
    """A run of three steps that squares two numbers a step."""

    def __init__(self, out):
        self.directory = _dir(out, {"seed": 0})
        self.total, self.progress, self.saved = 0, [], []

    def _load(self, saved):
        if saved is not None:
            self.total, self.progress = saved["total"], saved["progress"]

    @property
    def done(self):
        return len(self.progress) == 3

    def _worker(self):
        return _square_all

    def _step(self, evaluate):
        k = len(self.progress)
        self.total += sum(evaluate([k, k + 1]))
        self.progress.append({"step": k + 1, "total": self.total})

    def _save(self):
        self.saved.append(len(self.progress))
        self.directory.save({"total": self.total, "progress": self.progress})

    def summary(self):
        return {"total": self.total, "steps": len(self.progress)}


def test_the_run_loop_steps_until_done_checkpointing_after_each_step(tmp_path):
    heard, batches = [], []
    with make_executor("inline") as ex:
        run = _Counting(tmp_path)
        summary = run_resumable(run, ex, on_batch=batches.append, on_step=heard.append)
    assert summary == {"total": 0 + 1 + 1 + 4 + 4 + 9, "steps": 3}
    assert run.saved == [0, 1, 2, 3]  # once on entry (a resume's files), then after each step
    assert [p["step"] for p in heard] == [1, 2, 3] and sum(batches) == 6
    again = _Counting(tmp_path)  # resumed from the last checkpoint: nothing left to do
    with make_executor("inline") as ex:
        assert run_resumable(again, ex, resume=True) == summary
    assert again.saved == [3]


def test_differences_name_a_key_with_a_line_break_on_one_line():
    """A damaged checkpoint's key may hold a control character; the refusal stays one line."""
    from hexagait.infra.resume import differences

    names = differences({"a\rb": 1, "c": {"d\n": 1}}, {"c": {"d\n": 2}})
    assert names == ["'a\\rb'", "c.'d\\n'"]
    assert all(name.isprintable() for name in names)
