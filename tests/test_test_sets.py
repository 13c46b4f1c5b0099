"""Test sets (issue 15): the out-of-range bands, their seeds, the suite's evaluation.test_sets,
eval.csv's test_set column, store completeness and the report, per set."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

import robench
from robench.cli import app
from robench.evaluate import test_params, test_set_params, test_set_seed
from robench.params import Box, Param, UniformBands
from robench.report import build_report
from robench.report.files import write_report_files
from robench.report.render import render_latex, render_markdown, tidy_csv
from robench.study.executors import LocalExecutor
from robench.study.runner import run_suite
from robench.study.store import check_trial, load_eval
from robench.study.suite import SuiteError, build_suite
from robench.trial import EvalConfig, TrialSpec

HOPPER = robench.make_task("hopper")
REACHER = robench.make_task("reacher")


# --- the band rule, by hand -------------------------------------------------------------------
def test_band_rule_reproduces_sunblaze_and_reacher_by_hand():
    hop = UniformBands.outside(HOPPER.space)
    # sunblaze: density [500, 750] ∪ [1250, 1500], friction [0.2, 0.5] ∪ [1.1, 1.4], exactly
    assert hop.bands == (((500.0, 750.0), (1250.0, 1500.0)), ((0.2, 0.5), (1.1, 1.4)))
    assert (hop.box.low.tolist(), hop.box.high.tolist()) == ([500.0, 0.2], [1500.0, 1.4])
    assert hop.box.names == HOPPER.space.names
    assert hop.describe("friction") == "U([0.2, 0.5] ∪ [1.1, 1.4])"
    rea = UniformBands.outside(REACHER.space)
    # body size [0.008, 0.05]: 0.008 − 0.021 < 0, so the lower band is [0.004, 0.008]
    assert rea.bands == (((0.004, 0.008), (0.05, 0.071)), ((0.085, 0.1), (0.13, 0.145)))
    # the rule on other ranges: gravity [7, 12.5] (w/2 = 2.75), a range that reaches 0 or below
    g = UniformBands.outside(Box((Param("g", 7.0, 12.5), Param("x", -1.0, 1.0))))
    assert g.bands == (((4.25, 7.0), (12.5, 15.25)), ((-2.0, -1.0), (1.0, 2.0)))
    tiny = UniformBands.outside(Box((Param("r", 1.0, 5.0),)))  # 1 − 2 < 0: [0.5, 1]
    assert tiny.bands == (((0.5, 1.0), (5.0, 7.0)),)


def test_bands_are_validated():
    box = Box((Param("d", 500.0, 1500.0),))
    for bad in ([[(500.0, 800.0), (700.0, 1500.0)]], [[(600.0, 750.0), (1250.0, 1500.0)]], [[]]):
        with pytest.raises(ValueError, match="ascending, disjoint"):
            UniformBands(box, bad)


def test_out_of_range_samples_lie_in_the_bands_and_cover_both():
    for task in (HOPPER, REACHER):
        dist = task.test_set("out-of-range")
        x = dist.sample(np.random.default_rng(7), 20_000)
        assert not task.space.contains(x).any()  # every draw leaves the range
        for i, per in enumerate(dist.bands):
            (a0, b0), (a1, b1) = per
            lower = (x[:, i] >= a0) & (x[:, i] <= b0)
            upper = (x[:, i] >= a1) & (x[:, i] <= b1)
            assert (lower | upper).all()  # nothing in the gap, nothing outside
            share = (b0 - a0) / ((b0 - a0) + (b1 - a1))  # uniform on the union: by length
            assert lower.mean() == pytest.approx(share, abs=0.015)
            # uniform within each band: its quartiles at a quarter, half and three quarters
            inner = x[lower, i]
            np.testing.assert_allclose(
                np.quantile(inner, [0.25, 0.5, 0.75]),
                a0 + (b0 - a0) * np.array([0.25, 0.5, 0.75]),
                atol=0.02 * (b0 - a0),
            )
    # the Reacher body size bands are 0.004 and 0.021 wide: 16% of draws below the range
    x = REACHER.test_set("out-of-range").sample(np.random.default_rng(7), 20_000)
    assert (x[:, 0] <= 0.008).mean() == pytest.approx(0.16, abs=0.01)


def test_bands_cdf_ppf_pdf_and_mass():
    dist = HOPPER.test_set("out-of-range")
    u = np.random.default_rng(0).random((500, 2))
    np.testing.assert_allclose(dist.cdf(dist.ppf(u)), u, atol=1e-12)
    # equal bands: a quarter of the mass is each band's lower half
    u = np.array([[0.0, 0.0], [0.25, 0.25], [0.75, 0.75], [1.0, 1.0]])
    np.testing.assert_allclose(dist.ppf(u), [[500, 0.2], [625, 0.35], [1375, 1.25], [1500, 1.4]])
    assert dist.mass(dist.box.low, dist.box.high) == pytest.approx(1.0)
    assert dist.mass(np.array([750.0, 0.5]), np.array([1250.0, 1.1])) == 0.0  # the gap
    assert dist.pdf(np.array([600.0, 0.3])) == pytest.approx(1 / 500 / 0.6)
    assert dist.pdf(np.array([1000.0, 0.3])) == 0.0
    sub = dist.restrict(np.array([600.0, 0.2]), np.array([1300.0, 1.4]))
    assert sub.bands[0] == ((600.0, 750.0), (1250.0, 1300.0))
    with pytest.raises(ValueError, match="misses every band"):
        dist.restrict(np.array([800.0, 0.2]), np.array([1200.0, 1.4]))


# --- test set draws and their seeds ---------------------------------------------------------
def test_in_range_draws_are_unchanged():
    # pinned before test sets existed: old results stay comparable
    p = test_params(HOPPER, 100, 0)
    expected = {
        0: (1029.113654883546, 0.7388421226295249),
        57: (1058.1248819672217, 0.8031900442975373),
        99: (1166.2437869058476, 0.8226586610421097),
    }
    for i, (density, friction) in expected.items():
        assert p[i]["density"] == pytest.approx(density, rel=1e-12)
        assert p[i]["friction"] == pytest.approx(friction, rel=1e-12)
    r = test_params(REACHER, 100, 0)
    assert r[0]["body_size"] == pytest.approx(0.03144554701021785, rel=1e-12)
    assert r[99]["body_length"] == pytest.approx(0.1161329330521055, rel=1e-12)
    assert test_params(HOPPER, 5, 3)[4]["density"] == pytest.approx(1052.0653987247101, rel=1e-12)
    assert test_set_params(HOPPER, "in-range", 100, 0) == p
    assert test_set_seed(5, "in-range") == 5


def test_each_set_has_its_own_stream():
    a = test_set_params(HOPPER, "out-of-range", 50, 0)
    assert a == test_set_params(HOPPER, "out-of-range", 50, 0)  # fixed
    assert a != test_set_params(HOPPER, "out-of-range", 50, 1)  # seeded by evaluation.seed
    # not the in-range set's uniforms mapped onto the bands
    oor = HOPPER.test_set("out-of-range")
    u_out = oor.cdf(HOPPER.space.to_array(a[0]))
    u_in = HOPPER.dist.cdf(HOPPER.space.to_array(test_params(HOPPER, 1, 0)[0]))
    assert not np.allclose(u_out, u_in)
    with pytest.raises(KeyError, match="did you mean 'out-of-range'"):
        test_set_params(HOPPER, "out-of-rang", 5, 0)


def test_a_task_may_define_its_own_test_sets():
    from robench.params import Uniform
    from robench.task import Task
    from robench.testing import ContractError, _check_test_sets

    class Heavy(Task):
        def test_sets(self):
            box = Box((Param("density", 1250.0, 2000.0),))
            return {**super().test_sets(), "heavy": Uniform(box)}

    space = Box((Param("density", 750.0, 1250.0),))
    task = Heavy("heavy-thing", 0, space, Uniform(space), Uniform(space), 10)
    assert list(task.test_sets()) == ["in-range", "out-of-range", "heavy"]
    x = task.test_set("heavy").sample(np.random.default_rng(0), 100)
    assert (x >= 1250).all()

    class Env:
        def reset(self, seed=None, options=None):
            return None, {"params": dict(options["params"])}

    _check_test_sets(task, Env())  # keeps the contract

    class NotD(Heavy):
        def test_sets(self):
            return {**super().test_sets(), "in-range": Uniform(self.space)}

    with pytest.raises(ContractError, match="must be the task's D"):
        _check_test_sets(NotD("x", 0, space, Uniform(space), Uniform(space), 10), Env())


# --- trial ids --------------------------------------------------------------------------------
def test_default_test_sets_keep_every_trial_id():
    # The id hashes resolve(); its evaluation part must be exactly what it was before test sets
    # existed (other parts, such as PPO settings, change on their own schedule).
    spec = TrialSpec("dr-u", "hopper", 0, 1000)
    assert spec.resolved["evaluation"] == {
        "test_size": 100,
        "episodes": 1,
        "seed": 0,
        "grid_cells": 10,
        "grid_per_cell": 2,
        "grid_seed": 1,
        "deterministic": True,
    }
    same = TrialSpec("dr-u", "hopper", 0, 1000, evaluation=EvalConfig(test_sets=["in-range"]))
    assert same.id == spec.id
    both = EvalConfig(test_sets=["in-range", "out-of-range"])
    other = TrialSpec("dr-u", "hopper", 0, 1000, evaluation=both)
    assert other.resolved["evaluation"]["test_sets"] == ["in-range", "out-of-range"]
    assert other.id != spec.id
    again = TrialSpec.from_dict(json.loads(json.dumps(other.to_dict())))
    assert again.id == other.id
    # a suite without test_sets resolves as before
    smoke = robench.load_suite(Path(__file__).parent.parent / "suites" / "smoke.yaml")
    assert all("test_sets" not in t.resolved["evaluation"] for t in smoke.trials)


def test_eval_config_checks_test_sets():
    assert EvalConfig(test_sets="out-of-range").test_sets == ("out-of-range",)
    for bad, message in (([], "must be a list"), ([1], "must be a list"), (["a", "a"], "twice")):
        with pytest.raises(ValueError, match=message):
            EvalConfig(test_sets=bad)


# --- a tiny real trial through the store and the report -------------------------------------
TINY = {
    "name": "sets",
    "tasks": ["inverted-pendulum"],
    "methods": {"dr-g": {"episodes_per_round": 4}},
    "seeds": [2],
    "budget": {"env_steps": 400},
    "ppo": {"defaults": {"steps_per_iteration": 200}},
    "evaluation": {"test_size": 3, "grid_cells": 0, "test_sets": ["in-range", "out-of-range"]},
}


@pytest.fixture(scope="module")
def sets_store(tmp_path_factory):
    root = tmp_path_factory.mktemp("store")
    suite = build_suite(TINY)
    run_suite(suite, root, LocalExecutor(1))
    return root, suite.trials[0].id


def test_a_trial_evaluates_on_every_set(sets_store):
    root, tid = sets_store
    path = root / "sets" / tid
    assert check_trial(path) == ("done", "")
    ev = pd.read_csv(path / "eval.csv")
    assert list(ev.columns[:3]) == ["test_set", "param_index", "episode"]
    assert ev["test_set"].tolist() == ["in-range"] * 3 + ["out-of-range"] * 3
    task = robench.make_task("inverted-pendulum")
    for name in ("in-range", "out-of-range"):
        rows = ev[ev.test_set == name]
        assert rows[["density", "friction"]].to_dict("records") == test_set_params(task, name, 3, 0)
    info = json.loads((path / "trial.json").read_text())
    assert list(info["test_sets"]) == ["in-range", "out-of-range"]
    assert info["test"] == info["test_sets"]["in-range"]  # the old key keeps its meaning
    oor = ev[ev.test_set == "out-of-range"]["return"].to_numpy()
    assert info["test_sets"]["out-of-range"]["E1"] == pytest.approx(robench.metrics.uor(oor, 1))
    assert set(load_eval(root, "sets")["test_set"]) == {"in-range", "out-of-range"}


def test_store_completeness_is_per_set(sets_store, tmp_path):
    import shutil

    root, tid = sets_store
    path = tmp_path / tid
    shutil.copytree(root / "sets" / tid, path)
    ev = pd.read_csv(path / "eval.csv")
    ev[ev.test_set == "in-range"].to_csv(path / "eval.csv", index=False)
    assert check_trial(path) == ("incomplete", "eval.csv has 0 rows of out-of-range, expected 3")
    ev.iloc[:-1].to_csv(path / "eval.csv", index=False)
    assert check_trial(path) == ("incomplete", "eval.csv has 2 rows of out-of-range, expected 3")
    ev.assign(test_set="in-range").to_csv(path / "eval.csv", index=False)
    assert check_trial(path)[1] == "eval.csv has 6 rows of in-range, expected 3"
    ev.assign(test_set=["in-range"] * 3 + ["heavy"] * 3).to_csv(path / "eval.csv", index=False)
    assert "test sets the spec does not list (heavy)" in check_trial(path)[1]
    ev.drop(columns="test_set").to_csv(path / "eval.csv", index=False)
    assert "no test_set column" in check_trial(path)[1]
    # an old trial: in-range only, eval.csv without the column
    info = json.loads((path / "trial.json").read_text())
    del info["spec"]["evaluation"]["test_sets"]
    (path / "trial.json").write_text(json.dumps(info))
    ev[ev.test_set == "in-range"].drop(columns="test_set").to_csv(path / "eval.csv", index=False)
    assert check_trial(path) == ("done", "")


def test_report_per_test_set(sets_store, tmp_path):
    root, tid = sets_store
    ev = pd.read_csv(root / "sets" / tid / "eval.csv")
    r = build_report(root)
    assert r.test_sets == ["in-range", "out-of-range"]
    for name in r.test_sets:
        returns = ev[ev.test_set == name]["return"].to_numpy()
        c = r.cell("E1", "dr-g", "inverted-pendulum", test_set=name)
        assert c["mean"] == pytest.approx(robench.metrics.uor(returns, 1))
        s = r.stats[(r.stats.test_set == name) & (r.stats.metric == "worst10")].iloc[0]
        assert s["iqm"] == pytest.approx(robench.metrics.worst_fraction(returns, 0.1))
    assert set(r.table.groupby("test_set").size()) == {4}  # every table per set
    # one set alone: the same numbers (the bootstrap restarts per set)
    alone = build_report(root, test_set="out-of-range")
    assert alone.test_sets == ["out-of-range"]
    pd.testing.assert_frame_equal(
        alone.stats.reset_index(drop=True),
        r.stats[r.stats.test_set == "out-of-range"].reset_index(drop=True),
    )
    md = render_markdown(r)
    head_in = "## Test set in-range: drawn from D, the paper's test set"
    head_out = "## Test set out-of-range: each parameter uniform on two bands"
    assert head_in in md and head_out in md and md.index(head_in) < md.index(head_out)
    assert md.count("### E_1: expected worse") == 2 and md.count("#### E1") == 2
    # the 4 metric tables per set, then the statistics across tasks: one per metric and set
    assert render_latex(r).count("\\begin{tabular}") == 8 + 8
    # a store of DR-G alone: the title names no k of UOR methods (issue 37)
    assert "% E_0: average return (paper Table 3) (out-of-range)" in render_latex(r)
    df = pd.read_csv(pd.io.common.StringIO(tidy_csv(r)))
    assert df.columns[-1] == "test_set" and set(df.test_set) == {"in-range", "out-of-range"}
    names = {p.name for p in write_report_files(r, tmp_path / "out")}
    assert {"report.md", "tables.csv", "stats.csv"} <= names
    assert set(pd.read_csv(tmp_path / "out" / "stats.csv")["test_set"]) == set(r.test_sets)


def test_cli_report_test_set_option(sets_store):
    root, _ = sets_store
    runner = CliRunner()
    out = runner.invoke(
        app, ["report", "--results", str(root), "--format", "md", "--test-set", "out-of-range"]
    )
    assert out.exit_code == 0, out.output
    assert "Test set out-of-range" in out.output and "Test set in-range" not in out.output
    both = runner.invoke(app, ["report", "--results", str(root)], env={"COLUMNS": "160"})
    assert both.exit_code == 0 and both.output.index("in-range") < both.output.index("out-of-range")
    bad = runner.invoke(app, ["report", "--results", str(root), "--test-set", "out-of-rnage"])
    assert bad.exit_code == 2 and "did you mean 'out-of-range'" in bad.output


def test_art_figure_per_test_set(tmp_path):
    """plot_art reads eval.csv itself: each set's figure must draw that set's returns only."""
    from robench.report import test_set_view
    from robench.report.plots import plot_art

    sdir = tmp_path / "r" / "art"
    manifest = {"suite": "art", "trials": {}}
    for k, seed in ((0.0, 2), (1.0, 2)):
        tid = f"dbuor{int(k)}{seed}".ljust(12, "0")
        spec = {"method": "db-uor", "task": "hopper", "seed": seed, "method_config": {"k": k}}
        manifest["trials"][tid] = spec
        tdir = sdir / tid
        tdir.mkdir(parents=True)
        evaluation = {"test_size": 10, "test_sets": ["in-range", "out-of-range"]}
        info = {"k": k, "spec": {**spec, "task": "hopper-v0", "evaluation": evaluation}}
        (tdir / "trial.json").write_text(json.dumps(info))
        returns = np.arange(10.0) + 10 * k
        pd.DataFrame(
            {
                "test_set": ["in-range"] * 10 + ["out-of-range"] * 10,
                "param_index": list(range(10)) * 2,
                "episode": 0,
                "density": 1000.0,
                "friction": 0.8,
                "return": np.concatenate([returns + 1, -(returns + 1)]),
                "length": 10,
            }
        ).to_csv(tdir / "eval.csv", index=False)
        pd.DataFrame({"iteration": [0], "env_steps": [100], "episodes": [1]}).to_csv(
            tdir / "curve.csv", index=False
        )
        (tdir / "DONE").write_text("")
    (sdir / "suite.json").write_text(json.dumps(manifest))
    r = build_report(tmp_path / "r")
    view_in = test_set_view(r, "in-range", tmp_path / "v")
    view_out = test_set_view(r, "out-of-range", tmp_path / "v")
    d_in = plot_art(view_in, "hopper", tmp_path / "a.png")["db-uor"][(0, 1)]
    d_out = plot_art(view_out, "hopper", tmp_path / "b.png")["db-uor"][(0, 1)]
    # in-range groups ART_0 = 1..10, ART_1 = 11..20: (ART_1 − ART_0)/|ART_0| = 10 / (i + 1)
    np.testing.assert_allclose(d_in, 10 / np.arange(1, 11))
    # out-of-range: returns −20..−11 (k=1) against −10..−1 (k=0), sorted ascending
    np.testing.assert_allclose(d_out, -10 / np.arange(10, 0, -1))
    names = {p.name for p in write_report_files(r, tmp_path / "out")}
    assert {"art-hopper.png", "art-hopper-out-of-range.png"} <= names


# --- suite validation -------------------------------------------------------------------------
def test_suite_names_unknown_test_sets_for_each_task():
    with pytest.raises(SuiteError, match=r"evaluation.test_sets\[1\]: task inverted-pendulum"):
        build_suite({**TINY, "evaluation": {"test_sets": ["in-range", "out-of-rnage"]}})
    suite = build_suite(TINY)
    assert suite.trials[0].evaluation.test_sets == ("in-range", "out-of-range")


def test_check_lists_the_test_sets(tmp_path):
    import yaml

    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump({**TINY, "tasks": ["hopper", "reacher"]}))
    out = CliRunner().invoke(app, ["check", str(path), "--no-trials"], env={"COLUMNS": "300"})
    assert out.exit_code == 0, out.output
    assert "test sets: 2, each 3 environments × 1 episode (6 test episodes per trial" in (
        out.output
    )
    assert "out-of-range: hopper: density U([500, 750] ∪ [1250, 1500])" in out.output
    assert "reacher: body_size U([0.004, 0.008] ∪ [0.05, 0.071])" in out.output


def test_list_shows_the_test_sets():
    out = CliRunner().invoke(app, ["list", "tasks", "--format", "json"])
    hopper = next(t for t in json.loads(out.output)["tasks"] if t["name"] == "hopper")
    assert hopper["test_sets"]["out-of-range"]["density"] == "U([500, 750] ∪ [1250, 1500])"
    assert hopper["test_sets"]["in-range"]["friction"] == "N(0.8, 0.1²) on [0.5, 1.1]"


def test_cli_train_evaluates_on_the_named_sets(tmp_path):
    args = ["train", "-m", "dr-u", "-t", "inverted-pendulum", "-s", "0", "-n", "300"]
    args += ["-o", str(tmp_path / "t"), "--test-size", "3", "--grid-cells", "0"]
    out = CliRunner().invoke(app, [*args, "--test-sets", "in-range,out-of-range"])
    assert out.exit_code == 0, out.output
    assert "test: E0" in out.output and "test out-of-range: E0" in out.output
    ev = pd.read_csv(tmp_path / "t" / "eval.csv")
    assert ev["test_set"].value_counts().to_dict() == {"in-range": 3, "out-of-range": 3}
    bad = CliRunner().invoke(app, [*args, "--test-sets", "out-of-rang"])
    assert bad.exit_code == 2 and "did you mean 'out-of-range'" in bad.output
