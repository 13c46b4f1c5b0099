"""Suites: validation (a corpus of malformed files), expansion, overlays and the CLI."""

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from typer.testing import CliRunner

from robench.cli import app
from robench.study.suite import SuiteError, load_suite, parse_seeds

GOOD = """\
name: t
tasks: [inverted-pendulum]
methods:
  dr-u: {}
  epopt: {epsilon: 0.2}
  db-uor: {k: [0, 1], blocks: 4}
seeds: [2, 4]
budget: {env_steps: 1000}
"""


def write(tmp_path, text, name="suite.yaml"):
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


# (suite text, the field the one-line error must name, a fragment of what is allowed)
MALFORMED = [
    (GOOD.replace("name: t", "nme: t"), "unknown key 'nme'", "did you mean 'name'"),
    (GOOD.replace("name: t\n", ""), "name: required", ""),
    (GOOD.replace("inverted-pendulum", "invertd-pendulum"), "tasks[0]", "did you mean"),
    (GOOD.replace("dr-u: {}", "dr-uu: {}"), "methods: unknown method 'dr-uu'", "did you mean"),
    (
        GOOD.replace("epsilon: 0.2", "epsilon: 1.5"),
        "methods.epopt.epsilon",
        "must be in (0, 1], got 1.5",
    ),
    (
        GOOD.replace("epsilon: 0.2", "epsilom: 0.2"),
        "methods.epopt.epsilom",
        "did you mean 'epsilon'",
    ),
    (GOOD.replace("epsilon: 0.2", "epsilon: high"), "methods.epopt.epsilon", "must be a number"),
    (GOOD.replace("dr-u: {}", "dr-u: {k: [1]}"), "methods.dr-u.k", "only UOR methods take k"),
    (GOOD.replace("k: [0, 1]", "k: [-1]"), "methods.db-uor.k", "must be a finite number >= 0"),
    (GOOD.replace("k: [0, 1]", "k: [one]"), "methods.db-uor.k", "must be a number"),
    (GOOD.replace("seeds: [2, 4]", "seeds: 2...12"), "seeds", "range like '2..12:2'"),
    (GOOD.replace("seeds: [2, 4]", "seeds: 12..2"), "seeds", "is empty"),
    (GOOD.replace("seeds: [2, 4]", "seeds: [2, 2]"), "seeds", "more than once"),
    (
        GOOD.replace("{env_steps: 1000}", "{env_steps: -5}"),
        "budget.env_steps",
        "must be a whole number > 0, got -5",
    ),
    (
        GOOD.replace("{env_steps: 1000}", "{steps: 1000}"),
        "budget: unknown key 'steps'",
        "did you mean",
    ),
    (
        GOOD.replace("{env_steps: 1000}", "{env_steps: 1000, episodes: 50}"),
        "budget",
        "give exactly one of env_steps, iterations, episodes",
    ),
    (GOOD.replace("{env_steps: 1000}", "{}"), "budget", "give exactly one of"),
    (GOOD.replace("{env_steps: 1000}", "{iterations: 2.5}"), "budget.iterations", "whole number"),
    (
        GOOD + "overrides: [{method: dr-u, budget: {episodes: 0}}]\n",
        "overrides.0.budget.episodes",
        "must be a whole number > 0, got 0",
    ),
    (GOOD.replace("epsilon: 0.2", "warmup_fraction: 0.7"), "methods.epopt", "most of the run"),
    (GOOD + "evaluation: {deterministic: maybe}\n", "evaluation", "true or false"),
    (GOOD + "ppo: {defaults: {actor_lr: -1}}\n", "ppo.defaults", "learning rates must be > 0"),
    (
        GOOD + "ppo: {defaults: {actr_lr: 3e-4}}\n",
        "ppo.defaults: unknown setting 'actr_lr'",
        "did you mean 'actor_lr'",
    ),
    (GOOD + "ppo: {tasks: {hopper: {actor_lr: 1e-3}}}\n", "ppo.tasks", "not one of the suite"),
    (
        GOOD + "evaluation: {test_sise: 10}\n",
        "evaluation: unknown key 'test_sise'",
        "did you mean 'test_size'",
    ),
    (
        GOOD + "overrides: [{method: mrpo, ppo: {actor_lr: 1e-3}}]\n",
        "overrides[0].method",
        "not one of the suite's methods",
    ),
    (
        GOOD + "evaluation: {test_sets: [in-range, out-of-rnage]}\n",
        "evaluation.test_sets[1]: task inverted-pendulum has no test set 'out-of-rnage'",
        "did you mean 'out-of-range'",
    ),
    (GOOD + "evaluation: {test_sets: []}\n", "evaluation.test_sets", "list of test set names"),
    (
        GOOD + "evaluation: {test_sets: [out-of-range, out-of-range]}\n",
        "evaluation.test_sets",
        "a set is listed twice",
    ),
    (
        GOOD + "evaluation: {test_set: [out-of-range]}\n",
        "evaluation: unknown key 'test_set'",
        "did you mean 'test_sets'",
    ),
    (GOOD + "include: [missing.yaml]\n", "include: missing.yaml", "no such file"),
    ("name: t\ntasks: [hopper\n", "not valid YAML", "line"),
    ("- just\n- a list\n", "a suite is a mapping", ""),
]


