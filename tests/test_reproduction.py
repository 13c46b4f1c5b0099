"""docs/REPRODUCTION.md (the fourth edition) and docs/reproduction-first-edition.md (the
first, a record) state exactly what the committed stores report, the page's template types no
figure of its own, and the second edition stays as a record."""

import re
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))

import first_edition as first  # noqa: E402
import update_reproduction as up  # noqa: E402

from robench.report import build_report  # noqa: E402
from robench.report.files import write_report_files  # noqa: E402

# Settings the template may name in its prose (the suites' own values), not measurements.
SETTING_LITERALS = {"0.1", "0.99"}


def test_committed_stores_exist():
    for store in (up.STORE, first.FIRST_STORE):
        assert (store / "suite.json").exists(), f"{store} is not committed"
        assert list(store.glob("*/DONE")), f"no finished trial in {store}"


def test_the_first_run_still_reports():
    """The mini run stays in the repository as a record, and its report still builds."""
    report = build_report(up.MINI_STORE, aggregate=False)
    assert len(report.planned) == 90 and (report.planned.status == "done").all()


def test_the_page_is_what_its_stores_say():
    expected = up.render(up.facts())
    assert up.DOC.read_text() == expected, (
        "docs/REPRODUCTION.md differs from the stores: run python benchmarks/update_reproduction.py"
    )


def prose(template: str) -> str:
    """The template without its placeholders, code and comments: what a person typed."""
    text = re.sub(r"<!--.*?-->", " ", template, flags=re.S)
    text = re.sub(r"```.*?```", " ", text, flags=re.S)
    text = re.sub(r"`[^`]*`", " ", text)
    return up.PLACEHOLDER.sub(" ", text)


def typed_figures(template: str) -> set[str]:
    """The decimal and thousands figures of a template's prose, besides the settings."""
    text = prose(template)
    found = set(re.findall(r"(?<![\w.])[−-]?\d+\.\d+", text)) - SETTING_LITERALS
    return found | set(re.findall(r"\d{1,3}(?:,\d{3})+", text))


def test_the_template_types_no_measured_figure():
    """Every measured number of the page is generated: the template's prose holds no decimal
    figure (and no thousands) besides the suites' settings."""
    found = typed_figures(up.TEMPLATE.read_text())
    assert not found, f"figures typed into the template: {sorted(found)}"


@pytest.mark.parametrize("typed", ["DR-G reached 1,476 here", "an IQM of 0.87", "−4.83 on Reacher"])
def test_the_template_check_catches_a_typed_figure(typed):
    assert typed_figures(up.TEMPLATE.read_text() + "\n" + typed)


def test_every_placeholder_is_filled_and_an_unknown_one_is_an_error():
    with pytest.raises(KeyError, match="nope"):
        up.render({}, template="a {{ nope }} b")
    assert up.render({"x": "1"}, template="a {{x}} b") == "a 1 b"


def test_the_first_edition_record_matches_its_store():
    text = first.FIRST_DOC.read_text()
    for begin, end, block in (
        (first.BEGIN, first.END, first.tables_block()),
        (first.ERRATA_BEGIN, first.ERRATA_END, first.errata_block()),
    ):
        m = re.search(re.escape(begin) + r"\n(.*?)\n" + re.escape(end), text, re.S)
        assert m, f"{first.FIRST_DOC.name} lost its markers {begin}"
        assert m.group(1).strip() == block.strip(), (
            f"{first.FIRST_DOC.name} differs from its store: "
            "run python benchmarks/update_reproduction.py"
        )


def test_the_corrections_restate_the_first_store_by_hand():
    """The figures the review found, recomputed here from the store's curve files."""
    v = first.errata_values()
    assert v["kept_min"] == v["kept_max"] == 1.0  # DB-UOR at k = 21 kept every episode
    assert 0.13 <= v["ess_min"] <= v["ess_max"] <= 0.16  # what the page called "kept"
    assert v["warmup_end"] == 300  # 30% of 1000 iterations
    assert round(v["warmup_last100"], 1) == -7.1 and round(v["next50"], 1) == -12.6
    assert v["mrpo_lo"] < v["drg_hi"]  # MRPO's interval overlaps DR-G's
    assert v["mrpo_lead_hc"] > 0 > v["mrpo_lead_reacher"]


