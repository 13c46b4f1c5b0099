"""Executors: where trials run. Workers compute and return results; only the driver writes.

- ``local``: a process pool on this machine, one trial per worker, one BLAS thread each (on two
  cores, trial-level parallelism beats env-level subprocesses).
- ``ray``: the same trials as Ray tasks on a cluster (``pip install robench[ray]``); results
  travel back to the driver, so the cluster needs no shared disk.

Both run :func:`execute`, so a suite gives the same results on either.
"""

from __future__ import annotations

import io
import logging
import os
import time
import traceback
from collections.abc import Callable, Iterator, Sequence
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from robench.spec import Trial

__all__ = ["LocalExecutor", "RayExecutor", "execute", "failed_payload", "make_executor"]

Progress = Callable[[str, dict[str, Any]], None]


def execute(
    spec: Trial | dict[str, Any],
    progress: Any = None,
    *,
    resume: bytes | None = None,
    on_checkpoint: Callable[[str, bytes], None] | None = None,
    checkpoint_every_s: float = 300.0,
) -> dict[str, Any]:
    """Run one trial and return its payload (never raises: a failure becomes a payload).

    Args:
        spec: The trial, or the plain data of its spec (``Trial.to_dict()``) as a worker
            receives it, which is resolved here, once.
        progress: Optional queue-like object; ``(trial_id, curve_row)`` is put on it after
            each training iteration.
        resume: The trial's checkpoint to continue from (a foreign or damaged one is ignored
            and the trial starts over; the payload's ``checkpoint_note`` says why).
        on_checkpoint: Receives ``(trial_id, checkpoint bytes)`` as training goes.
        checkpoint_every_s: Seconds between checkpoints (0: every iteration).

    Returns:
        ``{"trial_id", "status": "done", "info", "curve_csv", "eval_csv", "grid_csv",
        "policy_npz"}`` or ``{"trial_id", "status": "failed", "info", "error"}``.
    """
    from robench.trial import run_trial

    trial = _resolved(spec)
    trial_id = trial.id
    t0 = time.perf_counter()

    def callback(row: dict[str, Any]) -> None:
        # the whole curve row (numbers, and a held-out point's returns): the driver's progress
        # display and its tracking sinks (TensorBoard) read what they need from it
        if progress is not None:
            progress.put(
                (
                    trial_id,
                    {key: value for key, value in row.items() if _plain(value)},
                )
            )

    note = None
    if resume is not None:
        from robench.ppo.checkpoint import CheckpointError, loads
        from robench.trial import source_hash

        try:
            loads(resume, trial_id, source_hash())
        except CheckpointError as exc:
            note, resume = f"checkpoint discarded: {exc}", None
    save = None if on_checkpoint is None else (lambda data: on_checkpoint(trial_id, data))
    try:
        result = run_trial(
            trial,
            callback=callback,
            on_checkpoint=save,
            checkpoint_every_s=checkpoint_every_s,
            resume=resume,
        )
    except Exception:
        payload = failed_payload(trial, traceback.format_exc(), lost=False)
        payload["info"]["seconds"] = time.perf_counter() - t0
        return payload
    buf = io.BytesIO()
    result.policy.save(buf)
    return {
        "trial_id": trial_id,
        "status": "done",
        "info": {**result.info, "status": "done"},
        "curve_csv": result.curve.to_csv(index=False),
        "eval_csv": result.eval.to_csv(index=False),
        "grid_csv": None if result.grid is None else result.grid.to_csv(index=False),
        "validation_csv": (
            None if result.validation is None else result.validation.to_csv(index=False)
        ),
        "policy_npz": buf.getvalue(),
        "checkpoint_note": note,
    }


def _resolved(spec: Trial | dict[str, Any]) -> Trial:
    """The trial itself, or the one its spec's plain data resolves to (once, here)."""
    from robench.spec import Trial, TrialSpec, resolve

    return spec if isinstance(spec, Trial) else resolve(TrialSpec.from_dict(spec))


def _plain(value: Any) -> bool:
    """A number, a string or a list of numbers (a held-out point's returns): what a progress
    row may carry (no None, no arrays), plain for a pipe and for Ray alike."""
    import numbers

    def number(v: Any) -> bool:
        return isinstance(v, numbers.Real) and not isinstance(v, bool)

    if isinstance(value, list):
        return all(number(v) for v in value)
    return number(value) or isinstance(value, str)


