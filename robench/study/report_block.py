"""The settings of ``robench report`` that a suite may carry: its ``report:`` block.

A suite YAML's ``report:`` block names the two references that normalise each task's scores
for the statistics across tasks; ``robench report --ref`` sets the same on the
command line. Parsing lives here, below both :mod:`robench.study.suite` (which checks the block when
the suite is loaded) and :mod:`robench.report` (which uses the references), so that the suite
never imports the report. Nothing here enters a trial spec: no trial id depends on it.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

from robench._typing import is_number, short
from robench.registry import did_you_mean

__all__ = [
    "BASELINE",
    "DEFAULT_REFERENCES",
    "KINDS",
    "MOST",
    "RANDOM",
    "REFERENCE_KEYS",
    "Claim",
    "RefValue",
    "References",
    "ReportError",
    "check_report_names",
    "parse_claims",
    "parse_reference_options",
    "parse_report_block",
]

BASELINE = "dr-g"  # probability of improvement is reported against DR-G
RANDOM = "random"
"""The reference ``random``: a policy acting uniformly at random, on the trial's test set."""
REFERENCE_KEYS = ("low", "high")
DEFAULT_REFERENCES = {"low": RANDOM, "high": BASELINE}

RefValue = str | float


class ReportError(ValueError):
    """A report that cannot be made: a store with nothing to report, or report settings (a
    ``report:`` block, ``--ref``) that are malformed; the message explains."""

    code = 2
    """The exit code the CLI gives it, as for every refusal of the CLI (a store with nothing
    to report, which suite, a malformed setting)."""


KINDS = ("better", "not worse", "k effect", "budget effect")
PER_TASK = ("", "each", "most", "count")
MOST = 0.5
"""``per_task: most`` holds when the per-task part holds on more than this share of the tasks
(more than half), declared before any trial of a study runs."""