@pytest.mark.parametrize("text,field,allowed", MALFORMED)
def test_malformed_suite_is_one_clear_line_and_writes_nothing(tmp_path, text, field, allowed):
    path = write(tmp_path, text)
    results = tmp_path / "results"
    result = CliRunner().invoke(app, ["run", str(path), "--results", str(results)])
    assert result.exit_code == 2, result.output
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert len(lines) == 1, result.output
    assert field in lines[0] and allowed in lines[0], lines[0]
    assert not results.exists()


LOL = "".join(
    f"l{i}: &l{i} [{', '.join([f'*l{i - 1}'] * 9) if i else ', '.join(['lol'] * 9)}]\n"
    for i in range(10)
)

# Hostile or subtly wrong files: each one line naming the field, exit 2, nothing written.
HOSTILE = [
    (GOOD + "methods:\n  dr-g: {}\n", "line 9", "duplicate key 'methods' (first on line 3)"),
    (
        GOOD.replace("  epopt: {epsilon: 0.2}", "  epopt: {epsilon: 0.2, epsilon: 0.3}"),
        "line 5",
        "duplicate key 'epsilon'",
    ),
    (GOOD.replace("name: t", "name: t\nname: u"), "line 2", "duplicate key 'name'"),
    (LOL + GOOD + "ppo: {defaults: {extra: {x: *l9}}}\n", "line", "aliases expand to more than"),
    ("a: &a [1, *a]\n" + GOOD, "line 1", "refers to itself"),
    ("x: " + "[" * 30 + "]" * 30 + "\n" + GOOD, "line 1", "nested deeper than 20"),
    (GOOD.replace("seeds: [2, 4]", "seeds: [-1, 2]"), "seeds", "must be in [0, 2**32)"),
    (GOOD.replace("seeds: [2, 4]", "seeds: 0..100000000"), "seeds", "more than 1000 seeds"),
    (GOOD.replace("seeds: [2, 4]", "seeds: [true]"), "seeds", "list of ints"),
    (GOOD.replace("k: [0, 1]", "k: [.inf]"), "methods.db-uor.k", "finite"),
    (GOOD.replace("k: [0, 1]", "k: [.nan]"), "methods.db-uor.k", "finite"),
    (GOOD.replace("k: [0, 1]", "k: [1, 1]"), "methods.db-uor.k", "repeats a value"),
    (GOOD.replace("blocks: 4", "blocks: 15"), "methods.db-uor.blocks", "is not a perfect square"),
    (GOOD + "ppo: {defaults: {actor_lr: .nan}}\n", "ppo.defaults", "actor_lr: must be a finite"),
    (GOOD + "ppo: {defaults: {gamma: .inf}}\n", "ppo.defaults", "gamma: must be a finite"),
    (GOOD + "ppo: {defaults: {n_epochs: 2.5}}\n", "ppo.defaults", "n_epochs: must be an integer"),
    (GOOD + "ppo: {defaults: {normalize_obs: 1}}\n", "ppo.defaults", "true or false"),
    (GOOD + "ppo: {defaults: {grad_clip: both}}\n", "ppo.defaults", "grad_clip: must be one of"),
    (GOOD + "evaluation: {test_size: 2.5}\n", "evaluation.test_size", "must be an integer"),
    (GOOD + "evaluation: {test_size: '100'}\n", "evaluation.test_size", "must be an integer"),
    (GOOD + "evaluation: {seed: -3}\n", "evaluation", "seed and grid_seed must be in"),
    (GOOD + "evaluation: {test_sets: [1, 2]}\n", "evaluation.test_sets", "list of test set names"),
    (GOOD + "evaluation: {test_sets: {a: 1}}\n", "evaluation.test_sets", "list of test set names"),
    (GOOD + "evaluation: {test_sets: [null]}\n", "evaluation.test_sets", "list of test set names"),
    (
        GOOD + "evaluation: {test_sets: [" + "x" * 300 + "]}\n",
        "evaluation.test_sets[0]",
        "has no test set 'xxxxxxxx",
    ),
    (GOOD + "report_k: .nan\n", "report_k", "finite number >= 0"),
    (GOOD + "report_k: '-3'\n", "report_k", "must be a number >= 0"),
    (GOOD + "report_k: -3\n", "report_k", "finite number >= 0"),
    (GOOD.replace("{env_steps: 1000}", "{env_steps: true}"), "budget.env_steps", "whole number"),
    (GOOD.replace("{env_steps: 1000}", "{env_steps: '1000'}"), "budget.env_steps", "whole number"),
    (GOOD.replace("name: t", "name: " + "n" * 65), "name", "at most 64 characters"),
    (GOOD.replace("name: t", "name: ../../etc"), "name", "letters, digits"),
    (GOOD.replace("name: t", "name: 12"), "name", "letters, digits"),
    (
        GOOD + "overrides: [{method: epopt, config: {epsilon: 7}}]\n",
        "overrides[0].config.epsilon",
        "must be in (0, 1]",
    ),
    (
        GOOD + "overrides: [{method: db-uor, config: {k: 3}}]\n",
        "overrides[0].config.k",
        "set k under methods.db-uor",
    ),
    (GOOD + "include: [/etc/passwd]\n", "include", "outside the suite's folder"),
    (GOOD + "include: [/dev/zero]\n", "include", "outside the suite's folder"),
    (GOOD + "include: [../x.yaml]\n", "include", "outside the suite's folder"),
    (GOOD + "include: [nothere.yaml]\n", "include", "no such file"),
    (GOOD.replace("tasks: [inverted-pendulum]", "tasks: [[1, 2]]"), "tasks", "task names"),
    ("- just\n- a list\n", "", "a suite is a mapping"),
    ("name: [unclosed\n", "line", "not valid YAML"),
]


