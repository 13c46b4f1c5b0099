"""The primitives every view of a report draws with: a Markdown table, a rich table fitted to
the console's width, matplotlib loaded late. They sit below every view module, so that a
topic's views (``render``, ``claims_render``, ``plots``, ``learning_curves``) share them
without importing each other."""

from __future__ import annotations

__all__ = ["md_table", "print_fitted", "pyplot"]


def md_table(header: list[str], body: list[list[str]]) -> str:
    """A Markdown table: the header row, the rule, a row per body row (``|`` escaped)."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(c.replace("|", "\\|") for c in row) + " |" for row in body]
    return "\n".join(lines)


def print_fitted(
    console,
    header: list[str],
    body: list[list[str]],
    title: str,
    *,
    keys: int = 1,
    caption: str | None = None,
    justify: list[str] | None = None,
    **table_options,
) -> None:
    """Print a table whose cells never wrap, at the console's width: as one table when it
    fits, else split into tables of as many value columns as fit, each repeating the
    ``keys`` leading columns (a wide method × task table becomes one table per few tasks).
    A value column too wide to fit beside the keys even alone (a sentence, such as a claim's
    per-task verdict) is the one that wraps, between words, so that no cell loses characters.
    ``justify``: per column, ``left`` or ``right``. The title and caption are lines of their
    own at the console's width (at the table's, they wrapped mid-phrase)."""
    from rich.table import Table

    def build(columns: list[int], wrap: bool = False) -> Table:
        table = Table(**table_options)
        for i in [*range(keys), *columns]:
            wraps = wrap and i >= keys  # "fold": a word longer than the column still shows whole
            table.add_column(
                header[i],
                no_wrap=not wraps,
                overflow="fold" if wraps else "ellipsis",
                justify=justify[i] if justify else "left",
            )
        for row in body:
            table.add_row(*[row[i] for i in [*range(keys), *columns]])
        return table

    def width(table: Table) -> int:  # its natural width, however narrow the console
        return console.measure(table, options=console.options.update(max_width=10_000)).maximum

    values = list(range(keys, len(header)))
    groups: list[list[int]] = []
    for j in values:
        if groups and width(build([*groups[-1], j])) <= console.width:
            groups[-1].append(j)
        else:
            groups.append([j])
    for n, columns in enumerate(groups):
        part = title if n == 0 else f"{title} (continued)"
        console.print(part, style="table.title", highlight=False)
        alone_too_wide = len(columns) == 1 and width(build(columns)) > console.width
        console.print(build(columns, wrap=alone_too_wide))
    if caption:
        console.print(caption, style="table.caption", highlight=False)


def pyplot():
    """matplotlib's pyplot on the Agg backend, imported when a figure is drawn (never at import)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
