"""The learning check's statistics, verdicts and last line on hand-made numbers checkable by eye
(``benchmarks/learning_report.py``), its plan and resume logic, and a smoke of both sides."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))

import learning  # noqa: E402
import learning_report as report  # noqa: E402


def run(task, side, seed, score, budget=1000, env_steps=1000, train_seconds=2.0, cpu=1.0):
    return {
        "task": task,
        "side": side,
        "seed": seed,
        "return": score,
        "budget_env_steps": budget,
        "env_steps": env_steps,
        "seconds": train_seconds + 1,
        "train_seconds": train_seconds,
        "train_cpu_seconds": cpu,
        "eval_curve": {"env_steps": [500, env_steps], "return": [score / 2, score]},
    }


def test_ratio_is_robench_over_sb3_and_inverted_for_costs():
    assert report.ratio(1500.0, 1000.0) == 1.5
    # Reacher: returns are costs below 0; a cost of 4 against SB3's 5 is 5/4 better
    assert report.ratio(-4.0, -5.0) == 1.25
    assert report.ratio(-5.0, -4.0) == 0.8
    assert report.ratio(10.0, -5.0) is None
    assert report.ratio(0.0, 3.0) is None


def test_side_stats_mean_sample_std_and_speed():
    runs = [
        run("hopper", "robench", 2, 1.0, env_steps=1000, train_seconds=2.0, cpu=1.0),
        run("hopper", "robench", 4, 2.0, env_steps=1000, train_seconds=4.0, cpu=2.0),
        run("hopper", "robench", 6, 3.0, env_steps=1000, train_seconds=4.0, cpu=4.0),
    ]
    side = report.side_stats(runs)
    assert (side.n, side.mean, side.std) == (3, 2.0, 1.0)  # sample std of 1, 2, 3
    assert side.steps_per_s == pytest.approx((500 + 250 + 250) / 3)
    assert side.steps_per_cpu_s == pytest.approx((1000 + 500 + 250) / 3)


def test_welch_verdicts():
    # 10, 11, 12 against 1, 2, 3: variances 1 and 1, t = 9 / sqrt(1/3 + 1/3)
    above = report.compare([10.0, 11.0, 12.0], [1.0, 2.0, 3.0])
    assert above.t == pytest.approx(9 / math.sqrt(2 / 3))
    assert above.ratio == 5.5
    assert above.p < 0.01
    assert above.verdict.startswith("above SB3 beyond noise (Welch p = ")
    lo, hi = above.interval
    assert 10 / 3 <= lo <= 5.5 <= hi <= 12  # resampled means stay within [10, 12] / [1, 3]

    below = report.compare([1.0, 2.0, 3.0], [10.0, 11.0, 12.0])
    assert below.verdict.startswith("below SB3 beyond noise")

    same = report.compare([1.0, 2.0, 3.0], [3.0, 1.0, 2.0])
    assert (same.t, same.p, same.ratio) == (0.0, 1.0, 1.0)
    assert same.verdict.startswith("within noise of SB3 (Welch p = 1, 3 + 3 seeds; ratio ")

    assert report.compare([1.0], [2.0]).verdict == "too few seeds for a test (1 + 1)"
    assert report.compare([], [2.0]).verdict == "no robench run yet"
    assert report.compare([], []).verdict == "not run yet"


def _store():
    plan = {
        "hopper": {"budget_env_steps": 1000, "seeds": [2, 4]},
        "walker2d": {"budget_env_steps": 1000, "seeds": [2]},
        "reacher": {"budget_env_steps": 1000, "seeds": [2]},
    }
    runs = [
        run("hopper", "robench", 2, 2000.0),
        run("hopper", "sb3", 2, 1900.0),
        run("hopper", "robench", 4, 2200.0),
        run("hopper", "sb3", 4, 2100.0),
        run("hopper", "sb3", 6, 9999.0, budget=5),  # another budget: not counted
        run("walker2d", "robench", 2, 1000.0),  # no SB3 run yet
        run("reacher", "robench", 2, -5.0),
        run("reacher", "sb3", 2, -4.0),
    ]
    return plan, runs


def test_summary_and_last_line():
    plan, runs = _store()
    robots = report.summarize(runs, plan)
    assert [r.plan.task for r in robots] == ["hopper", "walker2d", "reacher"]
    hopper, walker, reacher = robots
    assert (hopper.robench.mean, hopper.sb3.mean) == (2100.0, 2000.0)
    assert hopper.comparison.ratio == 1.05 and hopper.complete
    assert not walker.complete and walker.comparison.verdict == "no SB3 run yet"
    assert reacher.comparison.ratio == 0.8  # SB3's cost 4 against robench's 5
    assert report.last_line(robots) == (
        "learning robench/sb3: hopper 1.05 half-cheetah pending walker2d pending ant pending "
        "humanoid pending reacher 0.80"
    )
    text = report.render_text(["# header"], runs, robots)
    assert text.splitlines()[0] == "# header"
    assert text.splitlines()[-1] == report.last_line(robots)
    assert "  robench/sb3 0.80: too few seeds for a test (1 + 1)" in text


def test_pace_reads_the_mean_curves_at_shares_of_the_budget():
    """By hand: robench's seeds give the mean curve (150 steps: 100, 450: 300, 1000: 600),
    SB3's (250: 50, 1000: 400). At 20 % of 1000 the first point past 200 steps is robench's
    450 (300) and SB3's 250 (50); robench first reaches SB3's final 400 at 1000 steps (the
    300 at 450 does not), so at 100 %."""

    def curved(side, seed, steps, returns):
        r = run("hopper", side, seed, returns[-1])
        r["eval_curve"] = {"env_steps": steps, "return": returns}
        return r

    runs = [
        curved("robench", 2, [100, 400, 1000], [50.0, 200.0, 500.0]),
        curved("robench", 4, [200, 500, 1000], [150.0, 400.0, 700.0]),
        curved("sb3", 2, [250, 1000], [50.0, 400.0]),
        curved("sb3", 4, [250, 1000, 1200], [50.0, 400.0, 9.0]),  # cut to the shortest
    ]
    plan = report.Plan("hopper", 1000, (2, 4))
    p = report.pace(runs, plan)
    assert p.scores["robench"] == (300.0, 600.0, 600.0)  # 50 %: 450 < 500, so the 1000 point
    assert p.scores["sb3"] == (50.0, 400.0, 400.0)
    assert p.reach == 1.0 and p.measured
    runs[1]["eval_curve"]["return"] = [150.0, 700.0, 700.0]  # mean 425 at 450 steps
    assert report.pace(runs, plan).reach == 0.45
    none = report.pace([r for r in runs if r["side"] == "robench"], plan)
    assert none.reach is None and not none.measured and math.isnan(none.scores["sb3"][0])
    assert report.pace_line(none).endswith("reaches SB3's final mean at —")
    runs[0]["eval_curve"]["return"] = [0.0, 0.0, 0.0]
    runs[1]["eval_curve"]["return"] = [0.0, 0.0, 0.0]
    assert "at not within the budget" in report.pace_line(report.pace(runs, plan))


def test_docs_table_fills_the_marked_block(tmp_path):
    plan, runs = _store()
    notes = {"hopper": ("2382.86 ± 271.74", "a budget")}
    table = report.docs_table(report.summarize(runs, plan), notes, runs)
    lines = table.splitlines()
    assert len(lines) == (2 + 3) + 1 + (2 + 3) + 1 + (2 + 3)
    # pace: run()'s curves are (500: score/2, 1000: score); 1000 env steps in 2 s of training
    assert (
        lines[-3]
        == "| hopper | 1050 / 1050 / 2100 | 1000 / 1000 / 2000 | 100% of the budget | 33.3 | 33.3 |"
    )
    assert lines[2] == "| hopper | 1,000 | 2 | 2382.86 ± 271.74 | a budget |"
    assert lines[3] == "| walker2d | 1,000 | 1 | — | — |"
    assert lines[8].startswith(
        "| hopper | 2100.0 ± 141.4 (n = 2) | 2000.0 ± 141.4 (n = 2) | 1.05 |"
    )
    assert lines[8].endswith("| 500 | 500 |")  # 1000 env steps in 2 s of training
    assert "| 1.05 | within noise of SB3 (Welch p = " in lines[8]
    assert "| — (incomplete) | no SB3 run yet |" in lines[9]
    page = tmp_path / "page.md"
    page.write_text(f"intro\n{report.DOCS_START}\nold\n{report.DOCS_END}\noutro\n")
    report.write_docs_table(page, table, "From `x.json`.")
    text = page.read_text()
    assert "old" not in text and table in text and text.endswith("outro\n")
    assert text.startswith("intro\n") and "From `x.json`." in text
    blank = tmp_path / "blank.md"
    blank.write_text("no markers\n")
    with pytest.raises(ValueError, match="block to fill"):
        report.write_docs_table(blank, table, "x")


def test_plan_merge_and_alternating_resume():
    stored = {"hopper": {"budget_env_steps": 1000, "seeds": [2]}}
    plan = learning.merge_plan(stored, {"hopper": {"budget_env_steps": 1000, "seeds": [4, 2]}})
    assert plan["hopper"]["seeds"] == [2, 4]
    with pytest.raises(SystemExit, match="pass another --out"):
        learning.merge_plan(stored, {"hopper": {"budget_env_steps": 2000, "seeds": [2]}})
    done = [run("hopper", "robench", 2, 1.0)]
    jobs = learning.jobs_to_run(plan, done, ["hopper"], ["robench", "sb3"], lambda t: [2, 4])
    assert jobs == [
        ("sb3", "hopper", 2, 1000),
        ("robench", "hopper", 4, 1000),
        ("sb3", "hopper", 4, 1000),
    ]


@pytest.mark.parametrize(
    "flag, item, message",
    [
        ("--set", "advantag_norm=batch", "did you mean 'advantage_norm'"),
        ("--set", "advantage_norm=sideways", "must be one of"),
        ("--set", "advantage_norm", "write KEY=VALUE"),
        ("--env", "include_cfrc_ext=false", "Reacher-v5 does not take"),
        ("--env", "include_cfrc_ext_in_observation", "write KEY=VALUE"),
    ],
)
def test_a_bad_setting_or_env_keyword_stops_before_any_run(tmp_path, capsys, flag, item, message):
    out = tmp_path / "x.json"
    with pytest.raises(SystemExit):
        learning.main(["--robots", "reacher", "ant", flag, item, "--out", str(out)])
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_env_keywords_reach_the_robench_side_and_leave_the_task_alone():
    """Hopper-v5 observes 11 numbers; with its x position kept, 12. The copy's envs and its
    stepper (the batched kernel declines this layout: Gymnasium's own step) get the keyword,
    the registered task does not."""
    import robench

    task = robench.make_task("hopper")
    keep_x = learning.with_env(task, {"exclude_current_positions_from_observation": False})
    assert keep_x.make_unwrapped().observation_space.shape == (12,)
    stepper = keep_x.make_stepper(2)
    assert stepper.observation_space.shape == (12,)
    assert type(stepper).__name__ == "GymStepper"
    assert task.make_unwrapped().observation_space.shape == (11,)
    assert learning.with_env(task, {}) is task
    seen = []  # the evaluation's env observes the same 12

    def act(obs):
        seen.append(obs.shape)
        return [0.0, 0.0, 0.0]

    keyword = {"exclude_current_positions_from_observation": False}
    assert len(learning.evaluate_returns("hopper", act, 2, 1, keyword)) == 1
    assert set(seen) == {(12,)}


def test_eval_curve_thresholds():
    curve = learning.EvalCurve("hopper", 2, 1000, learning.Protocol(curve_points=4))
    assert curve.thresholds == [250, 500, 750]
    calls = []
    curve._timed = lambda act, episodes: calls.append(episodes) or [1.0, 3.0]
    # 520 passes 250 and 500 at once: one evaluation; 1010 is past the budget: final's
    for steps in (200, 520, 530, 990, 1010):
        curve.maybe(steps, act=None)
    assert curve.env_steps == [520, 990] and curve.returns == [2.0, 2.0]
    assert calls == [5, 5]


def test_figure_is_written(tmp_path):
    plan, runs = _store()
    path = tmp_path / "curves.png"
    report.plot_curves(runs, report.summarize(runs, plan), path)
    assert path.stat().st_size > 10_000


@pytest.mark.slow
def test_smoke_both_sides_on_reacher_then_resume(tmp_path, capsys):
    out = tmp_path / "check.json"
    argv = ["--robots", "reacher", "--budget", "300", "--seeds", "2", "--out", str(out)]
    argv += ["--episodes", "2", "--curve-points", "2", "--curve-episodes", "1"]
    learning.main(argv)
    data = learning.load(out)
    assert sorted(r["side"] for r in data["runs"]) == ["robench", "sb3"]
    for r in data["runs"]:
        assert r["env_steps"] >= 300 and r["train_seconds"] > 0
        # one update on each side: no evaluation before the final one
        assert r["eval_curve"]["episodes"] == [2] and len(r["episode_returns"]) == 2
    lines = out.with_suffix(".txt").read_text().splitlines()
    assert lines[-1].startswith("learning robench/sb3: hopper pending")
    assert out.with_suffix(".png").exists()
    capsys.readouterr()
    learning.main(argv)  # a rerun skips what is done
    assert "# 0 runs to go, 2 already in" in capsys.readouterr().out