@dataclass(frozen=True)
class Claim:
    """One claim of a paper, as its paper states it, tested across tasks (and per task).

    Attributes:
        name: How the claim reads in a table ("DB-UOR is best on E_1 (Table 2)").
        metric: The table metric it is about: ``E0``, ``E1``, ``E21`` (any ``E<k>`` the report
            has) or ``worst10``; ``""`` for ``kind: k effect`` (the ART of the test returns).
        methods: The methods that make the claim; each is assessed on its own.
        against: The comparators (none for ``k effect``).
        kind: ``better`` (the methods beat the comparator), ``not worse`` (within ``margin``
            of it: "close to", "no worse", "comparable"), ``k effect`` (on ``task``, for
            each consecutive pair of ``ks``, the normalised ART difference falls with the
            group index: its least-squares slope over the ``groups`` is below 0) or ``budget
            effect`` (for each method and comparator, how the normalised difference on
            ``metric`` changes from the early budget to the full one: within the same trials
            on the held-out curve, its ``early`` point against its end, and on the test sets
            against the ``early_suite`` store's trials of the same seeds).
        margin: For ``not worse``: how far below the comparator, in normalised score (1 = the
            high reference's gain over the low one), still counts as no worse.
        test_sets: The test sets it is assessed on (all of the report's when empty).
        quote: The paper's sentence, word for word.
        source: Where the sentence stands ("uor-rl.tex, the paragraph on Table 4").
        comparator: ``strongest`` (the default with several comparators): the comparator that
            ``select`` picks; or one of ``against``, fixed in advance.
        select: How ``strongest`` is picked: ``validation`` (the highest IQM across tasks of
            the held-out curve's last point on the claim's metric, data no claim is judged
            on; the test sets when a trial has no curve) or ``test`` (the highest IQM on the
            test set the claim is judged on, which favours the comparator).
        fixed: With ``comparator: strongest``, a comparator whose verdict is shown beside (so
            that a reader sees what the choice changed).
        per_task: The per-environment part: ``each`` (the paper says "in each environment":
            it holds on every task), ``most`` (on more than :data:`MOST` of the tasks),
            ``count`` (the counts only, no per-task verdict) or ``""`` (none).
        task: For ``k effect``: the task (the paper: Half Cheetah).
        ks: For ``k effect``: the preference degrees, in order (the paper: 0, 1, 5, 21).
        groups: For ``k effect``: the equal-size groups of sorted test returns (10).
        early: For ``budget effect``: the share of the budget at which the held-out curve
            gives the early point (0.125: 10⁶ of 8 × 10⁶ env steps).
        early_suite: For ``budget effect``: the suite (in the same results folder) whose
            trials of the same tasks, methods, ks and seeds ran at the early budget.
    """

    name: str
    metric: str = ""
    methods: tuple[str, ...] = ()
    against: tuple[str, ...] = ()
    kind: Literal["better", "not worse", "k effect", "budget effect"] = "better"
    margin: float = 0.0
    test_sets: tuple[str, ...] = ()
    quote: str = ""
    source: str = ""
    comparator: str = "strongest"
    select: Literal["validation", "test"] = "validation"
    fixed: str | None = None
    per_task: Literal["", "each", "most", "count"] = ""
    task: str | None = None
    ks: tuple[float, ...] = ()
    groups: int = 10
    early: float | None = None
    early_suite: str | None = None

    def __post_init__(self) -> None:
        where = f"claim {self.name!r}"
        if self.kind not in KINDS:
            raise ValueError(f"{where}: kind must be one of {', '.join(KINDS)}, got {self.kind!r}")
        if not self.methods:
            raise ValueError(f"{where}: give at least one method")
        if self.kind == "k effect":
            self._check_k_effect(where)
            return
        if self.kind == "budget effect":
            if self.early is None or not 0 < self.early < 1:
                raise ValueError(
                    f"{where}: a budget effect needs early, the share of the budget of its "
                    f"early point, between 0 and 1 (0.125 for 1/8), got {self.early!r}"
                )
            if not self.early_suite:
                raise ValueError(
                    f"{where}: a budget effect needs early_suite, the suite whose trials ran "
                    "at the early budget"
                )
            if self.margin or self.per_task or self.fixed:
                raise ValueError(f"{where}: a budget effect takes no margin, per_task or fixed")
        elif self.early is not None or self.early_suite is not None:
            raise ValueError(f"{where}: early and early_suite go with kind: budget effect")
        from robench.stats import registry

        if not registry.is_metric(self.metric):
            raise ValueError(
                f"{where}: metric must be E<k> (E0, E1, E21, …) or one of "
                f"{', '.join(n for n in registry.METRICS if not n.startswith('E'))}, got "
                f"{self.metric!r}"
            )
        if self.margin < 0:
            raise ValueError(f"{where}: margin must be >= 0, got {self.margin}")
        if not self.against:
            raise ValueError(f"{where}: give at least one comparator (against)")
        if set(self.methods) & set(self.against):
            raise ValueError(f"{where}: a method cannot be its own comparator")
        if self.comparator != "strongest" and self.comparator not in self.against:
            raise ValueError(
                f"{where}: comparator must be 'strongest' or one of against "
                f"({', '.join(self.against)}), got {self.comparator!r}"
            )
        if self.select not in ("validation", "test"):
            raise ValueError(f"{where}: select must be 'validation' or 'test', got {self.select!r}")
        if self.fixed is not None:
            if self.comparator != "strongest":
                raise ValueError(f"{where}: fixed goes with comparator: strongest")
            if self.fixed not in self.against:
                raise ValueError(f"{where}: fixed must be one of against, got {self.fixed!r}")
        if self.per_task not in PER_TASK:
            raise ValueError(
                f"{where}: per_task must be each, most or count, got {self.per_task!r}"
            )

    def _check_k_effect(self, where: str) -> None:
        if self.metric or self.against or self.margin:
            raise ValueError(f"{where}: a k effect takes no metric, against or margin")
        if not self.task:
            raise ValueError(f"{where}: a k effect needs the task it is measured on (task)")
        if len(self.ks) < 2 or list(self.ks) != sorted(set(self.ks)):
            raise ValueError(f"{where}: ks must be two or more increasing k, got {list(self.ks)}")
        if not self.groups >= 2:
            raise ValueError(f"{where}: groups must be >= 2, got {self.groups}")

    @property
    def rivals(self) -> tuple[str, ...]:
        """The comparators it is assessed against: the fixed one, or all of ``against`` (the
        strongest is picked among them)."""
        return self.against if self.comparator == "strongest" else (self.comparator,)


