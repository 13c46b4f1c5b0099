"""The report's statistics across tasks (issue 15): references, the random policy and its cache,
normalised scores checkable by eye, the aggregate table, figures, exports and the CLI."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from robench.cli import app
from robench.evaluate import _episode_seeds, test_set_params
from robench.report import (
    REFERENCES_FILE,
    References,
    ReportError,
    aggregate_scores,
    build_report,
    parse_reference_options,
    parse_report_block,
    random_policy_returns,
)
from robench.report.files import write_report_files
from robench.report.render import render_latex, render_markdown, render_rich
from robench.stats import aggregate

SETS = ["in-range", "out-of-range"]
TEST_SIZE = 4
# (method, k, task, seed) -> the trial's test return (all TEST_SIZE the same, so that every
# metric of a trial equals it); out-of-range returns are one lower.
TRIALS = {
    ("dr-g", None, "hopper", 2): 10.0,
    ("dr-g", None, "hopper", 4): 30.0,
    ("epopt", None, "hopper", 2): 40.0,
    ("epopt", None, "hopper", 4): 20.0,
    ("db-uor", 1.0, "hopper", 2): 50.0,
    ("db-uor", 1.0, "hopper", 4): 10.0,
    ("mrpo", None, "hopper", 2): 25.0,  # no reacher trial: left out of the aggregate
    ("dr-g", None, "reacher", 2): -4.0,
    ("dr-g", None, "reacher", 4): -6.0,
    ("epopt", None, "reacher", 2): -2.0,
    ("epopt", None, "reacher", 4): -8.0,
    ("db-uor", 1.0, "reacher", 2): -3.0,
    ("db-uor", 1.0, "reacher", 4): None,  # planned, never run
}
# low references by hand; the high one is DR-G's mean: hopper 20, reacher -5
LOW = {"hopper": 0.0, "reacher": -10.0}
NUMBERS = References(tasks={task: {"low": v} for task, v in LOW.items()})


def make_store(
    root: Path, source: Path | None = None, test_size: int = TEST_SIZE, rename: dict | None = None
) -> Path:
    """A store of :data:`TRIALS` evaluated on both test sets; the manifest names ``source``;
    ``rename`` gives some tasks another name."""
    sdir = root / "agg"
    sdir.mkdir(parents=True)
    manifest = {"suite": "agg", "trials": {}, "source": None if source is None else str(source)}
    for i, ((method, k, task, seed), value) in enumerate(TRIALS.items()):
        tid = f"{i:012d}"
        task = (rename or {}).get(task, task)
        spec = {
            "method": method,
            "task": task,
            "seed": seed,
            "method_config": {} if k is None else {"k": k},
            "evaluation": {"test_size": test_size, "episodes": 1, "seed": 0, "test_sets": SETS},
        }
        manifest["trials"][tid] = spec
        if value is None:
            continue
        tdir = sdir / tid
        tdir.mkdir()
        info = {"trial_id": tid, "k": k, "spec": {**spec, "task": f"{task}-v0"}}
        (tdir / "trial.json").write_text(json.dumps(info))
        rows = [
            {"test_set": name, "param_index": j, "return": value - (name != "in-range")}
            for name in SETS
            for j in range(test_size)
        ]
        pd.DataFrame(rows).to_csv(tdir / "eval.csv", index=False)
        pd.DataFrame({"iteration": [0], "env_steps": [10], "episodes": [1]}).to_csv(
            tdir / "curve.csv", index=False
        )
        (tdir / "DONE").write_text("")
    (sdir / "suite.json").write_text(json.dumps(manifest))
    return root


@pytest.fixture
def store(tmp_path):
    return make_store(tmp_path / "results")


def by_hand() -> dict[str, dict[str, np.ndarray]]:
    """In-range normalised scores: hopper (x - 0) / 20, reacher (x + 10) / 5."""
    return {
        "dr-g": {"hopper": np.array([0.5, 1.5]), "reacher": np.array([1.2, 0.8])},
        "epopt": {"hopper": np.array([2.0, 1.0]), "reacher": np.array([1.6, 0.4])},
        "db-uor": {"hopper": np.array([2.5, 0.5]), "reacher": np.array([1.4])},
    }


def test_normalized_scores_by_hand(store):
    r = build_report(store, references=NUMBERS)
    n = r.normalized
    for metric in ("E0", "E1", "E21", "worst10"):  # a trial's returns are all equal
        for method, tasks in by_hand().items():
            for task, expected in tasks.items():
                got = n[
                    (n.test_set == "in-range")
                    & (n.metric == metric)
                    & (n.method == method)
                    & (n.task == task)
                ].sort_values("seed")["score"]
                np.testing.assert_allclose(got, expected, err_msg=f"{metric} {method} {task}")
    refs = r.references[(r.references.test_set == "in-range") & (r.references.metric == "E1")]
    assert refs.set_index("task")[["low", "high"]].to_dict("index") == {
        "hopper": {"low": 0.0, "high": 20.0},
        "reacher": {"low": -10.0, "high": -5.0},
    }
    # out-of-range: every return one lower, DR-G's mean too: hopper (x - 1) / 19
    out = n[(n.test_set == "out-of-range") & (n.metric == "E0") & (n.task == "hopper")]
    assert out[out.method == "epopt"].sort_values("seed")["score"].tolist() == pytest.approx(
        [39 / 19, 19 / 19]
    )


def test_aggregate_table_is_aggregate_table_of_the_same_scores(store):
    r = build_report(store, references=NUMBERS, seed=3, n_resamples=500)
    for test_set in SETS:
        for metric in r.metrics:
            got = r.aggregate[(r.aggregate.test_set == test_set) & (r.aggregate.metric == metric)]
            scores = aggregate_scores(r, test_set, metric)
            want = aggregate.aggregate_table(scores, "dr-g", reps=500, seed=3)
            pd.testing.assert_frame_equal(
                got.drop(columns=["test_set", "metric"]).reset_index(drop=True), want
            )
    # and the scores behind it are those computed by hand
    hand = by_hand()
    in_e1 = aggregate_scores(r, "in-range", "E1")
    assert list(in_e1) == ["dr-g", "epopt", "db-uor"]  # MRPO lacks reacher
    for method, tasks in hand.items():
        for task, expected in tasks.items():
            np.testing.assert_allclose(np.sort(in_e1[method][task]), np.sort(expected))
    want = aggregate.aggregate_table(hand, "dr-g", reps=500, seed=3)
    got = r.aggregate[(r.aggregate.test_set == "in-range") & (r.aggregate.metric == "E1")]
    np.testing.assert_allclose(got["iqm"], want["iqm"])
    np.testing.assert_allclose(got["p_lo"], want["p_lo"], equal_nan=True)
    # DB-UOR's mean by hand: (1.5 + 1.4) / 2; P(DB-UOR > DR-G): on hopper 2.5 of 4 pairs
    # (2.5 beats both, 0.5 ties 0.5), on reacher 1.4 beats 1.2 and 0.8: (0.625 + 1) / 2
    db = got.set_index("method").loc["db-uor"]
    assert db["mean"] == pytest.approx(1.45) and db["p_improve"] == pytest.approx(0.8125)
    assert (db["n_tasks"], db["n_runs"]) == (2, 3)


def test_a_method_missing_a_task_is_left_out_with_a_note(store):
    r = build_report(store, references=NUMBERS)
    assert "mrpo" not in set(r.aggregate["method"])
    (note,) = [n for n in r.aggregate_notes if "MRPO" in n]
    assert "no finished trial on Reacher" in note
    assert "E0, E1, E21, worst10 (in-range); E0, E1, E21, worst10 (out-of-range)" in note
    md = render_markdown(r)
    assert "> MRPO is left out of the aggregate" in md


def test_the_random_policy_reference_is_measured_once_and_cached(store):
    r = build_report(store)  # the defaults: 0 = random policy, 1 = DR-G mean
    assert r.aggregate_info["normalisation"] == (
        "0 = random policy, 1 = DR-G mean, per task and test set"
    )
    random = r.aggregate_info["random"]
    assert sorted(random["measured"]) == [f"{t}/{s}" for t in ("hopper", "reacher") for s in SETS]
    cache_path = store / "agg" / REFERENCES_FILE
    cache = json.loads(cache_path.read_text())["entries"]
    entry = cache["hopper/in-range"]
    assert entry["spec"]["test_size"] == TEST_SIZE and entry["spec"]["task"] == "hopper-v0"
    assert {"robench", "source_hash", "date", "seconds"} <= set(entry["provenance"])
    # the reference is the random policy's score on the same metric, from its cached returns
    returns = np.array(cache["reacher/out-of-range"]["returns"])
    refs = r.references.set_index(["test_set", "metric", "task"])
    assert refs.loc[("out-of-range", "E0", "reacher"), "low"] == pytest.approx(returns.mean())
    assert refs.loc[("out-of-range", "E0", "reacher"), "high"] == pytest.approx(-6.0)
    # a second report reads the cache and says so
    again = build_report(store)
    assert again.aggregate_info["random"]["measured"] == []
    assert len(again.aggregate_info["random"]["cached"]) == 4
    pd.testing.assert_frame_equal(again.references, r.references)
    pd.testing.assert_frame_equal(again.aggregate, r.aggregate)


def test_a_changed_test_set_recomputes_the_random_policy(tmp_path):
    store = make_store(tmp_path / "a")
    build_report(store)
    cache_path = store / "agg" / REFERENCES_FILE
    before = json.loads(cache_path.read_text())["entries"]
    # the same store, evaluated on a larger test set: each entry's spec differs
    other = make_store(tmp_path / "b", test_size=TEST_SIZE + 2)
    (other / "agg" / REFERENCES_FILE).write_text(cache_path.read_text())
    r = build_report(other)
    assert len(r.aggregate_info["random"]["measured"]) == 4
    after = json.loads((other / "agg" / REFERENCES_FILE).read_text())["entries"]
    assert len(after["hopper/in-range"]["returns"]) == TEST_SIZE + 2
    # the first TEST_SIZE environments are the same draws: the same episodes, the same returns
    np.testing.assert_allclose(
        after["hopper/in-range"]["returns"][:TEST_SIZE], before["hopper/in-range"]["returns"]
    )
    # a damaged cache is measured again, not trusted
    cache_path.write_text("{not json")
    assert len(build_report(store).aggregate_info["random"]["measured"]) == 4


def test_random_policy_returns_are_a_plain_gymnasium_loop():
    """The batched loop equals each episode played alone through Gymnasium, with the trials'
    reset seeds and each episode's own action stream (so not on num_envs)."""
    from robench.api import make_task

    task = make_task("reacher")
    params = test_set_params(task, "in-range", 3, seed=5)
    got = random_policy_returns(task, params, episodes=2, seed=5, num_envs=4)
    np.testing.assert_array_equal(got, random_policy_returns(task, params, 2, 5, num_envs=1))
    seeds = _episode_seeds(5, 3, 2)
    env = task.make_unwrapped()
    space = env.action_space
    for e in range(6):
        env.reset(seed=int(seeds[e]), options={"params": params[e // 2]})
        rng = np.random.default_rng([5, e, 0x52414E44])
        total = 0.0
        for _ in range(task.max_episode_steps):
            _, r, term, _, _ = env.step(rng.uniform(space.low, space.high))
            total += r
            if term:
                break
        assert got[e] == pytest.approx(total, rel=1e-9), e
    env.close()


SUITE_TEXT = """name: agg
tasks: [hopper, reacher]
methods: {dr-g: {}}
seeds: [2]
budget: {env_steps: 1000}
report:
  references:
    low: 0.0
    tasks:
      reacher: {low: -10.0}
"""


def test_references_from_the_suite_and_the_cli_wins(tmp_path):
    suite = tmp_path / "agg.yaml"
    suite.write_text(SUITE_TEXT)
    store = make_store(tmp_path / "results", source=suite)
    r = build_report(store)
    refs = r.references[(r.references.test_set == "in-range") & (r.references.metric == "E0")]
    assert refs.set_index("task")["low"].to_dict() == {"hopper": 0.0, "reacher": -10.0}
    assert "random" not in r.aggregate_info  # no random reference, nothing measured
    assert not (store / "agg" / REFERENCES_FILE).exists()
    assert r.aggregate_info["normalisation"] == (
        "0 = 0 (Reacher: -10), 1 = DR-G mean, per task and test set"
    )
    # the CLI's references win over the suite's, task by task
    cli = parse_reference_options(["hopper:low=5", "reacher:high=-1"])
    r = build_report(store, references=cli)
    refs = r.references[(r.references.test_set == "in-range") & (r.references.metric == "E0")]
    assert refs.set_index("task")[["low", "high"]].to_dict("index") == {
        "hopper": {"low": 5.0, "high": 20.0},
        "reacher": {"low": -10.0, "high": -1.0},
    }
    result = CliRunner().invoke(
        app, ["report", "--results", str(store), "--ref", "low=-100"], env={"COLUMNS": "80"}
    )
    assert result.exit_code == 0, result.output
    assert "0 = -100 (Reacher: -10), 1 = DR-G mean" in " ".join(result.output.split())


def test_the_suite_file_may_be_gone(tmp_path):
    store = make_store(tmp_path / "results", source=tmp_path / "moved.yaml")
    r = build_report(store, references=NUMBERS)
    assert any("is not found" in n for n in r.aggregate_notes)
    assert not r.aggregate.empty


def test_a_task_whose_references_do_not_increase_is_left_out(store):
    refs = References(tasks={"hopper": {"low": 25.0}, "reacher": {"low": -10.0}})  # DR-G: 20
    r = build_report(store, references=refs)
    assert set(r.aggregate["n_tasks"]) == {1}
    note = next(n for n in r.aggregate_notes if n.startswith("Hopper"))
    assert "is not above its low one (25" in note
    used = r.references.set_index(["test_set", "metric", "task"])["used"]
    assert not used[("in-range", "E1", "hopper")] and used[("in-range", "E1", "reacher")]


def test_figures_and_exports(store, tmp_path):
    import matplotlib.image

    r = build_report(store, references=NUMBERS)
    names = {p.name for p in write_report_files(r, tmp_path / "out")}
    for metric in ("E0", "E1", "E21", "worst10"):
        for suffix in ("", "-out-of-range"):  # in-range has no suffix, as art-<task>.png
            for kind in ("profile", "aggregate", "improvement"):
                assert f"{kind}-{metric}{suffix}.png" in names
    assert matplotlib.image.imread(tmp_path / "out" / "profile-E1.png").shape[:2] == (420, 640)
    agg = pd.read_csv(tmp_path / "out" / "aggregate.csv")
    assert list(agg.columns[:4]) == ["test_set", "metric", "method", "iqm"]
    assert set(agg["reference"]) == {"dr-g"} and set(agg["reps"]) == {2000}
    np.testing.assert_allclose(agg["iqm"], r.aggregate["iqm"])
    refs = pd.read_csv(tmp_path / "out" / "references.csv")
    assert len(refs) == 2 * 4 * 2  # test sets x metrics x tasks
    assert set(refs["low_source"]) == {"fixed"} and set(refs["high_source"]) == {"DR-G mean"}
    assert len(pd.read_csv(tmp_path / "out" / "normalised.csv")) == len(r.normalized)
    md = (tmp_path / "out" / "report.md").read_text()
    assert "## Statistics across tasks" in md and "![profile-E1](profile-E1.png)" in md
    assert "0 = -10 (Hopper: 0), 1 = DR-G mean, per task and test set" in md
    assert "2000 reps, seed 0" in md
    latex = render_latex(r)
    assert "% Across tasks: E_1 (UOR at k = 1), 2 tasks (in-range)" in latex
    assert "DB-UOR & " in latex


def test_rich_output_fits_80_columns_in_a_pipe(store):
    import io

    from rich.console import Console

    buffer = io.StringIO()
    render_rich(build_report(store, references=NUMBERS), Console(file=buffer, width=80))
    text = buffer.getvalue()
    assert "Across tasks: E_1 (UOR at k = 1), 2 tasks" in text
    lines = text[text.index("Across tasks (in-range)") :].splitlines()
    assert max(len(line) for line in lines) <= 80
    row = next(line for line in lines if line.startswith("EPOpt"))
    assert "1.30 [0.70, 1.80]" in row  # an interval never breaks over two lines
    row = next(line for line in lines if line.startswith("DB-UOR"))  # one run on Reacher
    assert "1.45 (no CI)" in row and "a single run adds no spread" in " ".join(text.split())


def test_one_task_is_still_aggregated(store):
    r = build_report(store, references=NUMBERS, test_set="in-range")
    assert set(r.aggregate["test_set"]) == {"in-range"}
    only_hopper = References(low=0.0, tasks={"reacher": {"low": 100.0, "high": 200.0}})
    # reacher's DR-G scores -5: with references of 100 and 200 it is still on the scale
    r = build_report(store, references=only_hopper)
    assert set(r.aggregate["n_tasks"]) == {2}


def test_without_aggregate_nothing_is_measured(store):
    r = build_report(store, aggregate=False)
    assert r.aggregate.empty and not (store / "agg" / REFERENCES_FILE).exists()
    assert "Statistics across tasks" not in render_markdown(r)


@pytest.mark.parametrize(
    "block,message",
    [
        ({"refs": {}}, "report: unknown key 'refs'; did you mean 'references'?"),
        ({"references": {"hihg": 1.0}}, "report.references: unknown key 'hihg'; did you mean"),
        ({"references": {"low": True}}, "report.references.low: must be 'random', a method"),
        ({"references": {"low": float("nan")}}, "report.references.low: must be a finite"),
        ({"references": {"low": "dr-g", "high": "dr-g"}}, "low and high references are the same"),
        ({"references": {"low": 5, "high": 1}}, "the high reference (1) must be above"),
        ({"references": {"tasks": ["hopper"]}}, "report.references.tasks: must map task names"),
        (
            {"references": {"tasks": {"hopper": {"lo": 1}}}},
            "report.references.tasks.hopper: unknown key 'lo'; did you mean 'low'?",
        ),
        ({"references": {"low": "a b"}}, "report.references.low: must be 'random'"),
        ("random", "report: must be a mapping"),
    ],
)
def test_a_malformed_report_block_is_one_line_naming_the_key(block, message):
    with pytest.raises(ReportError, match=None) as info:
        parse_report_block(block)
    assert message in str(info.value) and info.value.code == 2
    assert "\n" not in str(info.value)


def test_a_report_block_parses():
    refs = parse_report_block(
        {"references": {"low": "random", "high": "epopt", "tasks": {"reacher": {"low": -45}}}}
    )
    assert refs == References("random", "epopt", {"reacher": {"low": -45.0}})
    assert refs.for_task("reacher") == {"low": -45.0, "high": "epopt"}
    assert parse_report_block(None) == References() == parse_report_block({"references": None})


def test_a_malformed_report_block_in_the_suite_file_names_the_file(tmp_path):
    suite = tmp_path / "agg.yaml"
    suite.write_text(SUITE_TEXT.replace("    low: 0.0", "    lowe: 0.0"))
    store = make_store(tmp_path / "results", source=suite)
    result = CliRunner().invoke(app, ["report", "--results", str(store)])
    assert result.exit_code == 2
    assert "agg.yaml: report.references: unknown key 'lowe'" in " ".join(result.output.split())


@pytest.mark.parametrize(
    "args,message",
    [
        (["--ref", "high=dr-gg"], "neither 'random' nor a method of this report; did you mean"),
        (["--ref", "high=random"], "the low and high references are the same ('random')"),
        (
            ["--ref", "hopper:low=dr-g"],
            "--ref hopper: the low and high references are the same ('dr-g')",
        ),
        (["--ref", "low=5,high=1"], "the high reference (1) must be above the low one (5)"),
        (["--ref", "hoper:low=1"], "task 'hoper' is not in this report; did you mean 'hopper'"),
        (["--ref", "lo=1"], "expected [TASK:]low=VALUE"),
        (["--ref", "low"], "expected [TASK:]low=VALUE"),
        (["--ref", "low=inf"], "must be a finite number"),
    ],
)
def test_bad_references_exit_2_with_a_clear_line(store, args, message):
    result = CliRunner().invoke(app, ["report", "--results", str(store), *args])
    assert result.exit_code == 2, result.output
    assert message in " ".join(result.output.split()), result.output
    assert "Traceback" not in result.output
    assert not (store / "agg" / REFERENCES_FILE).exists()  # refused before measuring anything


def test_a_task_without_a_finished_dr_g_trial_is_not_normalised_and_says_so(tmp_path):
    """A running study whose DR-G trials of one task have not finished: the per-task tables
    stand, the statistics across tasks are left out with a note, nothing raises."""
    import shutil

    store = make_store(tmp_path / "results")
    manifest = json.loads((store / "agg" / "suite.json").read_text())
    task = next(s["task"] for s in manifest["trials"].values() if s["method"] == "dr-g")
    for tid, spec in manifest["trials"].items():
        if spec["method"] == "dr-g" and spec["task"] == task:
            shutil.rmtree(store / "agg" / tid, ignore_errors=True)
    r = build_report(store, references=References(low=0.0))
    assert r.aggregate.empty
    assert any("no finished DR-G trial yet" in n for n in r.aggregate_notes)
    assert task in set(r.table.task)


def test_without_dr_g_there_is_no_aggregate_and_a_note(tmp_path):
    store = make_store(tmp_path / "results")
    manifest = json.loads((store / "agg" / "suite.json").read_text())
    for tid, spec in list(manifest["trials"].items()):
        if spec["method"] == "dr-g":
            del manifest["trials"][tid]
            for f in (store / "agg" / tid).iterdir():
                f.unlink()
            (store / "agg" / tid).rmdir()
    (store / "agg" / "suite.json").write_text(json.dumps(manifest))
    r = build_report(store, references=References(low=0.0, high=100.0))
    assert r.aggregate.empty
    assert any("no DR-G trials" in n for n in r.aggregate_notes)


def test_a_task_the_random_policy_cannot_run_is_left_out_with_a_note(tmp_path):
    # a plugin's task whose plugin is not loaded: the per-task tables need no task, the
    # random policy does
    store = make_store(tmp_path / "results", rename={"reacher": "moon-reacher"})
    r = build_report(store)
    assert any("cannot run on moon-reacher" in n for n in r.aggregate_notes)
    note = next(n for n in r.aggregate_notes if n.startswith("moon-reacher"))
    assert "no random policy score" in note
    assert set(r.aggregate["n_tasks"]) == {1}


def test_a_task_with_one_run_prints_no_interval():
    """One run of a task has no spread to resample: the interval would have zero width, and
    the table says so instead of printing it."""
    from types import SimpleNamespace

    import pandas as pd

    from robench.report.render import NO_CI, _aggregate_rows
    from robench.stats.aggregate import aggregate_table

    table = aggregate_table(
        {"dr-g": {"a": [1.0], "b": [1.0, 1.2]}, "x": {"a": [2.0, 2.5], "b": [0.5, 0.7]}},
        "dr-g",
        reps=200,
    )
    assert list(table["min_runs"]) == [1, 2]
    report = SimpleNamespace(
        aggregate=pd.concat([table.assign(metric="E1")]), aggregate_info={"reference": "dr-g"}
    )
    _, body = _aggregate_rows(report, "E1")
    dr_g, x = body
    assert NO_CI in dr_g[1] and "[" not in dr_g[1]  # DR-G's own IQM: one run on task a
    assert "[" in x[1] and NO_CI not in x[1]  # x has two runs on every task
    assert NO_CI in x[3]  # P(x > DR-G) resamples DR-G's single run too


CLAIMS_SUITE = (
    SUITE_TEXT
    + """  claims:
    - {name: best on E_1, metric: E1, methods: [db-uor], against: [dr-g, epopt]}
"""
)


def test_the_suites_claims_are_tested_by_the_report(tmp_path):
    """report.claims, by hand: DB-UOR's Reacher has one run, so only Hopper counts. There,
    normalised by (0, DR-G's mean 20): DB-UOR 2.5, 0.5; EPOpt 2.0, 1.0; DR-G 0.5, 1.5. EPOpt
    is the strongest (mean 1.5 of two runs, which the IQM trims none of), the IQM difference
    is 1.5 - 1.5 = 0 and P(DB-UOR > EPOpt) = 2/4."""
    suite = tmp_path / "agg.yaml"
    suite.write_text(CLAIMS_SUITE)
    store = make_store(tmp_path / "results", source=suite)
    r = build_report(store, test_set="in-range")
    (row,) = r.claims.itertuples()
    assert (row.method, row.comparator, row.n_tasks) == ("db-uor", "epopt", 1)
    assert row.diff == pytest.approx(0.0) and row.p_improve == pytest.approx(0.5)
    assert row.verdict == "not supported"
    assert "## Claims" in render_markdown(r)
    result = CliRunner().invoke(app, ["report", "--results", str(store)], env={"COLUMNS": "80"})
    assert result.exit_code == 0, result.output
    assert "Claims" in result.output and "not supported" in result.output
    from robench.report.html import render_html

    page = render_html(r, figure_paths=[])
    assert 'id="claims"' in page and "not supported" in page


@pytest.mark.parametrize(
    "claims, message",
    [
        ("[{name: a, metric: E1, methods: [db-uor], against: [dr-x]}]", "'dr-x' is not one"),
        ("[{name: a, metric: E1x, methods: [db-uor], against: [dr-g]}]", "metric must be"),
        ("[{name: a, metric: E1, methods: [db-uor]}]", "give against"),
        ("[{name: a, metric: E1, methods: [db-uor], against: [dr-g], kind: best}]", "kind"),
        ("{name: a}", "must be a list"),
    ],
)
def test_a_malformed_claim_is_refused_when_the_suite_loads(tmp_path, claims, message):
    from robench.study.suite import SuiteError, load_suite

    path = tmp_path / "s.yaml"
    path.write_text(
        "name: s\ntasks: [hopper]\nmethods: {dr-g: {}, db-uor: {}}\nseeds: [2]\n"
        f"budget: {{env_steps: 1000}}\nreport:\n  claims: {claims}\n"
    )
    with pytest.raises(SuiteError, match=message):
        load_suite(path)
