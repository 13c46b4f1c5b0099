"""Training state at an iteration boundary, and its file format.

Between iterations every episode is complete, so no simulator state is in flight: a trial's
whole training state is the network, the optimiser's moments, the observation and reward
statistics, the six random generators of :func:`robench.ppo.trainer.train`, the method's own
state (:meth:`robench.method.Method.state_dict`), the counters and the curve rows so far. A
trial restored from it continues exactly as the uninterrupted trial would have (tested for
every method, bit for bit).

The file is a compressed ``.npz`` of arrays plus one JSON document, stored as its UTF-8
bytes: no pickle, so a damaged or foreign file can be refused, never executed. Studies commit
their checkpoints as they run, so the size is paid on every commit: the JSON (the curve rows
so far, most of the file) stored as a numpy string costs four bytes a character and does not
compress, while UTF-8 bytes in a deflated archive cost a fraction of one. A file written the
older way (uncompressed, the JSON as a numpy string) loads the same.

A checkpoint names the trial id and the source hash (:func:`robench.trial.source_hash`) of
the code that wrote it; :func:`loads` refuses any other: a checkpoint costs minutes, so
resuming under other bytes is not worth the risk, while a finished result is judged by its
declared versions (:mod:`robench.versions`).
"""

from __future__ import annotations

import io
import json
from typing import Any

import numpy as np

__all__ = ["FORMAT", "CheckpointError", "dumps", "loads"]

FORMAT = "robench-checkpoint-1"


class CheckpointError(ValueError):
    """A checkpoint that cannot be resumed; the message says why."""


def dumps(state: dict[str, Any]) -> bytes:
    """Serialise a state of :func:`robench.ppo.trainer.train` (``arrays`` + JSON ``meta``)."""
    arrays = {k: np.asarray(v) for k, v in state["arrays"].items() if v is not None}
    buf = io.BytesIO()
    meta = json.dumps({"format": FORMAT, **state["meta"]}).encode()
    np.savez_compressed(buf, meta=np.frombuffer(meta, dtype=np.uint8), **arrays)
    return buf.getvalue()


def _meta(stored: np.ndarray) -> object:
    """The JSON document of a checkpoint: UTF-8 bytes, or a numpy string (the older files)."""
    if stored.dtype == np.uint8:
        return json.loads(stored.tobytes().decode())
    return json.loads(str(stored))


def loads(data: bytes, trial_id: str | None = None, source_hash: str | None = None) -> dict:
    """The state in ``data``; raises :class:`CheckpointError` when it is not a checkpoint,
    or belongs to another trial or to other code."""
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as z:
            meta = _meta(z["meta"])
            arrays = {k: z[k].copy() for k in z.files if k != "meta"}
    except Exception as exc:  # a zip, npy or JSON error: all mean "not a checkpoint"
        raise CheckpointError(f"not a robench checkpoint ({type(exc).__name__})") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise CheckpointError("not a robench checkpoint (unknown format)")
    if trial_id is not None and meta.get("trial_id") != trial_id:
        raise CheckpointError(f"written for trial {meta.get('trial_id')}, not {trial_id}")
    if source_hash is not None and meta.get("source_hash") != source_hash:
        raise CheckpointError(
            f"written by other robench source ({meta.get('source_hash')}, now {source_hash})"
        )
    if "flat" not in arrays:  # the optimiser's own state is checked where it loads
        raise CheckpointError("not a robench checkpoint (no flat)")
    return {"meta": meta, "arrays": arrays}
