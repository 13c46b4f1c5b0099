"""The ``robench`` command line. Each command parses its options, calls one library function
and renders the result with the one rich Console; no logic lives here.

The modules, one job each, named after the layer of the library they front:

- ``app``: the typer app, the consoles, the root callback (``--version``), what the commands
  share (``fail``, ``load_suite_at``, SIGTERM as Ctrl-C) and ``main``, the console script;
- ``catalogue``: ``robench list``, the registered tasks and methods;
- ``trial``: ``robench train`` and ``robench export``, one trial and its policy;
- ``evaluate``: ``robench evaluate``, policies scored after training and their worst case;
- ``study``: ``robench check`` and ``robench run``, a suite and its store;
- ``report``: ``robench report``, the tables, statistics and figures from a store;
- ``tune``: ``robench tune``, an Optuna study that writes an overlay YAML;
- ``progress``: the rich progress displays of ``train`` and ``run``.
"""

from __future__ import annotations

from robench.cli.app import app, main, one_sentence_summaries

# Each command module registers its commands on `app` when imported, so the order of these
# imports is the order of the commands in `robench --help`; isort must leave it alone.
# isort: off
from robench.cli import catalogue  # noqa: F401  list
from robench.cli import trial  # noqa: F401  train, export
from robench.cli import study  # noqa: F401  check, run
from robench.cli import report  # noqa: F401  report
from robench.cli import evaluate  # noqa: F401  evaluate
from robench.cli import tune  # noqa: F401  tune
# isort: on

one_sentence_summaries(app)

__all__ = ["app", "main"]