def failed_payload(spec: Trial | dict[str, Any], error: str, lost: bool = True) -> dict[str, Any]:
    """The payload of a failed trial: ``lost`` when its worker died (a signal, the
    out-of-memory killer, a lost node or Ray actor), which the runner may retry from the
    trial's checkpoint; not lost when the trial's own code raised (``error`` is its
    traceback), which no retry would mend."""
    from robench.trial import provenance

    trial = _resolved(spec)
    return {
        "trial_id": trial.id,
        "status": "failed",
        "lost": lost,
        "info": {
            "trial_id": trial.id,
            "spec": trial.to_dict(),
            "status": "failed",
            "versions": trial.versions.to_dict(),
            "provenance": provenance(),
        },
        "error": error,
    }


def _exit_reason(exitcode: int | None) -> str:
    import signal

    if exitcode is not None and exitcode < 0:
        try:
            name = signal.Signals(-exitcode).name
        except ValueError:
            name = f"signal {-exitcode}"
        hint = " (often the out-of-memory killer)" if name == "SIGKILL" else ""
        return f"the worker process was killed by {name}{hint}"
    return f"the worker process exited with code {exitcode} without a result"


def _worker(
    spec: dict[str, Any], pipe, parent_pid: int, resume: bytes | None, every_s: float
) -> None:
    """One trial in its own process; ends itself if the driver dies (no orphan computes for
    nobody after a ``kill -9`` of ``robench run``)."""
    import threading

    def watch_parent() -> None:
        while True:
            time.sleep(1.0)
            if os.getppid() != parent_pid:
                os._exit(3)

    threading.Thread(target=watch_parent, daemon=True).start()

    class _Progress:
        def put(self, item) -> None:
            pipe.send(("progress", item))

    payload = execute(
        spec,
        _Progress(),
        resume=resume,
        on_checkpoint=lambda tid, data: pipe.send(("checkpoint", (tid, data))),
        checkpoint_every_s=every_s,
    )
    pipe.send(("result", payload))
    pipe.close()


class LocalExecutor:
    """Trials in worker processes on this machine, at most ``workers`` at once, a fresh process
    per trial (``workers=1`` runs in this process).

    A worker that dies (killed, out of memory) costs only its own trial, which comes back as a
    failed payload saying why; the others go on. Workers end themselves when the driver dies.
    """

    name = "local"

    def __init__(self, workers: int | None = None) -> None:
        self.workers = max(1, workers or os.cpu_count() or 1)
        self._running: dict[str, Any] = {}

    def connect(self) -> list[str]:
        """Nothing to connect to: this machine's processes need no set-up."""
        return []

    def run(
        self,
        trials: Sequence[Trial],
        progress: Progress | None = None,
        *,
        resume: dict[str, bytes] | None = None,
        on_checkpoint: Callable[[str, bytes], None] | None = None,
        checkpoint_every_s: float = 300.0,
    ) -> Iterator[dict[str, Any]]:
        """Yield each trial's payload as it finishes. ``resume`` maps trial ids to their
        checkpoints; ``on_checkpoint`` receives ``(trial_id, bytes)`` as trials train. Each
        worker resolves its trial's spec once, in its own process."""
        resume = resume or {}
        if self.workers == 1:
            for trial in trials:
                # the spec's data, as a worker gets it: the run starts from a fresh method
                yield execute(
                    trial.to_dict(),
                    _CallbackQueue(progress),
                    resume=resume.get(trial.id),
                    on_checkpoint=on_checkpoint,
                    checkpoint_every_s=checkpoint_every_s,
                )
            return
        import multiprocessing as mp
        from multiprocessing.connection import wait

        ctx = mp.get_context("spawn")  # no fork of a driver holding threads and open files
        waiting = list(trials)
        try:
            while waiting or self._running:
                while waiting and len(self._running) < self.workers:
                    trial = waiting.pop(0)
                    worker = _Worker.start(ctx, trial, resume.get(trial.id), checkpoint_every_s)
                    self._running[trial.id] = worker
                by_pipe = {w.pipe: (tid, w) for tid, w in self._running.items()}
                for pipe in wait(list(by_pipe), timeout=0.5):
                    tid, worker = by_pipe[pipe]
                    message = worker.receive()
                    if message is None:  # the pipe's end: a result came, or the worker died
                        del self._running[tid]
                        yield worker.finish()
                        continue
                    kind, item = message
                    if kind == "progress":
                        if progress is not None:
                            progress(*item)
                    elif kind == "checkpoint":
                        if on_checkpoint is not None:
                            on_checkpoint(*item)
                    else:
                        worker.result = item
        finally:
            self.shutdown()

    def shutdown(self) -> None:
        """Stop the workers now (Ctrl-C): running trials are abandoned, nothing is written."""
        for worker in self._running.values():
            if worker.proc.is_alive():
                worker.proc.terminate()
        for worker in self._running.values():
            worker.proc.join(timeout=5)
            worker.pipe.close()
        self._running.clear()