@pytest.mark.parametrize("text,field,allowed", HOSTILE)
def test_hostile_suite_is_one_short_line_within_seconds(tmp_path, text, field, allowed):
    import time

    (tmp_path / "suites").mkdir()
    path = tmp_path / "suites" / "suite.yaml"
    path.write_text(text)
    t0 = time.perf_counter()
    result = CliRunner().invoke(app, ["check", str(path)])
    assert time.perf_counter() - t0 < 5
    assert result.exit_code == 2, result.output
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert len(lines) == 1 and len(lines[0]) < 400, result.output
    assert field in lines[0] and allowed in lines[0], lines[0]
    assert not (tmp_path / "results").exists()


def test_special_files_are_refused(tmp_path):
    bad = tmp_path / "latin1.yaml"
    bad.write_bytes(GOOD.replace("name: t", "name: t # caf\xe9").encode("latin-1"))
    for path, message in (
        (bad, "line 1: not UTF-8 text (byte 0xe9)"),
        (tmp_path, "not a regular file"),
        (tmp_path / "missing.yaml", "no such file"),
        (Path("/dev/zero"), "not a regular file"),
    ):
        result = CliRunner().invoke(app, ["check", str(path)])
        assert result.exit_code == 2 and message in result.output, result.output
    big = tmp_path / "big.yaml"
    big.write_text(GOOD + "#" * 1_100_000 + "\n")
    result = CliRunner().invoke(app, ["check", str(big)])
    assert result.exit_code == 2 and "a suite file is at most" in result.output


def test_includes_under_the_suite_folder_still_work(tmp_path):
    (tmp_path / "tuned").mkdir()
    (tmp_path / "tuned" / "o.yaml").write_text("methods:\n  epopt: {epsilon: 0.5}\n")
    suite = load_suite(write(tmp_path, GOOD + "include: [tuned/o.yaml]\n"))
    assert {
        t.spec.method_config.get("epsilon") for t in suite.trials if t.spec.method == "epopt"
    } == {0.5}


def test_corpus_is_large_enough():
    assert len(MALFORMED) + len(HOSTILE) >= 40


