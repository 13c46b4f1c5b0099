"""`robench check` says what each task's budget is known to learn, from the notes its task
declares: the note nearest the suite's budget, by the rule of :func:`learning_lines`."""

from typer.testing import CliRunner

from robench.cli import app
from robench.study.check import learning_lines
from robench.study.suite import build_suite
from robench.words import compact


def _suite(tasks, env_steps):
    return build_suite(
        {
            "name": "t",
            "tasks": tasks,
            "methods": {"dr-g": None},
            "seeds": [1],
            "budget": {"env_steps": env_steps},
        }
    )


def test_steps_are_written_as_the_iteration_table_writes_them():
    assert [compact(n) for n in (950, 12_000, 200_000, 10**7, 25_600_000)] == [
        "950",
        "12k",
        "200k",
        "10M",
        "25.6M",
    ]


def test_the_note_at_or_below_the_budget_is_chosen():
    lines = learning_lines(_suite(["half-cheetah", "humanoid", "hopper"], 10**6))
    head, cheetah, humanoid, hopper = lines
    assert "known to learn" in head
    # Half Cheetah has notes at 200k and 8M: at 1M the one below it
    assert cheetah.startswith("  half-cheetah at 1M: at 200k, 1477 ± 681")
    assert humanoid.startswith("  humanoid at 1M: at this budget, about 500–600")
    assert "stands, then falls" in humanoid
    assert hopper.startswith("  hopper at 1M: at 200k, 2207")
    (_, cheetah) = learning_lines(_suite(["half-cheetah"], 10**7))
    assert cheetah.startswith("  half-cheetah at 10M: at 8M, 7012")


def test_a_budget_below_every_note_says_so_and_a_task_without_notes_too():
    (_, hopper) = learning_lines(_suite(["hopper"], 12_000))
    assert hopper.startswith("  hopper at 12k: only measured at 200k,")
    (_, pendulum) = learning_lines(_suite(["inverted-pendulum"], 12_000))
    assert pendulum == "  inverted-pendulum at 12k: no learning check committed"


def test_each_ant_version_has_its_own_note():
    (_, v1) = learning_lines(_suite(["ant"], 10**6))
    (_, v0) = learning_lines(_suite(["ant-v0"], 10**6))
    assert "2525" in v1 and "338" in v0


def test_check_prints_the_notes_at_80_columns(tmp_path):
    suite = tmp_path / "s.yaml"
    suite.write_text(
        "name: s\ntasks: [humanoid, ant]\nmethods: {dr-g: null}\nseeds: [1]\n"
        "budget: {env_steps: 10000000}\n"
    )
    result = CliRunner().invoke(app, ["check", str(suite)])
    assert result.exit_code == 0, result.output
    text = " ".join(result.output.split())
    assert "humanoid at 10M: at 1M, about 500–600" in text
    assert "ant at 10M: at 1M, 2525 ± 1010" in text
    assert "-w 2 -w 64" in text
    assert max(map(len, result.output.splitlines())) <= 80