class _Worker:
    """One trial's process and the pipe it alone writes to.

    Each worker has its own pipe, never a queue shared by all: a worker killed in the middle
    of a message (a ``kill -9``, the out-of-memory killer) leaves a torn message in its own
    pipe only, which reads as its end, while a shared queue's lock or half-written message
    would stop every other worker and the driver with it.
    """

    def __init__(self, proc, pipe, trial: Trial) -> None:
        self.proc, self.pipe, self.trial = proc, pipe, trial
        self.result: dict[str, Any] | None = None

    @classmethod
    def start(cls, ctx, trial: Trial, resume: bytes | None, every_s: float) -> _Worker:
        reader, writer = ctx.Pipe(duplex=False)
        args = (trial.to_dict(), writer, os.getpid(), resume, every_s)
        proc = ctx.Process(target=_worker, args=args, daemon=True)
        proc.start()
        writer.close()  # the worker holds the only writing end: its exit ends the pipe
        return cls(proc, reader, trial)

    def receive(self) -> tuple[str, Any] | None:
        """The next message, or None at the pipe's end (a torn last message included)."""
        try:
            return self.pipe.recv()
        except (EOFError, OSError):
            return None

    def finish(self) -> dict[str, Any]:
        """The trial's payload once its pipe has ended: its result, or why the worker died."""
        self.pipe.close()
        self.proc.join()
        if self.result is not None:
            return self.result
        return failed_payload(self.trial, _exit_reason(self.proc.exitcode))


class _CallbackQueue:
    """A queue-like adapter that calls the progress function directly (in-process runs)."""

    def __init__(self, progress: Progress | None) -> None:
        self.progress = progress

    def put(self, item: tuple[str, dict[str, Any]]) -> None:
        if self.progress is not None:
            self.progress(*item)


def _ray_execute(spec, messages, resume, checkpoint_every_s, streaming):
    """:func:`execute` on a Ray worker, its progress and checkpoints sent through a queue."""

    class _Progress:
        def put(self, item) -> None:
            messages.put(("progress", item))

    return execute(
        spec,
        _Progress(),
        resume=resume,
        on_checkpoint=(lambda tid, data: messages.put(("checkpoint", (tid, data))))
        if streaming
        else None,
        checkpoint_every_s=checkpoint_every_s,
    )


