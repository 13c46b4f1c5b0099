"""Shared pytest options."""

from __future__ import annotations

# First, before any test module or plugin imports numpy: robench pins the numeric kernels
# (robench/numeric.py), so the golden digests are the same bits on every x86-64-v3 CPU.
import robench  # noqa: F401


def pytest_addoption(parser) -> None:
    parser.addoption(
        "--write-golden",
        action="store_true",
        default=False,
        help="Write the golden outputs of the current versions (tests/test_golden.py) instead "
        "of comparing with them; only after a deliberate version bump.",
    )