@dataclass(frozen=True)
class References:
    """The two fixed references that normalise each task's scores to ``(x − low) / (high −
    low)``. A reference is ``random`` (a uniform-random policy's score on the task's test set,
    measured once and cached), a method name (that method's mean over seeds in this report, on
    the same task, test set and metric) or a number (the same for every test set and metric).
    None: not given (the defaults are ``random`` and ``dr-g``)."""

    low: RefValue | None = None
    """Score mapped to 0 on every task."""
    high: RefValue | None = None
    """Score mapped to 1 on every task."""
    tasks: dict[str, dict[str, RefValue]] = field(default_factory=dict)
    """Per task: ``{"low": …, "high": …}``, over ``low`` and ``high``."""
    claims: tuple[Claim, ...] = ()
    """The ``report.claims`` of the same block (not references: they travel with them because
    both come from the suite's ``report:`` block and shape only the statistics across tasks)."""

    def over(self, base: References) -> References:
        """These references where given, ``base``'s elsewhere (the CLI's over the suite's)."""
        tasks = {t: dict(v) for t, v in base.tasks.items()}
        for task, values in self.tasks.items():
            tasks.setdefault(task, {}).update(values)
        return References(
            self.low if self.low is not None else base.low,
            self.high if self.high is not None else base.high,
            tasks,
            self.claims or base.claims,
        )

    def for_task(self, task: str) -> dict[str, RefValue]:
        """``{"low": …, "high": …}`` of one task, defaults filled in."""
        out = {k: v for k, v in DEFAULT_REFERENCES.items()}
        out.update({k: v for k, v in (("low", self.low), ("high", self.high)) if v is not None})
        out.update(self.tasks.get(task, {}))
        return out


CLAIM_KEYS = (
    "name",
    "metric",
    "methods",
    "against",
    "kind",
    "margin",
    "test_sets",
    "quote",
    "source",
    "comparator",
    "select",
    "fixed",
    "per_task",
    "task",
    "ks",
    "groups",
    "early",
    "early_suite",
)


def parse_claims(data: Any, where: str = "report.claims") -> tuple[Claim, ...]:
    """A ``report.claims`` list: the claims ``robench report`` tests across tasks
    (:mod:`robench.report.claims`).

    ```yaml
    report:
      claims:
        - {name: best on E_1, metric: E1, methods: [db-uor, df-uor],
           against: [dr-u, dr-g, epopt, mrpo]}
        - {name: competitive on E_0, metric: E0, methods: [db-uor], against: [dr-g],
           kind: not worse, margin: 0.1}
    ```

    Raises:
        ReportError: (code 2) naming the entry, e.g. ``report.claims[1].kind: …``.
    """
    if data is None:
        return ()
    if not isinstance(data, list):
        raise ReportError(f"{where}: must be a list of claims, got {short(data)}")
    out = []
    for i, entry in enumerate(data):
        w = f"{where}[{i}]"
        entry = _keys(entry, CLAIM_KEYS, w)
        required = ("name", "methods", "task", "ks")
        if entry.get("kind") != "k effect":
            required = ("name", "metric", "methods", "against")
        missing = [k for k in required if k not in entry]
        if missing:
            raise ReportError(f"{w}: give {', '.join(missing)}")
        values = dict(entry)
        for key in ("methods", "against", "test_sets"):
            v = values.get(key, [])
            v = [v] if isinstance(v, str) else v
            if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
                raise ReportError(f"{w}.{key}: must be a list of names, got {short(v)}")
            values[key] = tuple(v)
        for key in ("name", "metric", "quote", "source", "comparator", "task", "fixed",
                    "early_suite"):  # fmt: skip
            v = values.get(key)
            if v is not None and not isinstance(v, str):
                raise ReportError(f"{w}.{key}: must be text, got {short(v)}")
        ks = values.get("ks", [])
        if not isinstance(ks, list) or not all(_is_number(k) and k >= 0 for k in ks):
            raise ReportError(f"{w}.ks: must be a list of numbers >= 0, got {short(ks)}")
        values["ks"] = tuple(float(k) for k in ks)
        groups = values.get("groups", 10)
        if not _is_number(groups) or groups != int(groups):
            raise ReportError(f"{w}.groups: must be a whole number, got {short(groups)}")
        values["groups"] = int(groups)
        margin = values.get("margin", 0.0)
        if not _is_number(margin):
            raise ReportError(f"{w}.margin: must be a number, got {short(margin)}")
        values["margin"] = float(margin)
        early = values.get("early")
        if early is not None and not _is_number(early):
            raise ReportError(f"{w}.early: must be a number, got {short(early)}")
        values["early"] = None if early is None else float(early)
        values["metric"] = values.get("metric") or ""
        values["per_task"] = values.get("per_task") or ""
        try:
            out.append(Claim(**values))
        except (TypeError, ValueError) as exc:
            raise ReportError(f"{w}: {exc}") from None
    return tuple(out)


