"""The package's layers, as docs/architecture.md draws them, hold in the code.

- Arrows point down only: the trial core (``robench/*.py``, ``robench/ppo``, the method and
  task plugins) imports nothing from ``study``, ``report`` or ``cli``; ``study`` nothing from
  ``report`` or ``cli``; ``report`` nothing from ``cli``. Imports inside functions count too.
  The package's face (``robench/__init__.py``) names public functions of the core and the study
  layer lazily (``load_suite``), so it stands between the study and the report layers:
  ``import robench`` or ``from robench import make_task`` (a name of the face, not a module)
  inside the core or the study layer is an import of the face, and runs up.
- No module is over 700 lines.
- Every module of the package is named on the architecture page, and every module the page
  names exists.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "robench"
DOC = ROOT / "docs" / "architecture.md"
LAYERS = {"core": 0, "stats": 0.5, "study": 1, "report": 2, "cli": 3}
FACE = 1.5  # robench/__init__.py: above the study layer it names, below the report
MAX_LINES = 700


def _modules() -> list[Path]:
    paths = [
        *PACKAGE.rglob("*.py"),
        *(ROOT / "methods").glob("*.py"),
        *(ROOT / "tasks").glob("*.py"),
    ]
    return sorted(p for p in paths if "__pycache__" not in p.parts)


def _layer_of_module(name: str) -> int | None:
    """Layer of a dotted module name inside robench (None outside the package)."""
    parts = name.split(".")
    if parts[0] != "robench":
        return None
    return LAYERS.get(parts[1], 0) if len(parts) > 1 else FACE


def _is_module(name: str) -> bool:
    """Whether ``robench.<name>`` is a module or package of the tree (else a name of the face)."""
    return (PACKAGE / f"{name}.py").exists() or (PACKAGE / name / "__init__.py").exists()


def _layer_of_file(path: Path) -> int:
    rel = path.relative_to(ROOT).parts
    if rel[0] != "robench":
        return 0  # methods/ and tasks/ are plugins on the core
    return LAYERS.get(rel[1], 0) if len(rel) > 2 else 0


def _imports(path: Path) -> list[tuple[int, str]]:
    tree = ast.parse(path.read_text())
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module != "robench":
                out.append((node.lineno, node.module))
                continue
            # from robench import metrics: robench.metrics; from robench import make_task: the face
            for a in node.names:
                out.append((node.lineno, f"robench.{a.name}" if _is_module(a.name) else "robench"))
    return out


def test_imports_point_down_only():
    wrong = []
    for path in _modules():
        if path == PACKAGE / "__init__.py":
            continue
        own = _layer_of_file(path)
        for line, name in _imports(path):
            layer = _layer_of_module(name)
            if layer is not None and layer > own:
                wrong.append(f"{path.relative_to(ROOT)}:{line} imports {name}")
    assert not wrong, "imports that run up a layer: " + "; ".join(wrong)


def test_the_face_counts_as_an_import_of_its_own():
    """``from robench import X`` is the module ``robench.X`` where one exists, else the face."""
    assert _layer_of_module("robench") == FACE
    assert _is_module("metrics") and _is_module("ppo") and not _is_module("make_task")


def test_the_source_hash_covers_every_module_of_the_core():
    """The source hash's files are the core's modules as this test places them: none of a
    layer above, none of the core left out."""
    from robench.trial import source_files

    core = {
        str(p.relative_to(PACKAGE))
        for p in _modules()
        if p.is_relative_to(PACKAGE) and _layer_of_file(p) == 0
    }
    hashed = {
        str(path.relative_to(PACKAGE)) for _, path in source_files() if path.is_relative_to(PACKAGE)
    }
    assert hashed == core, f"left out: {sorted(core - hashed)}; not core: {sorted(hashed - core)}"


def test_no_module_is_over_700_lines():
    long = {
        str(p.relative_to(ROOT)): n
        for p in _modules()
        if (n := len(p.read_text().splitlines())) > MAX_LINES
    }
    assert not long, f"split these by job: {long}"


def test_the_architecture_page_matches_the_tree():
    text = DOC.read_text()
    named = set(re.findall(r"`((?:robench|methods|tasks)/[\w/]+\.py)`", text))
    every = {str(p.relative_to(ROOT)) for p in _modules()}
    actual = {m for m in every if not m.endswith("__init__.py")}  # faces need no row
    assert not actual - named, f"modules the page does not name: {sorted(actual - named)}"
    assert not named - every, f"modules the page names that do not exist: {sorted(named - every)}"


@pytest.mark.parametrize("name", ["make_task", "metrics", "aggregate", "testing", "load_suite"])
def test_public_api_keeps_working(name):
    import importlib

    import robench

    assert getattr(robench, name) is not None
    if name in ("metrics", "testing"):
        assert importlib.import_module(f"robench.{name}").__name__ == f"robench.{name}"
    if name == "aggregate":  # the statistics live apart from the core; the name still works
        assert robench.aggregate is importlib.import_module("robench.stats.aggregate")


def test_help_lists_the_commands_in_their_order():
    """The CLI's face imports its command modules in this order; a reordered import would
    reorder ``robench --help``."""
    from robench.cli import app

    names = [c.name for c in app.registered_commands]
    assert names == [
        "list", "train", "export", "check", "run", "report", "tensorboard", "evaluate", "tune"
    ]  # fmt: skip


def _picture_boxes() -> dict[str, set[str]]:
    """The words in each layer's box of the page's picture, by the label beside the box
    (``cli/``, ``report/``, ``study/``, ``robench/``)."""
    text = DOC.read_text()
    start = text.index("```\n") + 4
    boxes: dict[str, set[str]] = {}
    label, words = None, set()
    for line in text[start : text.index("```\n", start)].splitlines():
        left, bar, inside = line.partition("│")
        if "┌" in line:
            label, words = None, set()
        elif "└" in line and label is not None:
            boxes[label] = words
            label = None
        elif bar and left.strip():
            found = re.match(r"(\w+)/", left.strip())
            label = found.group(1) if found and label is None else label
        if bar and "┌" not in line:
            words |= set(re.findall(r"\w+", inside.split("│")[0]))
    return boxes


def test_the_picture_puts_every_module_in_its_layer():
    """Each module of the package is named in its layer's box of the picture; the plugin
    folders in the core's."""
    boxes = _picture_boxes()
    layer_box = {0: "robench", **{n: name for name, n in LAYERS.items() if name != "core"}}
    missing = []
    for path in _modules():
        if path.name.startswith("__") or not path.is_relative_to(PACKAGE):
            continue
        if path.stem not in boxes.get(layer_box[_layer_of_file(path)], set()):
            missing.append(str(path.relative_to(ROOT)))
    missing += [f"{d}/" for d in ("methods", "tasks") if d not in boxes.get("robench", set())]
    assert not missing, f"modules the picture leaves out of their layer's box: {missing}"