def test_good_suite_expands(tmp_path):
    suite = load_suite(write(tmp_path, GOOD))
    # 1 task × (dr-u + epopt + db-uor × 2 k) × 2 seeds
    assert len(suite.trials) == 8
    assert {(t.spec.method, t.k) for t in suite.trials} == {
        ("dr-u", None),
        ("epopt", None),
        ("db-uor", 0.0),
        ("db-uor", 1.0),
    }
    ids = [t.id for t in suite.trials]
    assert len(set(ids)) == 8


def test_yaml_traps_are_numbers(tmp_path):
    text = (
        GOOD.replace("{env_steps: 1000}", "{env_steps: 1e4}")
        + "ppo: {defaults: {actor_lr: 3e-4}}\n"
    )
    suite = load_suite(write(tmp_path, text))
    t = suite.trials[0]
    assert t.budget.unit == "env_steps" and t.budget.amount == 10000
    assert t.spec.ppo["actor_lr"] == 3e-4


def test_seed_ranges():
    assert parse_seeds("2..12:2") == [2, 4, 6, 8, 10, 12]
    assert parse_seeds("1..3") == [1, 2, 3]
    assert parse_seeds([5]) == [5]


def test_include_overlay_changes_the_trials(tmp_path):
    write(
        tmp_path,
        "methods:\n  epopt: {epsilon: 0.5}\nppo:\n  defaults: {actor_lr: 1.0e-3}\n",
        "tuned.yaml",
    )
    base = load_suite(write(tmp_path, GOOD))
    tuned = load_suite(write(tmp_path, GOOD + "include: [tuned.yaml]\n", "with.yaml"))
    epopt = next(t for t in tuned.trials if t.spec.method == "epopt")
    assert epopt.spec.method_config["epsilon"] == 0.5 and epopt.spec.ppo["actor_lr"] == 1e-3
    assert {t.id for t in base.trials}.isdisjoint({t.id for t in tuned.trials})


def test_paper_suite_is_360_trials_with_stable_ids():
    suite = load_suite("suites/paper.yaml")
    assert len(suite.trials) == 6 * (4 + 2 * 3) * 6 == 360
    ids = [t.id for t in suite.trials]
    assert len(set(ids)) == 360
    code = (
        "from robench.study.suite import load_suite; print(','.join(t.id for t in "
        "load_suite('suites/paper.yaml').trials))"
    )
    again = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        check=True,
        env={"PYTHONHASHSEED": "123", "PATH": ""},
    )
    assert again.stdout.strip().split(",") == ids
    by = {(t.spec.method, t.spec.task, t.k, t.seed): t for t in suite.trials}
    assert by[("db-uor", "hopper", 1.0, 2)].spec.ppo["actor_lr"] == 4e-4  # Table 5
    assert by[("db-uor", "walker2d", 21.0, 2)].spec.method_config["blocks"] == 256
    assert by[("dr-u", "humanoid", None, 12)].spec.ppo["n_minibatches"] == 128  # Table 6
    # the advantage rule chosen on Humanoid's held-out curves, for the baselines alone
    assert by[("mrpo", "humanoid", None, 2)].spec.ppo["advantage_norm"] == "batch"
    assert "advantage_norm" not in by[("db-uor", "humanoid", 1.0, 2)].spec.ppo
    assert "advantage_norm" not in by[("dr-u", "hopper", None, 2)].spec.ppo
    assert by[("epopt", "reacher", None, 4)].spec.ppo["actor_lr"] == 5e-4
    assert sorted({t.seed for t in suite.trials}) == [2, 4, 6, 8, 10, 12]


def test_check_prints_trials_and_budget(tmp_path):
    result = CliRunner().invoke(app, ["check", "suites/paper.yaml"], env={"COLUMNS": "200"})
    assert result.exit_code == 0, result.output
    # 5 tasks × 60 trials × 10⁷ steps + Walker 2d's 60 × 2.56 × 10⁷
    assert "360 trials" in result.output and "4,536,000,000 env steps" in result.output


def test_only_filter(tmp_path):
    suite = load_suite(write(tmp_path, GOOD))
    from robench.study.suite import parse_only

    sub = suite.only(parse_only("method=db-uor,k=1"))
    assert len(sub.trials) == 2 and all(t.k == 1.0 for t in sub.trials)
    with pytest.raises(SuiteError, match="did you mean 'task'"):
        parse_only("tsk=hopper")