def test_the_second_store_reports_with_paper(tmp_path):
    report = build_report(up.STORE)
    names = {p.name for p in write_report_files(report, tmp_path, with_paper=True)}
    assert "report.md" in names
    done = report.planned[report.planned.status == "done"]
    for task in done["task"].unique():
        assert f"curves-{task}.png" in names and f"validation-{task}.png" in names, task
    # the suite's report.claims: its rows, its per-task rows and its forest plot
    assert {"claims.csv", "claims-per-task.csv", "claims.png"} <= names
    claims = pd.read_csv(tmp_path / "claims.csv")
    want = report.claims.reset_index(drop=True)
    assert list(claims.columns) == list(want.columns) and len(claims) == len(want) > 0
    for column in want.columns:
        got = claims[column]
        if want[column].dtype.kind == "f":
            np.testing.assert_array_equal(got.to_numpy(float), want[column].to_numpy(float))
        else:  # an empty text reads back as NaN
            assert list(got.fillna("").astype(str)) == list(want[column].astype(str)), column
    assert (claims.threshold[claims.kind == "not worse"] < 0).all()
    assert (claims.threshold[claims.kind != "not worse"] == 0).all()
    per_task = pd.read_csv(tmp_path / "claims-per-task.csv")
    assert len(per_task) == len(report.claims.attrs["per_task"]) > 0
    assert "![claims](claims.png)" in (tmp_path / "report.md").read_text()


def test_the_budget_arm_block_reads_a_store_with_curves(tmp_path):
    """The budget arm's block on the second edition's store (it has Half Cheetah, DR-G and
    both UOR methods with held-out curves), so that its code runs before the arm's trials
    exist: one row per method and k, DR-G's gap to each, and both figures."""
    report = build_report(up.STORE, tasks=["half-cheetah"])
    text, facts = up.budget_block(report, tmp_path)
    if not (report.planned.status == "done").any():
        assert "No trial" in text
        return
    assert "#### E_1, held-out, Half Cheetah" in text
    assert "| DR-G |" in text and "DR-G minus it" in text
    assert "| DB-UOR k=21 |" in text or "| DB-UOR k=1 |" in text
    assert int(facts["budget_done"]) >= 1
    assert all((tmp_path / name).exists() for name in up.BUDGET_FIGURES)


def test_the_second_editions_budget_comes_from_its_suite():
    assert up.second_edition_steps("half-cheetah") == 1e6
    with pytest.raises(ValueError, match="iterations"):
        up.second_edition_steps("reacher")


def test_the_own_target_block_reads_the_tail_metrics_of_both_k_from_the_trials():
    """One cell recomputed from eval.csv by hand (the worst 10% of a seed's 100 in-range
    returns, then the mean over seeds), and the count of the sentence from the table's rows."""
    import json

    import numpy as np
    import pandas as pd

    from robench import metrics

    report = build_report(up.STORE, tasks=["hopper"])
    text, facts = up.own_target_block(report)
    by_k: dict[float, list[float]] = {1.0: [], 21.0: []}
    for done in up.STORE.glob("*/DONE"):
        spec = json.loads((done.parent / "trial.json").read_text())["spec"]
        k = spec["method_config"].get("k")
        if spec["method"] == "db-uor" and spec["task"].startswith("hopper") and k in by_k:
            frame = pd.read_csv(done.parent / "eval.csv")
            returns = frame[frame.test_set == "in-range"]["return"].to_numpy()
            by_k[k].append(metrics.worst_fraction(returns, 0.1))
    assert by_k[1.0] and by_k[21.0]  # the second edition's store is complete
    cell = f"{up.num(np.mean(by_k[1.0]))} → {up.num(np.mean(by_k[21.0]))}"
    in_range = text.split("#### out-of-range")[0]
    row = next(line for line in in_range.splitlines() if line.startswith("| Hopper | DB-UOR |"))
    assert row.rstrip(" |").endswith(cell)
    rows = [line for line in in_range.splitlines() if line.startswith("| Hopper |")]

    def higher(line: str, col: int) -> bool:
        low, high = (float(x.replace("−", "-")) for x in line.split("|")[col].split("→"))
        return high > low

    assert facts["k21_pairs_in"] == str(len(rows))
    assert facts["k21_wins_worst10_in"] == str(sum(higher(r, 4) for r in rows))
    assert facts["k21_wins_e21_in"] == str(sum(higher(r, 3) for r in rows))


def test_the_second_edition_is_a_record_whose_figures_resolve():
    doc = ROOT / "docs" / "reproduction-second-edition.md"
    text = doc.read_text()
    assert text.startswith("# A reduced reproduction of UOR-RL on one machine: the second edition")
    links = re.findall(r"\]\((reproduction-second/[^)]+\.png)\)", text)
    assert links and all((ROOT / "docs" / link).exists() for link in links)
    assert "](reproduction/" not in text  # no link into the current page's figures


