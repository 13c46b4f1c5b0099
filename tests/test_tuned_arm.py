"""The tuned arm's protocol (benchmarks/tuned_arm.py), fixed before its trials: every method
is tuned with the same command but for its name and k, and the suite it writes from the
studies' best values is a valid suite of the reduced study's Hopper settings."""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))

import tuned_arm  # noqa: E402


def test_every_method_is_tuned_with_the_same_protocol():
    commands = {m: tuned_arm.tune_command(m) for m in tuned_arm.METHODS}
    for method, cmd in commands.items():
        flags = dict(zip(cmd[3::2], cmd[4::2]))
        assert flags["--space"] == "actor_lr,critic_lr,ent_coef"
        assert flags["--trials"] == "10" and flags["--seeds"] == "1"
        assert flags["--budget"] == "1000000" and flags["--objective"] == "final"
        assert flags["--sampler"] == "tpe" and flags["--seed"] == "0"
        assert ("--k" in cmd) == (method in ("db-uor", "df-uor"))

    def without_names(cmd):
        skip = {"--method", "--study", "--overlay", "--k"}
        pairs = [(a, b) for a, b in zip(cmd[3::2], cmd[4::2]) if a not in skip]
        return cmd[:3], pairs

    assert len({repr(without_names(c)) for c in commands.values()}) == 1


def test_the_tuned_suite_is_the_reduced_study_on_hopper_with_the_tuned_values(tmp_path):
    from robench.study.suite import load_suite

    tuned = {
        m: {"actor_lr": 1e-4 * (i + 1), "critic_lr": 2e-4, "ent_coef": 1e-5}
        for i, m in enumerate(tuned_arm.METHODS)
    }
    path = tmp_path / "tuned-hopper.yaml"
    path.write_text(tuned_arm.suite_text(tuned))
    suite = load_suite(path)
    assert len(suite.trials) == 4 * 6
    for t in suite.trials:
        assert t.spec.task == "hopper" and t.spec.budget.amount == 1_000_000
        assert t.spec.ppo["actor_lr"] == tuned[t.spec.method]["actor_lr"]
    assert [c.name for c in suite.references.claims] == [c["name"] for c in tuned_arm.CLAIMS]