def test_smoke_and_mini_suites_are_valid():
    smoke, mini = load_suite("suites/smoke.yaml"), load_suite("suites/mini.yaml")
    assert {t.spec.method for t in smoke.trials} == {
        "dr-u",
        "dr-g",
        "epopt",
        "mrpo",
        "db-uor",
        "df-uor",
    }
    assert len(mini.trials) == 3 * (4 + 2 * 3) * 3
    # the first mini run's store keeps its own name, so the new suite never mixes with it
    assert mini.name != "mini"


def test_dry_run_writes_nothing(tmp_path):
    results = tmp_path / "r"
    result = CliRunner().invoke(
        app,
        ["run", str(write(tmp_path, GOOD)), "--results", str(results), "--dry-run"],
        env={"COLUMNS": "200"},
    )
    assert result.exit_code == 0 and "to run" in result.output
    assert not results.exists()


def test_budget_units_and_per_method_overrides(tmp_path):
    text = GOOD + textwrap.dedent(
        """\
        overrides:
          - {method: db-uor, budget: {iterations: 7}}
          - {method: dr-u, budget: {episodes: 90}}
        """
    )
    suite = load_suite(write(tmp_path, text))
    by = {t.spec.method: t.budget for t in suite.trials}
    assert str(by["db-uor"]) == "7 iterations" and str(by["dr-u"]) == "90 episodes"
    assert str(by["epopt"]) == "1,000 env steps"
    assert suite.budget_totals() == {"iterations": 28, "episodes": 180, "env_steps": 2000}
    # the unit is part of the trial id: 7 iterations is not 7 env steps
    ids = {t.budget.unit: t.id for t in suite.trials}
    assert len(set(ids.values())) == 3


def test_paper_faithful_states_the_papers_budgets():
    suite = load_suite("suites/paper-faithful.yaml")
    assert len(suite.trials) == 360
    for t in suite.trials:
        expected = (
            "1,000 iterations" if t.spec.method in ("db-uor", "df-uor") else "50,000 episodes"
        )
        assert str(t.budget) == expected, (t.spec.method, t.spec.task)
    by = {(t.spec.method, t.spec.task): t for t in suite.trials}
    assert by[("df-uor", "walker2d")].spec.method_config["n1"] == 256
    assert by[("epopt", "walker2d")].spec.method_config["episodes_per_round"] == 256


@pytest.mark.parametrize("name", ["paper", "paper-faithful", "mini"])
def test_shipped_suites_are_fair(name):
    from robench.study.check import fairness_warnings, iteration_rows

    rows = iteration_rows(load_suite(f"suites/{name}.yaml"))
    assert fairness_warnings(rows) == []
    for task in {r.task for r in rows}:
        sizes = {r.episodes_per_iteration for r in rows if r.task == task}
        assert len(sizes) == 1, (task, sizes)
        assert all(r.iterations >= 50 for r in rows if r.task == task)


def test_iteration_arithmetic_by_hand(tmp_path):
    from robench.study.check import fairness_warnings, iteration_rows

    text = textwrap.dedent(
        """\
        name: t
        tasks: [half-cheetah, reacher]
        methods:
          dr-u: {episodes_per_round: 4}
          db-uor: {k: [0, 1], blocks: 9}
        seeds: [2]
        budget: {env_steps: 90000}
        ppo:
          defaults: {steps_per_iteration: 0, minibatch_size: 500, n_epochs: 3}
          tasks:
            reacher: {steps_per_iteration: 1000}
        """
    )
    rows = {(r.task, r.method): r for r in iteration_rows(load_suite(write(tmp_path, text)))}
    dr, db = rows[("half-cheetah", "dr-u")], rows[("half-cheetah", "db-uor")]
    assert (dr.episodes_per_iteration, dr.env_steps_per_iteration, dr.iterations) == (4, 4000, 23)
    assert (db.episodes_per_iteration, db.env_steps_per_iteration, db.iterations) == (9, 9000, 10)
    assert dr.gradient_steps_per_iteration == 3 * 8 and db.ks == [0.0, 1.0]
    assert not dr.at_least  # Half Cheetah never ends early: the count is exact
    # Reacher: 50-step episodes, plans repeated until 1000 steps: 5 plans of 4, 3 plans of 9
    r = rows[("reacher", "dr-u")]
    assert (r.episodes_per_iteration, r.env_steps_per_iteration, r.iterations) == (20, 1000, 90)
    assert rows[("reacher", "db-uor")].episodes_per_iteration == 27
    warnings = fairness_warnings(list(rows.values()))
    assert any("half-cheetah: methods plan different episodes" in w for w in warnings)
    assert any(
        "half-cheetah: fewer than 50 PPO updates" in w and "db-uor 10" in w for w in warnings
    )