def test_an_arms_test_set_cell_is_the_mean_and_std_of_its_seeds():
    """A cell of the budget arm's test-set table by hand: DR-G's in-range worst 10%, mean ±
    sample std over its seeds' trial.json summaries."""
    import json

    import arms
    import numpy as np

    values = []
    for path in sorted(up.BUDGET_STORE.glob("*/trial.json")):
        info = json.loads(path.read_text())
        if info["spec"]["method"] == "dr-g":
            values.append(info["test_sets"]["in-range"]["worst10"])
    v = np.array(values)
    want = f"{arms.num(v.mean())} ± {arms.num(v.std(ddof=1))}"
    text = arms.test_set_block(build_report(up.BUDGET_STORE), "half-cheetah")
    in_range = text.split("#### out-of-range")[0]
    (row,) = [line for line in in_range.splitlines() if line.startswith("| DR-G |")]
    assert row.split(" | ")[4] == want


def test_the_round_block_counts_k21_against_k1_and_words_what_the_counts_say():
    """The round-size block on the main store against itself (the same trials at both
    "round sizes"): the counts match, so the sentence says "as often as"."""
    import arms

    report = build_report(up.STORE, tasks=["half-cheetah"])
    text, facts = arms.round_block(report, report)
    assert "#### k = 21 against k = 1, in-range" in text
    assert facts["round_wins_e21_100"] == facts["round_wins_e21_16"]
    assert "did not move k = 21 toward its own target" in facts["round_sentence"]
    no_ess = {"100": {}, "16": {}}
    wins = {"100": {"E21": 3, "worst10": 2}, "16": {"E21": 0, "worst10": 1}}
    gaps = {"100": -0.1, "16": -0.3}
    assert "moved k = 21 toward" in arms.round_sentence(wins, 4, gaps, no_ess)
    none = {"100": {"E21": 0, "worst10": 0}, "16": {"E21": 0, "worst10": 0}}
    narrowed = arms.round_sentence(none, 2, gaps, no_ess)
    assert "narrowed k = 21's shortfall" in narrowed and "−10% at 100 episodes" in narrowed


def test_the_rule_selection_is_disclosed_with_its_training_curve_check():
    import arms

    table, facts = arms.selection_block(up.STORE)
    assert int(facts["selection_same"]) <= int(facts["selection_trials"])
    assert "| DB-UOR |" in table and "| DF-UOR |" in table
    assert facts["selection_agree"].startswith(("picks the same rule", "picks another rule"))


def test_a_task_whose_trials_are_all_done_is_shown_before_the_study():
    """The eight-times-budget study's interim look: a task counts as finished only when every
    one of its planned trials is done (a failed or missing one keeps it back)."""
    from types import SimpleNamespace

    import eight_x

    planned = pd.DataFrame({"task": ["half-cheetah"] * 2 + ["hopper"] * 2,
                            "status": ["done", "done", "done", "running"]})  # fmt: skip
    report = SimpleNamespace(planned=planned, tasks=["half-cheetah", "hopper"])
    assert eight_x.finished_tasks(report) == ["half-cheetah"]
    planned.loc[3, "status"] = "done"
    assert eight_x.finished_tasks(report) == ["half-cheetah", "hopper"]
    planned.loc[0, "status"] = "failed"
    assert eight_x.finished_tasks(report) == ["hopper"]
    text = eight_x.INTERIM.format(tasks="Hopper", its="its", those="that task")
    assert "interim" in text and "Holm" in text and "{" not in text


def test_a_worst_case_row_stays_when_another_tasks_trials_join_and_rows_keep_suite_order():
    import eight_x

    from robench.report.worst_cases import worst_case_table

    whole = worst_case_table(build_report(eight_x.EIGHT_X_STORE, aggregate=False))
    alone = worst_case_table(
        build_report(eight_x.EIGHT_X_STORE, tasks=["half-cheetah"], aggregate=False)
    )
    assert len(alone) == 12 and set(alone.task) == {"half-cheetah"}
    mine = whole[whole.task == "half-cheetah"].reset_index(drop=True)
    pd.testing.assert_frame_equal(mine, alone)  # its bootstrap draws are its own
    order = list(alone.method.drop_duplicates())
    assert order == ["dr-u", "dr-g", "db-uor", "df-uor"]  # the suite's, not the folders'
    assert list(alone.how) == ["mesh"] * 6 + ["search"] * 6


