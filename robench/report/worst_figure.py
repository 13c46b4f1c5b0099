"""The worst case over the box as a figure: a policy's return on the mesh over a
two-parameter task's box, the mesh's worst point and the search's (``robench evaluate
--figure``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from robench.report.formats import pyplot

__all__ = ["worst_case_figure"]

DPI = 110


def worst_case_figure(result: dict, out: str | Path) -> Path:
    """Draw one :func:`robench.study.scoring.evaluate_policy` result with a mesh; returns the path.

    Raises:
        ValueError: the task has not two parameters, or the result has no mesh.
    """
    from robench.api import make_task

    mesh = result.get("worst", {}).get("mesh")
    if not mesh or "candidates" not in mesh:
        raise ValueError("the result has no mesh (evaluate with --mesh N)")
    space = make_task(result["task"]).space
    if space.dim != 2:
        raise ValueError(f"a figure over the box needs a two-parameter task, not {space.dim}")
    p0, p1 = space.params
    frame = pd.DataFrame(mesh["candidates"])
    x, y = np.unique(frame[p0.name]), np.unique(frame[p1.name])
    values = frame.pivot_table(index=p1.name, columns=p0.name, values="value").to_numpy()
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5.6, 4.8), dpi=DPI, layout="constrained")
    image = ax.pcolormesh(x, y, values, shading="nearest", cmap="viridis")
    ax.plot(*[mesh["params"][p.name] for p in (p0, p1)], "X", color="white", mec="black", ms=12,
            label=f"mesh worst: {mesh['fresh_mean']:.0f} on fresh episodes")  # fmt: skip
    search = result["worst"].get("search")
    if search:
        ax.plot(*[search["params"][p.name] for p in (p0, p1)], "*", color="#d62728", ms=15,
                mec="white", label=f"search worst: {search['fresh_mean']:.0f} "
                f"({search['found_by']})")  # fmt: skip
    ax.set_xlabel(p0.label)
    ax.set_ylabel(p1.label)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), fontsize=9, frameon=False)
    fig.colorbar(image, ax=ax, label="return on the mesh (common episodes)", location="bottom",
                 shrink=0.8, aspect=40, pad=0.02)  # fmt: skip
    who = Path(result["source"]).name if "trial_id" not in result else (
        f"{result['method']}, seed {result['seed']}")  # fmt: skip
    ax.set_title(f"{result['task']}: return over the box ({who})", fontsize=10)
    out = Path(out)
    fig.savefig(out)
    plt.close(fig)
    return out
