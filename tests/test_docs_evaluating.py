"""docs/evaluating.md's worked example runs as written: a policy that SB3 trains and saves
itself, scored by `robench evaluate`, with the output the page shows (its shape: the numbers
follow SB3's training)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

DOC = Path(__file__).resolve().parent.parent / "docs" / "evaluating.md"


def _blocks(kind: str) -> list[str]:
    return re.findall(rf"```{kind}\n(.*?)```", DOC.read_text(), re.S)


def _shape(text: str) -> list[str]:
    """Lines with every number a # and runs of spaces one space (the numbers' widths vary)."""
    lines = [re.sub(r"-?\d+(?:\.\d+)?", "#", line) for line in text.strip().splitlines()]
    return [re.sub(r"\s+", " ", line).strip() for line in lines]


@pytest.mark.timeout(900)
def test_the_sb3_example_runs_as_the_page_shows(tmp_path):
    pytest.importorskip("stable_baselines3")
    train = next(b for b in _blocks("python") if "model.save" in b)
    # one SB3 rollout (2,048 steps) instead of the page's 10,000: the output's shape, which is
    # what is compared, does not depend on how well the policy learned
    assert "model.learn(10_000)" in train
    train = train.replace("model.learn(10_000)", "model.learn(2_048)")
    command = next(line for b in _blocks("bash") for line in b.splitlines()
                   if line.startswith("robench evaluate pendulum.zip"))  # fmt: skip
    shown = next(b for b in _blocks("text") if "pendulum.zip" in b)
    done = subprocess.run([sys.executable, "-c", train], cwd=tmp_path, capture_output=True,
                          text=True, timeout=600)  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    assert "numpy was imported before robench" not in done.stderr  # the example imports first
    robench = str(Path(sys.executable).with_name("robench"))
    env = {**os.environ, "COLUMNS": "80"}
    out = subprocess.run([robench, *command.split()[1:]], cwd=tmp_path, capture_output=True,
                         text=True, timeout=600, env=env)  # fmt: skip
    assert out.returncode == 0, out.stderr[-2000:]
    assert (tmp_path / "pendulum-worst.png").stat().st_size > 10_000
    printed = _shape(out.stdout + out.stderr)
    page = _shape(shown)
    # the search's star depends on what it found; the rest of the output is the page's
    star = lambda lines: [x.replace("search*", "search") for x in lines  # noqa: E731
                          if not x.startswith("* ")]  # fmt: skip
    assert star(printed) == star(page)
    assert all(len(line) <= 80 for line in out.stdout.splitlines())