def test_the_least_bad_worst_case_says_whether_the_intervals_separate_it():
    import eight_x

    rows = pd.DataFrame([
        {"method": "dr-g", "train_k": np.nan, "fresh": 10.0, "lo": 8.0, "hi": 12.0},
        {"method": "db-uor", "train_k": 1.0, "fresh": 20.0, "lo": 15.0, "hi": 25.0},
        {"method": "df-uor", "train_k": 21.0, "fresh": 5.0, "lo": 4.0, "hi": 6.0},
    ])  # fmt: skip
    assert eight_x._least_bad(rows, "mesh") == (
        "by the mesh, DB-UOR (k = 1)'s worst case is the least bad (20), its interval clear "
        "of the next, DR-G (10)"
    )
    rows.loc[1, "lo"] = 11.0  # now inside DR-G's [8, 12]
    assert eight_x._least_bad(rows, "search").endswith(
        "least bad (20), within the interval of the next, DR-G (10)"
    )
    assert eight_x._least_bad(rows.iloc[[2]], "mesh") == (
        "by the mesh, DF-UOR (k = 21)'s worst case is the least bad (5)"
    )


def test_the_budget_answer_names_each_verdict_that_moved():
    """The eight-times-budget study's one sentence, by hand on two crafted claims tables: the
    rows they share, and each whose verdict after Holm differs between the budgets."""

    def table(verdicts):
        return pd.DataFrame(
            [
                {"claim": c, "test_set": "in-range", "method": m, "comparator": "dr-g",
                 "verdict_holm": v}
                for (c, m), v in verdicts.items()
            ]
        )  # fmt: skip

    early = table({("Table 4", "db-uor"): "contradicted", ("Table 4", "df-uor"): "contradicted",
                   ("Table 2", "db-uor"): "not supported"})  # fmt: skip
    late = table({("Table 4", "db-uor"): "inconclusive", ("Table 4", "df-uor"): "contradicted",
                  ("Table 2", "db-uor"): "not supported",
                  ("new", "db-uor"): "supported"})  # fmt: skip
    shared, changed = up.verdict_changes(late, early)
    assert shared == 3
    assert changed == ["DB-UOR against DR-G on in-range (Table 4): contradicted → inconclusive"]
    answer = up.budget_answer(late, early)
    assert answer.startswith("In 1 of the 3 verdicts after Holm the two studies share, yes:")
    assert up.budget_answer(early, early).startswith("No: all 3 verdicts")
    assert "share no comparison" in up.budget_answer(table({("x", "db-uor"): "supported"}), early)


def test_the_complete_study_is_judged_and_compared_on_the_same_tasks(tmp_path, monkeypatch):
    """The eight-times-budget section once every trial has finished, on a complete study made
    of the committed store's Half Cheetah trials alone (their plan and suite file cut to that
    task): the state says complete, every declared claim has its table, the worst case covers
    every trial, and the answer compares with the study at 10⁶ on the same task only."""
    import json
    import shutil

    import eight_x

    store = tmp_path / "budget-8x"
    store.mkdir()
    plan = json.loads((eight_x.EIGHT_X_STORE / "suite.json").read_text())
    plan["trials"] = {k: v for k, v in plan["trials"].items() if v["task"] == "half-cheetah"}
    (store / "suite.json").write_text(json.dumps(plan))
    shutil.copy(eight_x.EIGHT_X_STORE / "references.json", store)
    for tid in plan["trials"]:
        shutil.copytree(eight_x.EIGHT_X_STORE / tid, store / tid)
    suite = tmp_path / "budget-8x.yaml"
    text = eight_x.EIGHT_X_SUITE.read_text()
    assert "tasks: [half-cheetah, hopper]" in text
    suite.write_text(text.replace("tasks: [half-cheetah, hopper]", "tasks: [half-cheetah]"))
    monkeypatch.setattr(eight_x, "EIGHT_X_STORE", store)
    monkeypatch.setattr(eight_x, "EIGHT_X_SUITE", suite)
    compared, answer = [], eight_x.budget_answer

    def spy(late, early):
        compared.append(early)
        return answer(late, early)

    monkeypatch.setattr(eight_x, "budget_answer", spy)
    block, facts = eight_x.eight_x_block(None)
    assert block.startswith("Complete: 36 of 36 trials (HalfCheetah 36 of 36), on core v0 under ")
    import yaml

    declared = [c["name"] for c in yaml.safe_load(text)["report"]["claims"]]
    for name in declared:
        assert f"#### {name}\n" in block, name
    assert "Interim" not in block
    (early,) = compared
    assert set(early.n_tasks) == {1}  # the study at 10⁶ on Half Cheetah alone
    assert facts["eight_x_answer"].startswith(("In ", "No: all "))
    assert facts["eight_x_answer"].endswith(
        "judged here on HalfCheetah alone, the same tasks and seeds, its claims computed again "
        "over them with Holm over that family; its declared verdicts, over its 4 tasks, are in "
        '"The paper\'s claims, tested" above.'
    )
    assert facts["eight_x_worst"].startswith("HalfCheetah: ")
    assert "| HalfCheetah |" in facts["eight_x_worst"]


