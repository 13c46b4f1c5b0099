"""The numeric environment in the record: the one-line notes of ``robench run`` and
``robench report`` when a store's trials were made under another simulator, numpy or
Gymnasium (robench/environment.py), by hand on crafted provenances and on the committed store."""

from __future__ import annotations

import shutil
from pathlib import Path

from typer.testing import CliRunner

from robench import environment

ROOT = Path(__file__).resolve().parent.parent
LOCKED = {"mujoco": "4.0.1", "numpy": "2.4.6", "gymnasium": "1.4.0"}


def _prov(**versions) -> dict:
    return {"versions": {"robench": "0.1.0", **LOCKED, **versions}}


def test_differences_name_each_package_that_moved_and_skip_unrecorded_ones():
    now = {**LOCKED, "mujoco": "4.1.0"}
    assert environment.differences(LOCKED, now) == {"mujoco": ("4.0.1", "4.1.0")}
    assert environment.differences({"numpy": "2.4.6"}, now) == {}  # no mujoco recorded
    assert environment.differences(LOCKED, dict(LOCKED)) == {}


def test_the_mismatch_line_counts_the_trials_and_says_what_it_means():
    now = {**LOCKED, "mujoco": "4.1.0"}
    provs = [_prov(), _prov(), _prov(mujoco="4.1.0"), {"versions": {"robench": "0.1.0"}}]
    line = environment.mismatch_line(provs, now)
    assert line is not None and "\n" not in line
    # every finished trial counts, the one that recorded no versions too
    assert line.startswith("2 of 4 finished trials ran under mujoco 4.0.1 (installed 4.1.0)")
    assert "; 4 of 4 finished trials recorded no numeric platform" in line
    assert "stay done" in line and "round-off" in line and "bit-identical" in line
    assert "requirements/lock.txt" in line
    here = {"numeric_platform": {"id": "x86_64 numpy:X86_V3 openblas:Haswell"}}
    now_here = {**LOCKED, "platform": here["numeric_platform"]["id"]}
    assert environment.mismatch_line([{**_prov(), **here}], now_here) is None
    assert environment.mismatch_line([], now) is None


def test_the_mixed_line_names_each_set_with_its_count():
    provs = [_prov(), _prov(), _prov(mujoco="4.1.0")]
    line = environment.mixed_line(provs)
    assert line == (
        "the trials pooled here ran under 2 sets of simulator/numpy/gymnasium versions and "
        "numeric platforms (mujoco 4.0.1, numpy 2.4.6, gymnasium 1.4.0: 2; mujoco 4.1.0, "
        "numpy 2.4.6, gymnasium 1.4.0: 1); their numbers may differ in round-off"
    )
    assert environment.mixed_line([_prov(), _prov()]) is None


def test_the_reference_stores_were_made_under_the_declared_environment():
    """Every finished trial of the second edition's stores recorded the versions core v0
    stands for (the ones the lock installs)."""
    from robench.record import TrialRecord
    from robench.versions import CORE_VERSION

    for store in ("reduced-2", "reduced-budget", "reduced-round"):
        paths = sorted((ROOT / "results" / "reference" / store).glob("*/trial.json"))
        assert paths
        for p in paths:
            record = TrialRecord.read(p.parent)
            versions = record.provenance["versions"]
            recorded = {n: versions[n] for n in environment.NUMERIC_PACKAGES}
            assert recorded == environment.DECLARED[CORE_VERSION], p


def _store_copy(tmp_path: Path) -> Path:
    """The committed budget-arm store, copied (its suite file reads it as reduced-budget)."""
    results = tmp_path / "results"
    shutil.copytree(ROOT / "results" / "reference" / "reduced-budget", results / "reduced-budget")
    return results


def test_run_dry_run_under_another_simulator_says_so_in_one_line(tmp_path, monkeypatch):
    from robench.cli import app

    results = _store_copy(tmp_path)
    monkeypatch.setattr(environment, "installed", lambda: {**LOCKED, "mujoco": "4.1.0"})
    monkeypatch.setenv("COLUMNS", "200")
    done = CliRunner().invoke(
        app, ["run", str(ROOT / "suites" / "reduced-budget.yaml"), "--results", str(results),
              "--dry-run"],
    )  # fmt: skip
    assert done.exit_code == 0, done.output
    lines = [line for line in done.output.splitlines() if "mujoco 4.0.1 (installed 4.1.0)" in line]
    assert len(lines) == 1 and lines[0].startswith("warning: 10 of 10 finished trials"), done.output
    monkeypatch.setattr(environment, "installed", lambda: dict(LOCKED))
    again = CliRunner().invoke(
        app, ["run", str(ROOT / "suites" / "reduced-budget.yaml"), "--results", str(results),
              "--dry-run"],
    )  # fmt: skip
    assert "installed" not in again.output


def test_the_dry_run_says_what_made_the_done_trials(tmp_path, monkeypatch):
    """Below its table the dry run says how many are done and on which core version and set of
    numeric versions and platform, so that a study shows it ran on one (or says how many)."""
    import json

    from robench.cli import app

    results = _store_copy(tmp_path)
    monkeypatch.setenv("COLUMNS", "400")
    args = ["run", str(ROOT / "suites" / "reduced-budget.yaml"), "--results", str(results),
            "--dry-run"]  # fmt: skip
    one = CliRunner().invoke(app, args)
    assert one.exit_code == 0, one.output
    line = one.output.strip().splitlines()[-1]
    assert line == (
        "10 of 10 done, 0 to run; the done ones made by core v0, under mujoco "
        "4.0.1, numpy 2.4.6, gymnasium 1.4.0 (10 of 10 recorded no numeric "
        "platform)."
    )  # the store was made before robench recorded one
    first = sorted((results / "reduced-budget").glob("*/trial.json"))[0]
    info = json.loads(first.read_text())
    info["provenance"]["versions"]["mujoco"] = "4.1.0"
    first.write_text(json.dumps(info, indent=2, sort_keys=True) + "\n")
    two = CliRunner().invoke(app, args).output.strip().splitlines()[-1]
    assert "made by core v0, under 2 sets of versions and platforms (mujoco 4.0.1," in two, two
    assert ": 9; mujoco 4.1.0, numpy 2.4.6, gymnasium 1.4.0: 1) (10 of 10 recorded" in two, two
    shutil.rmtree(first.parent)
    fewer = CliRunner().invoke(app, args).output.strip().splitlines()[-1]
    assert fewer.startswith(
        "9 of 10 done, 1 to run; the done ones made by core v0, under mujoco 4.0.1,"
    ), fewer
    empty = CliRunner().invoke(app, [*args[:3], str(tmp_path / "none"), "--dry-run"])
    assert empty.output.strip().splitlines()[-1] == "0 of 10 done, 10 to run."


def test_report_says_when_a_store_mixes_simulator_versions(tmp_path):
    import json

    from robench.cli import app

    results = _store_copy(tmp_path)
    first = sorted((results / "reduced-budget").glob("*/trial.json"))[0]
    info = json.loads(first.read_text())
    info["provenance"]["versions"]["mujoco"] = "4.1.0"
    first.write_text(json.dumps(info, indent=2, sort_keys=True) + "\n")
    done = CliRunner().invoke(
        app, ["report", "--results", str(results), "--suite", "reduced-budget", "--format", "md"]
    )
    assert done.exit_code == 0, done.output
    assert "2 sets of simulator/numpy/gymnasium versions" in done.output
    assert "mujoco 4.0.1, numpy 2.4.6, gymnasium 1.4.0: 9; mujoco 4.1.0" in done.output