def _is_number(value: Any) -> bool:
    return is_number(value) and math.isfinite(value)


def _reference_value(value: Any, where: str) -> RefValue:
    """A reference as written (YAML value or CLI text): a finite number, or a name."""
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise ReportError(
            f"{where}: must be 'random', a method name or a number, got {short(value)}"
        )
    if isinstance(value, str):
        text = value.strip()
        try:
            value = float(text)
        except ValueError:
            if not re.fullmatch(r"[A-Za-z][A-Za-z0-9_.-]*", text):
                raise ReportError(
                    f"{where}: must be 'random', a method name or a number, got {short(value)}",
                ) from None
            return text
    value = float(value)
    if not math.isfinite(value):
        raise ReportError(f"{where}: must be a finite number, got {value}")
    return value


def check_reference_pair(refs: dict[str, RefValue], where: str) -> None:
    low, high = refs.get("low"), refs.get("high")
    if low is None or high is None:
        return
    if low == high:
        raise ReportError(
            f"{where}: the low and high references are the same ({low!r}), so every normalised "
            "score would divide by zero; choose two different references",
        )
    if isinstance(low, float) and isinstance(high, float) and high < low:
        raise ReportError(
            f"{where}: the high reference ({high:g}) must be above the low one ({low:g})"
        )


def _keys(data: Any, allowed: tuple[str, ...], where: str) -> dict:
    if not isinstance(data, dict):
        raise ReportError(
            f"{where}: must be a mapping with keys {', '.join(allowed)}, got {short(data)}"
        )
    for key in data:
        if key not in allowed:
            raise ReportError(f"{where}: unknown key {short(key)}{did_you_mean(str(key), allowed)}")
    return data


def parse_report_block(data: Any, where: str = "report") -> References:
    """A suite's ``report:`` block: the references that normalise the aggregate statistics,
    with its ``claims`` list (:func:`parse_claims`) in ``References.claims``.

    ```yaml
    report:
      references:
        low: random              # default: random
        high: dr-g               # default: dr-g
        tasks:
          reacher: {low: -45.0}  # one task's own (a number, 'random' or a method)
    ```

    Raises:
        ReportError: (code 2) one line naming the YAML path, e.g.
            ``report.references.hihg: unknown key 'hihg'; did you mean 'high'?``.
    """
    if data is None:
        return References()
    block = _keys(data, ("references", "claims"), where)
    claims = parse_claims(block.get("claims"), f"{where}.claims")
    refs = block.get("references")
    if refs is None:
        return References(claims=claims)
    where = f"{where}.references"
    refs = _keys(refs, ("low", "high", "tasks"), where)
    values = {
        k: _reference_value(refs[k], f"{where}.{k}")
        for k in REFERENCE_KEYS
        if refs.get(k) is not None
    }
    check_reference_pair(values, where)
    tasks: dict[str, dict[str, RefValue]] = {}
    per_task = refs.get("tasks") or {}
    if not isinstance(per_task, dict):
        raise ReportError(
            f"{where}.tasks: must map task names to {{low: …, high: …}}, got {short(per_task)}",
        )
    for task, entry in per_task.items():
        w = f"{where}.tasks.{task}"
        entry = _keys(entry, REFERENCE_KEYS, w)
        tasks[str(task)] = {k: _reference_value(v, f"{w}.{k}") for k, v in entry.items()}
        check_reference_pair({**values, **tasks[str(task)]}, w)
    return References(values.get("low"), values.get("high"), tasks, claims)