def github_slug(heading: str) -> str:
    """The anchor GitHub gives a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return text.replace(" ", "-")


def test_github_slug_by_hand():
    assert github_slug("The paper's claims, tested") == "the-papers-claims-tested"
    assert github_slug("The round-size arm: does k = 21 reach its target?") == (
        "the-round-size-arm-does-k--21-reach-its-target"
    )


def test_every_link_within_the_page_lands_on_a_heading():
    page = up.DOC.read_text()
    slugs = {github_slug(h) for h in re.findall(r"^#+ (.+)$", page, flags=re.M)}
    links = set(re.findall(r"\]\(#([^)]+)\)", page))
    assert links, "the page links none of its sections"
    assert not links - slugs, f"links to no heading: {sorted(links - slugs)}"


def test_the_fourth_edition_keeps_the_third_in_git_and_lists_its_corrections():
    """The page names the commit that holds the third edition as it last stood (that commit's
    page says so), lists the seven corrections and points to the two disclosed changes."""
    import subprocess

    text = up.TEMPLATE.read_text()
    assert "(fourth edition)" in text.splitlines()[2]
    (commit,) = re.findall(r"`git show ([0-9a-f]{7,40}):docs/REPRODUCTION.md`", text)
    third = subprocess.run(["git", "show", f"{commit}:docs/REPRODUCTION.md"], cwd=up.ROOT,
                           capture_output=True, text=True, check=True).stdout  # fmt: skip
    assert "(third edition)" in third.splitlines()[2]
    corrections = text.split("**What this edition corrects.**")[1].split("changed after")[0]
    assert re.findall(r"^(\d+)\. \*\*", corrections, flags=re.M) == [str(i) for i in range(1, 8)]
    assert "](#two-statistics-mended-after-the-results-were-seen)" in text


def _store_with(tmp_path: Path, name: str, done: int, policies: int) -> Path:
    store = tmp_path / name
    for i in range(done):
        (store / f"t{i}").mkdir(parents=True)
        (store / f"t{i}" / "DONE").touch()
        if i < policies:
            (store / f"t{i}" / "policy.npz").write_bytes(b"x")
    (store / "t-running").mkdir(parents=True)  # no DONE: not counted
    (store / "t-running" / "policy.npz").write_bytes(b"x")
    return store


def test_the_policies_sentence_counts_finished_trials_that_kept_their_policy(tmp_path):
    import eight_x

    old = _store_with(tmp_path, "old", done=3, policies=0)
    arm = _store_with(tmp_path, "arm", done=2, policies=0)
    new = _store_with(tmp_path, "new", done=4, policies=4)
    assert eight_x.kept_policies(new) == (4, 4) and eight_x.kept_policies(old) == (0, 3)
    said = eight_x.policies_sentence({"the old study": old, "its arm": arm}, {"new": new})
    assert said.startswith("The worst case over the box of the old study and its arm cannot be")
    assert "the old study 0 of 3, its arm 0 of 2" in said and "(new 4 of 4)" in said
    kept_all = eight_x.policies_sentence({"the old study": new}, {"new": new})
    assert kept_all == "Every store here keeps its policies (the old study 4 of 4, new 4 of 4)."


def test_the_eight_x_cost_is_the_finished_trials_own(tmp_path):
    """Worker-hours, env steps and rates of the study's finished trials, from their records:
    the page's figures equal the sums over trial.json by hand."""
    import json

    records = [json.loads(p.read_text()) for p in up.EIGHT_X_STORE.glob("*/trial.json")
               if (p.parent / "DONE").exists()]  # fmt: skip
    facts = up.eight_x_status(up.EIGHT_X_STORE, up.EIGHT_X_SUITE)
    hours = sum(r["train_seconds"] + r["eval_seconds"] for r in records) / 3600
    assert facts["eight_x_worker_hours"] == f"{hours:.1f}"
    steps = sum(r["env_steps"] for r in records)
    assert facts["eight_x_env_steps"] == f"{steps / 1e6:.0f} × 10⁶"
    train = sum(r["train_seconds"] for r in records)
    assert facts["eight_x_rate"] == f"{steps / train:,.0f}"
    assert up.eight_x_status(tmp_path, up.EIGHT_X_SUITE)["eight_x_rate"] == "–"  # none done
