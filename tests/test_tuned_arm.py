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


def _claims(rows):
    import pandas as pd

    cols = ["claim", "test_set", "method", "comparator", "role", "diff", "diff_lo", "diff_hi",
            "verdict_holm"]  # fmt: skip
    return pd.DataFrame(rows, columns=cols)


def test_the_verdicts_stand_side_by_side_by_role_and_the_answer_names_each_change():
    name = "DB-UOR is best on E_1 (Table 2), tuned"
    tuned = _claims([
        (name, "in-range", "db-uor", "dr-u", "strongest (validation)", 0.25, 0.05, 0.5,
         "supported"),
        (name, "in-range", "db-uor", "dr-g", "fixed", 0.1, -0.2, 0.4, "inconclusive"),
        (name, "out-of-range", "db-uor", "dr-u", "strongest (validation)", 0.0, -0.1, 0.1,
         "inconclusive"),
    ])  # fmt: skip
    # untuned: the strongest baseline picked on its own curves is DR-G; no out-of-range row
    untuned = _claims([
        (name, "in-range", "db-uor", "dr-g", "strongest (validation)", -0.3, -0.6, -0.1,
         "contradicted"),
        (name, "in-range", "db-uor", "dr-g", "fixed", -0.3, -0.6, -0.1, "contradicted"),
    ])  # fmt: skip
    header, body = tuned_arm.side_by_side(tuned, untuned)
    assert len(header) == len(body[0]) == 9
    assert body[0][:4] == ["DB-UOR is best on E_1 (Table 2)", "in-range", "DB-UOR",
                           "DR-U, strongest (validation)"]  # fmt: skip
    assert body[0][4:6] == ["+0.25 [+0.05, +0.50]", "supported"]
    assert body[0][6:] == ["DR-G", "-0.30 [-0.60, -0.10]", "contradicted"]
    assert body[2][6:] == ["–", "–", "no such comparison"]
    answer = tuned_arm.tuning_answer(tuned, untuned)
    # supported against contradicted: resolved; inconclusive against contradicted: resolved
    # on one side; both count as a change
    assert answer.startswith("Yes, in 2 of the 2 verdicts after Holm:")
    assert "(contradicted untuned, supported tuned)" in answer
    assert "(contradicted untuned, inconclusive tuned)" in answer
    same = tuned_arm.tuning_answer(untuned, untuned)
    assert same == (
        "No: every verdict after Holm that either side resolves (2 of the 2) is the same on "
        "the other."
    )
    # a move between the two unresolved verdicts is the point estimate's, said apart
    drift = untuned.assign(verdict_holm=["not supported", "inconclusive"])
    flat = untuned.assign(verdict_holm=["inconclusive", "inconclusive"])
    answer = tuned_arm.tuning_answer(flat, drift)
    assert answer.startswith(
        "No. Neither side resolves any of the 2 comparisons after Holm: no claim is supported "
        "or contradicted, tuned or untuned. In 1"
    )
    assert answer.endswith(
        "In 1 only the point estimate changes side, with the interval across zero on both: "
        "DB-UOR against the strongest (validation) comparator on in-range (not supported "
        "untuned, inconclusive tuned)."
    )
    assert "share no comparison" in tuned_arm.tuning_answer(tuned, _claims([]))