class RayExecutor:
    """Trials as Ray tasks (1 CPU each) on a cluster or a local Ray instance.

    A local instance listens on loopback only; a cluster is joined with Ray's token
    authentication (:mod:`robench.study.ray_connect`). A Ray connection this process already
    has (``ray.init`` by the caller) is used as it is.

    Args:
        address: A cluster address (``HEAD:6379``, ``ray://head:10001`` or ``auto``); None
            starts a local instance with ``workers`` CPUs.
        workers: CPUs of a local instance (ignored when connecting to a cluster).
    """

    name = "ray"

    def __init__(self, address: str | None = None, workers: int | None = None) -> None:
        try:
            import ray
        except ImportError:
            raise RuntimeError("the ray executor needs Ray: pip install 'robench[ray]'") from None
        from robench.study.ray_connect import check_ray_version

        check_ray_version(getattr(ray, "__version__", ""))
        self.ray = ray
        self.address = address
        self.workers = workers
        self._connected_here = False  # this executor started or joined Ray: it shuts it down
        self._told: set[str] = set()  # warnings already returned: each is given once

    def connect(self) -> list[str]:
        """Start the local instance or join the cluster now, unless this process is connected
        already; the run does it otherwise. Call it first to fail before anything runs.

        Returns:
            Warning lines for the user (a cluster that runs without token authentication),
            each once: a later wave of retries that joins again does not repeat them.

        Raises:
            RayConnectError: The cluster refused this driver (its line says what to set) or
                could not be reached.
        """
        from robench.study.ray_connect import (
            RayConnectError,
            join_cluster,
            node_differences,
            start_local,
        )

        if self.ray.is_initialized():
            return []
        if self.address:
            notes = join_cluster(self.ray, self.address)
            differ = node_differences(self.ray)
            if differ:  # its trials would compute other numbers than the others'
                self.ray.shutdown()
                raise RayConnectError(
                    "; ".join(differ) + ": every node must run the driver's locked versions on "
                    "its numeric platform, or its trials compute other numbers; install the lock "
                    "on it (docs/cluster.md, step 1)"
                )
        else:
            notes = start_local(self.ray, self.workers or os.cpu_count() or 1)
        self._connected_here = True
        notes = [note for note in notes if note not in self._told]
        self._told.update(notes)
        return notes

    def run(
        self,
        trials: Sequence[Trial],
        progress: Progress | None = None,
        *,
        resume: dict[str, bytes] | None = None,
        on_checkpoint: Callable[[str, bytes], None] | None = None,
        checkpoint_every_s: float = 300.0,
    ) -> Iterator[dict[str, Any]]:
        """Yield each trial's payload as it finishes. A trial with a checkpoint in ``resume``
        continues from it; progress rows and new checkpoints travel back to the driver through
        a Ray queue, so the cluster needs no shared disk."""
        from ray.util.queue import Empty, Queue

        resume = resume or {}
        ray = self.ray
        for note in self.connect():  # the CLI connected first and showed them; else log them
            logging.getLogger(__name__).warning(note)
        remote = ray.remote(num_cpus=1, max_retries=0)(_ray_execute)
        # the queue lives on the driver's node, which a run cannot lose anyway: a lost worker
        # node then costs its trials only, never the progress and checkpoints of the others
        from ray.util.scheduling_strategies import NodeAffinitySchedulingStrategy

        here = ray.get_runtime_context().get_node_id()
        messages = Queue(
            actor_options={
                "num_cpus": 0,
                "scheduling_strategy": NodeAffinitySchedulingStrategy(node_id=here, soft=False),
            }
        )

        def drain() -> None:
            while True:
                try:
                    kind, item = messages.get_nowait()
                except Empty:
                    return
                if kind == "progress" and progress is not None:
                    progress(*item)
                elif kind == "checkpoint" and on_checkpoint is not None:
                    on_checkpoint(*item)

        try:
            refs = {}
            for trial in trials:
                streaming = on_checkpoint is not None
                ref = remote.remote(
                    trial.to_dict(), messages, resume.get(trial.id), checkpoint_every_s, streaming
                )
                refs[ref] = trial
            pending = list(refs)
            while pending:
                done, pending = ray.wait(pending, num_returns=1, timeout=1.0)
                drain()
                for ref in done:
                    try:
                        payload = ray.get(ref)
                    except Exception as exc:  # its worker, actor or node died: this trial only
                        # (execute itself never raises: the trial's own errors come as payloads)
                        payload = failed_payload(refs[ref], f"the Ray worker was lost: {exc}")
                    drain()  # its last checkpoint and progress before its result
                    yield payload
        finally:
            messages.shutdown()
            if self._connected_here:
                self._connected_here = False
                ray.shutdown()

    def shutdown(self) -> None:
        if self.ray.is_initialized():
            self.ray.shutdown()
        self._connected_here = False


def make_executor(name: str, workers: int | None = None, address: str | None = None):
    """``"local"`` or ``"ray"``."""
    if name == "local":
        if address:
            raise ValueError("--address is only for --executor ray")
        return LocalExecutor(workers)
    if name == "ray":
        return RayExecutor(address, workers)
    from robench.registry import did_you_mean

    raise ValueError(f"unknown executor {name!r}{did_you_mean(name, ['local', 'ray'])}")