def parse_reference_options(texts: Sequence[str]) -> References:
    """The report's ``--ref`` options: comma-separated ``[TASK:]low|high=VALUE`` items, e.g.
    ``low=random,high=dr-g`` or ``hopper:low=-20``; a later item wins.

    Raises:
        ReportError: (code 2) naming the item and what is allowed.
    """
    low = high = None
    tasks: dict[str, dict[str, RefValue]] = {}
    for text in texts:
        for item in text.split(","):
            item = item.strip()
            key, sep, value = item.partition("=")
            task, colon, key = key.strip().rpartition(":")
            where = f"--ref {item}"
            if not sep or not value.strip() or key not in REFERENCE_KEYS or (colon and not task):
                raise ReportError(
                    f"--ref: expected [TASK:]low=VALUE or [TASK:]high=VALUE (VALUE: random, a "
                    f"method name or a number), got {item!r}"
                    + (
                        did_you_mean(key, REFERENCE_KEYS)
                        if sep and key not in REFERENCE_KEYS
                        else ""
                    ),
                )
            ref = _reference_value(value, where)
            if task:
                tasks.setdefault(task.strip(), {})[key] = ref
            elif key == "low":
                low = ref
            else:
                high = ref
    refs = References(low, high, tasks)
    check_reference_pair({"low": low, "high": high}, "--ref")
    for task in tasks:
        check_reference_pair(refs.for_task(task) | tasks[task], f"--ref {task}")
    return refs


def check_report_names(refs: References, tasks: list[str], methods: list[str]) -> None:
    """Every task and method a suite's ``report:`` block names must be one of the suite's.

    Raises:
        ReportError: one line naming the field, the name and the close ones.
    """
    where = "report.references"
    for task in refs.tasks:
        if task not in tasks:
            raise ReportError(
                f"{where}.tasks: {task!r} is not one of the suite's tasks"
                f"{did_you_mean(task, tasks)}"
            )
    named = [(f"{where}.{k}", v) for k, v in (("low", refs.low), ("high", refs.high))]
    named += [(f"{where}.tasks.{t}.{k}", v) for t, p in refs.tasks.items() for k, v in p.items()]
    for key, value in named:
        if isinstance(value, str) and value != RANDOM and value not in methods:
            raise ReportError(
                f"{key}: {value!r} is neither 'random' nor one of the suite's methods"
                f"{did_you_mean(value, [RANDOM, *methods])}"
            )
    for i, claim in enumerate(refs.claims):
        named = [(key, name) for key in ("methods", "against") for name in getattr(claim, key)]
        named += [("fixed", claim.fixed)] if claim.fixed else []
        named += [("comparator", claim.comparator)] if claim.comparator != "strongest" else []
        for key, name in named:
            if name not in methods:
                raise ReportError(
                    f"report.claims[{i}].{key}: {name!r} is not one of the suite's methods"
                    f"{did_you_mean(name, methods)}"
                )
        if claim.task is not None and claim.task not in tasks:
            raise ReportError(
                f"report.claims[{i}].task: {claim.task!r} is not one of the suite's tasks"
                f"{did_you_mean(claim.task, tasks)}"
            )