def test_check_reads_at_80_columns_and_warns_on_stderr(tmp_path):
    result = CliRunner().invoke(app, ["check", "suites/mini.yaml", "--no-trials"])
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    assert max(len(line) for line in lines) <= 80
    assert "warning" not in result.output
    assert any(line.split()[:3] == ["hopper", "db-uor", "0,1,21"] for line in lines if line.strip())
    text = " ".join(result.output.split())
    assert "epopt (hopper, half-cheetah): ε = 1 for the first 30% of the budget (≈ 15" in text
    smoke = CliRunner().invoke(app, ["check", "suites/smoke.yaml", "--no-trials"])
    assert smoke.exit_code == 0 and "methods plan different episodes" in smoke.output


# The report: block (issue 15): how `robench report` normalises the statistics across tasks.
# robench.study.suite checks it (robench.study.report_block parses it); it enters no trial spec.
REPORT_MALFORMED = [
    ("report: {refs: {}}", "report: unknown key 'refs'", "did you mean 'references'"),
    ("report: {references: {hihg: dr-u}}", "report.references: unknown key", "'high'"),
    ("report: {references: {high: epopd}}", "report.references.high", "did you mean 'epopt'"),
    ("report: {references: {low: yes}}", "report.references.low", "a method name or a number"),
    ("report: {references: {low: .nan}}", "report.references.low", "must be a finite number"),
    ("report: {references: {low: 5, high: 1}}", "report.references", "must be above"),
    ("report: {references: {low: dr-u, high: dr-u}}", "report.references", "are the same"),
    (
        "report: {references: {tasks: {invertd-pendulum: {low: 1}}}}",
        "report.references.tasks",
        "did you mean 'inverted-pendulum'",
    ),
    (
        "report: {references: {tasks: {inverted-pendulum: {lo: 1}}}}",
        "report.references.tasks.inverted-pendulum: unknown key 'lo'",
        "did you mean 'low'",
    ),
]


@pytest.mark.parametrize("block,field,allowed", REPORT_MALFORMED)
def test_malformed_report_block_is_one_clear_line(tmp_path, block, field, allowed):
    path = write(tmp_path, GOOD + block + "\n")
    result = CliRunner().invoke(app, ["check", str(path)])
    assert result.exit_code == 2, result.output
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert len(lines) == 1, result.output
    assert field in lines[0] and allowed in lines[0], lines[0]


def test_report_block_changes_no_trial_id(tmp_path):
    plain = load_suite(write(tmp_path, GOOD))
    block = (
        "report:\n  references: {low: random, high: epopt, tasks: {inverted-pendulum: {low: 0}}}\n"
    )
    with_block = load_suite(write(tmp_path, GOOD + block, "with.yaml"))
    assert [t.id for t in with_block.trials] == [t.id for t in plain.trials]
    assert with_block.references.high == "epopt"
    assert with_block.references.for_task("inverted-pendulum") == {"low": 0.0, "high": "epopt"}


def test_suite_with_a_report_block_checks_and_suite_imports_no_report(tmp_path):
    block = "report:\n  references: {high: epopt, tasks: {inverted-pendulum: {low: -3}}}\n"
    result = CliRunner().invoke(app, ["check", str(write(tmp_path, GOOD + block)), "--no-trials"])
    assert result.exit_code == 0, result.output
    # the suite is a lower layer than the report: loading one must not import the other
    code = "import sys, robench.study.suite; print('robench.report' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


# Bad input that once passed (1.0e300 as a count), or came out as a traceback (2024-13-45) or
# a line that did not say what was wrong (an empty file): `robench check` prints exactly
# "error: FILE<this>" and exits 2.
EXACT = [
    (
        GOOD.replace("epsilon: 0.2", "epsilon: 0.2, episodes_per_round: 1.0e300"),
        ": methods.epopt.episodes_per_round: must be an integer of at most 2**53, got 1e+300, "
        "which is no sensible integer",
    ),
    (
        GOOD.replace("epsilon: 0.2", "epsilon: 0.2, episodes_per_round: 100000000000000000000"),
        ": methods.epopt.episodes_per_round: must be an integer of at most 2**53, "
        "got 100000000000000000000, which is no sensible integer",
    ),
    (
        GOOD.replace("epsilon: 0.2", "epsilon: 0.2, episodes_per_round: 2.5"),
        ": methods.epopt.episodes_per_round: must be an integer, got 2.5",
    ),
    (
        GOOD.replace("blocks: 4", "blocks: 1.0e300"),
        ": methods.db-uor.blocks: must be an integer of at most 2**53, got 1e+300, "
        "which is no sensible integer",
    ),
    (
        GOOD + "overrides: [{method: epopt, config: {episodes_per_round: 1.0e300}}]\n",
        ": overrides[0].config.episodes_per_round: must be an integer of at most 2**53, "
        "got 1e+300, which is no sensible integer",
    ),
    (
        GOOD + "ppo: {defaults: {n_epochs: 1.0e300}}\n",
        ": ppo.defaults.n_epochs: must be an integer of at most 2**53, got 1e+300, "
        "which is no sensible integer",
    ),
    (
        GOOD + "evaluation: {test_size: 1.0e300}\n",
        ": evaluation.test_size: must be an integer of at most 2**53, got 1e+300, "
        "which is no sensible integer",
    ),
    (
        GOOD.replace("seeds: [2, 4]", "seeds: [2.5]"),
        ": seeds: must be a list of ints or a range like '2..12:2', got 2.5 at seeds[0]",
    ),
    (
        GOOD.replace("seeds: [2, 4]", "seeds: [2, 4.0]"),
        ": seeds: must be a list of ints or a range like '2..12:2', got 4.0 at seeds[1] (write 4)",
    ),
    (
        GOOD.replace("seeds: [2, 4]", "seeds: [1.0e300]"),
        ": seeds: must be a list of ints or a range like '2..12:2', got 1e+300 at seeds[0]",
    ),
    (
        GOOD.replace("seeds: [2, 4]", "seeds: [2, 2]"),
        ": seeds: seed 2 listed more than once, got [2, 2]: list each seed once",
    ),
    (
        GOOD.replace("seeds: [2, 4]", "seeds: [2, 4, 2, 4]"),
        ": seeds: seeds 2, 4 listed more than once, got [2, 4, 2, 4]: list each seed once",
    ),
    (
        GOOD.replace("seeds: [2, 4]", "seeds: []"),
        ": seeds: the list is empty, got []: give at least one seed, e.g. [2, 4, 6]",
    ),
    (
        GOOD.replace("{env_steps: 1000}", "{env_steps: 1.5}"),
        ": budget.env_steps: must be a whole number, got 1.5",
    ),
    (
        GOOD.replace("{env_steps: 1000}", "{env_steps: 1.0e300}"),
        ": budget.env_steps: must be a whole number of at most 2**53, got 1e+300, "
        "which is no sensible count",
    ),
    (
        GOOD.replace("seeds: [2, 4]", "seeds: [2024-01-01]"),
        ": line 7: seeds[0]: a YAML !!timestamp value (datetime.date) is not allowed here; "
        "write a number or a quoted string",
    ),
    (
        GOOD.replace("epsilon: 0.2", "epsilon: 2024-01-01"),
        ": line 5: methods.epopt.epsilon: a YAML !!timestamp value (datetime.date) is not "
        "allowed here; write a number or a quoted string",
    ),
    (
        GOOD.replace("name: t", "name: 2001-12-14t21:59:43.10-05:00"),
        ": line 1: name: a YAML !!timestamp value (datetime.datetime) is not allowed here; "
        "write a number or a quoted string",
    ),
    (  # not a date at all (month 13): PyYAML itself would raise a bare ValueError
        GOOD.replace("name: t", "name: 2024-13-45"),
        ": line 1: name: a YAML !!timestamp value (datetime.date) is not allowed here; "
        "write a number or a quoted string",
    ),
    (
        GOOD.replace("seeds: [2, 4]", "seeds: !!binary aGVsbG8="),
        ": line 7: seeds: a YAML !!binary value (bytes) is not allowed here; "
        "write a number or a quoted string",
    ),
    (
        GOOD.replace("tasks: [inverted-pendulum]", "tasks: !!set {inverted-pendulum}"),
        ": line 2: tasks: a YAML !!set value (set) is not allowed here; write a list",
    ),
    (
        GOOD.replace("dr-u: {}", "dr-u: !!omap [{a: 1}]"),
        ": line 4: methods.dr-u: a YAML !!omap value (list of pairs) is not allowed here; "
        "write a mapping",
    ),
    (
        GOOD.replace("dr-u: {}", "2024-01-01: {}"),
        ": line 4: methods: a YAML !!timestamp key (datetime.date) is not allowed here; "
        "write a quoted string",
    ),
    (
        GOOD + "report: {references: {low: 2024-01-01}}\n",
        ": line 9: report.references.low: a YAML !!timestamp value (datetime.date) is not "
        "allowed here; write a number or a quoted string",
    ),
    ("", " is empty: a suite needs at least name, tasks, methods, seeds and budget"),
    (
        "# a suite, one day\n\n   \n",
        " is empty: a suite needs at least name, tasks, methods, seeds and budget",
    ),
]


@pytest.mark.parametrize("text,message", EXACT)
def test_bad_input_is_exactly_one_line(tmp_path, text, message):
    path = write(tmp_path, text)
    result = CliRunner().invoke(app, ["check", str(path)])
    assert result.exit_code == 2, result.output
    assert result.output == f"error: {path}{message}\n"


def test_an_empty_include_says_so(tmp_path):
    (tmp_path / "empty.yaml").write_text("# nothing yet\n")
    with pytest.raises(SuiteError) as err:
        load_suite(write(tmp_path, GOOD + "include: [empty.yaml]\n"))
    assert str(err.value) == (
        f"{tmp_path / 'empty.yaml'} is empty: an included file holds suite keys to merge over "
        "the suite (ppo:, overrides:, …); fill it or drop it from include"
    )


def test_a_whole_float_is_still_the_integer_it_reads_as(tmp_path):
    from robench._typing import MAX_INTEGER, coerce

    assert coerce("n", int, 8.0) == 8 and type(coerce("n", int, 8.0)) is int
    assert coerce("n", int, float(MAX_INTEGER)) == MAX_INTEGER
    with pytest.raises(ValueError, match=r"^n: must be an integer of at most 2\*\*53, got 1e\+16"):
        coerce("n", int, 1.0e16)
    whole = load_suite(write(tmp_path, GOOD.replace("epsilon: 0.2", "episodes_per_round: 8.0")))
    exact = load_suite(write(tmp_path, GOOD.replace("epsilon: 0.2", "episodes_per_round: 8"), "8"))
    assert [t.id for t in whole.trials] == [t.id for t in exact.trials]


def test_docs_list_every_ppo_setting():
    """docs/suites.md names every PPOConfig field, so a new setting cannot go undocumented."""
    import dataclasses

    from robench.ppo.config import PPOConfig

    text = (Path(__file__).resolve().parent.parent / "docs" / "suites.md").read_text()
    missing = [f.name for f in dataclasses.fields(PPOConfig) if f"`{f.name}`" not in text]
    assert not missing, f"docs/suites.md does not list the PPO settings {missing}"


GRAMMAR_SLIPS = [
    r"\(s\)",  # "trial(s)": say "1 trial" or "3 trials"
    r"\b\d+-th\b",  # "2-th power": a perfect square, cube, 4th power
    r"\b(?<![.,])1 (trials|episodes|environments|seeds|blocks|tasks|methods|workers|steps)\b",
    r"\b([02-9]|\d\d+) (trial|episode|environment|seed|block|task|method|worker|step)\b(?! \w+s\b)",
]


@pytest.mark.parametrize(
    "text", [t for t, *_ in MALFORMED + HOSTILE] + [t for t, _ in EXACT], ids=lambda t: t[-40:]
)
def test_every_message_of_the_bad_input_corpus_reads_right(tmp_path, text):
    import re

    path = write(tmp_path, text)
    result = CliRunner().invoke(app, ["check", str(path)])
    message = result.output.replace(str(path), "SUITE")
    for slip in GRAMMAR_SLIPS:
        assert not re.search(slip, message), f"{slip!r} in {message!r}"


@pytest.mark.parametrize(
    "suite",
    sorted((Path(__file__).resolve().parent.parent / "suites").glob("*.yaml")),
    ids=lambda p: p.name,
)
def test_what_check_says_of_every_shipped_suite_reads_right(suite):
    """The plan of each shipped suite (what each method does per iteration, the test sets and
    the held-out curve) makes none of the grammar slips."""
    import re

    result = CliRunner().invoke(app, ["check", str(suite), "--no-trials", "--no-plugins"])
    assert result.exit_code == 0, result.output
    for slip in GRAMMAR_SLIPS:
        assert not re.search(slip, result.output), f"{slip!r} in {result.output!r}"
