"""Starting and joining Ray without opening it to others.

- **A local instance** (``--executor ray`` without ``--address``) listens on loopback only. Ray's
  gRPC servers (GCS, raylet, object manager, every worker) bind all interfaces unless the node's
  address is literally ``127.0.0.1``, and on Linux Ray turns a ``127.0.0.1`` it is given into the
  machine's network address (``ray._private.services.resolve_ip_for_localhost``). It keeps
  loopback only where it assumes a cluster of one machine (macOS and Windows:
  ``ray_constants.ENABLE_RAY_CLUSTER`` false), so the local instance starts with that flag off;
  ``tests/test_ray_security.py`` lists its sockets and fails on any beyond loopback.
- **A cluster** is joined with Ray's token authentication (``RAY_AUTH_MODE=token``, the default of
  the Ray robench installs), the token from ``RAY_AUTH_TOKEN``, the file ``RAY_AUTH_TOKEN_PATH``
  names, or ``~/.ray/auth_token``, in that order. A refusal becomes one line that says which of
  them to set; a cluster that lets this driver in without a token earns a warning.
- **Ray's floor** is 2.52, the first release with the token authentication all of this rests
  on (:func:`check_ray_version`); an older Ray is refused in one line before anything starts.
- **Every node computes as the driver does** (:func:`node_differences`): before a trial runs,
  each node of a cluster reports its simulator, numpy and Gymnasium versions and its numeric
  platform, and a node that differs from the driver is named, since its trials would compute
  other numbers than the rest.
- **A busy machine**: a local instance whose start times out (Ray's "timed out during
  startup" on a loaded laptop) is started once more before the run gives up, and says so.
"""

from __future__ import annotations

import contextlib
import logging
import os
import sys
import tempfile
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

__all__ = [
    "RAY_FLOOR",
    "SECURITY_DOC",
    "RayConnectError",
    "check_ray_version",
    "join_cluster",
    "node_differences",
    "refusal",
    "start_local",
    "token_source",
    "unauthenticated_warning",
]

SECURITY_DOC = "docs/cluster.md#security"
_HEAD_TOKEN = "`ray get-auth-token` on the head prints it"


class RayConnectError(RuntimeError):
    """Ray refused this driver or could not be reached; the message is one line saying what to
    do."""


RAY_FLOOR = (2, 52)
"""The first Ray with token authentication (``RAY_AUTH_MODE``, ``ray get-auth-token``): an
older one ignores the variable and would start or join an open cluster."""


def check_ray_version(version: str) -> None:
    """Refuse a Ray older than :data:`RAY_FLOOR` in one line."""
    try:
        have = tuple(int(x) for x in version.split(".")[:2])
    except ValueError:
        return  # a development build: its own business
    if have < RAY_FLOOR:
        floor = ".".join(map(str, RAY_FLOOR))
        raise RayConnectError(
            f"Ray {version} is older than {floor}, the first with the token authentication "
            f"robench relies on ({SECURITY_DOC}): install the lock (pip install --require-hashes "
            "--no-deps -r requirements/lock.txt, Ray 2.61) or pip install 'ray>=2.52'"
        )


def _node_report() -> dict[str, Any]:  # pragma: no cover - runs in a Ray worker
    import socket

    from robench import environment

    return {"host": socket.gethostname(), **environment.here()}


def node_differences(ray: Any, driver: Mapping[str, Any] | None = None) -> list[str]:
    """One phrase per alive node whose simulator, numpy or Gymnasium version or numeric platform
    differs from the driver's (``driver``: :func:`robench.environment.here` by default), each
    found by a task pinned to that node; empty when all agree."""
    from ray.util.scheduling_strategies import NodeAffinitySchedulingStrategy

    from robench import environment

    driver = environment.here() if driver is None else driver
    probe = ray.remote(num_cpus=0)(_node_report)
    nodes = [n for n in ray.nodes() if n.get("Alive")]
    refs = [
        probe.options(
            scheduling_strategy=NodeAffinitySchedulingStrategy(node_id=n["NodeID"], soft=False)
        ).remote()
        for n in nodes
    ]
    out = []
    for node, report in zip(nodes, ray.get(refs)):
        diff = environment.differences(dict(report), driver)
        if diff:
            what = ", ".join(
                f"numeric platform {was}" if name == environment.PLATFORM else f"{name} {was}"
                for name, (was, _) in diff.items()
            )
            mine = ", ".join(
                f"{now}" if name == environment.PLATFORM else f"{name} {now}"
                for name, (_, now) in diff.items()
            )
            where = node.get("NodeManagerAddress", "?")
            out.append(f"node {where} ({report.get('host')}) runs {what} (the driver: {mine})")
    return out


def start_local(ray: Any, num_cpus: int) -> list[str]:
    """Start a Ray instance for this run alone, every port on loopback.

    Args:
        ray: The ``ray`` module.
        num_cpus: CPUs of the instance (one trial each).

    Returns:
        Warning lines for the user (none so far: Ray itself warns when ``RAY_AUTH_MODE=disabled``
        leaves the instance without a token).

    Raises:
        RayConnectError: Ray could not set up its token for the instance.
    """
    from ray._private import ray_constants
    from ray.exceptions import AuthenticationError

    cluster_mode = ray_constants.ENABLE_RAY_CLUSTER
    ray_constants.ENABLE_RAY_CLUSTER = False  # keeps 127.0.0.1 as the node's address (above)
    try:
        _init_local(ray, num_cpus)
    except AuthenticationError as exc:
        raise RayConnectError(
            f"Ray could not set up the local instance's token: {_first_line(exc.message)}; "
            "unset RAY_AUTH_TOKEN_PATH or point it to a readable file"
        ) from None
    finally:
        ray_constants.ENABLE_RAY_CLUSTER = cluster_mode
    return []


def _init_local(ray: Any, num_cpus: int, tries: int = 2) -> None:
    """``ray.init`` of the local instance, tried once more when Ray's start timed out (a busy
    machine); the second timeout is one line that says so."""
    for attempt in range(1, tries + 1):
        try:
            ray.init(
                address="local",  # a new instance, even if a cluster runs on this machine
                num_cpus=num_cpus,
                log_to_driver=False,
                include_dashboard=False,
                _node_ip_address="127.0.0.1",
            )
            return
        except Exception as exc:
            if "timed out" not in str(exc).lower():
                raise
            with contextlib.suppress(Exception):
                ray.shutdown()
            if attempt == tries:
                said = _first_line(str(exc))
                raise RayConnectError(
                    f"Ray's local instance timed out starting, {tries} times ({said}): the "
                    "machine is too busy to start it now; retry when it is quieter, or run with "
                    "the local executor (--executor local)"
                ) from None
            logging.getLogger(__name__).warning(
                "Ray's local instance timed out starting (a busy machine?): starting it once more"
            )


def join_cluster(ray: Any, address: str) -> list[str]:
    """Connect this driver to the Ray cluster at ``address``.

    Args:
        ray: The ``ray`` module.
        address: ``HEAD:PORT``, ``auto`` or ``ray://HEAD:10001``.

    Returns:
        Warning lines for the user: one when the cluster runs without token authentication.

    Raises:
        RayConnectError: The cluster refused this driver's token, or could not be reached.
    """
    from ray.exceptions import AuthenticationError

    try:
        # what Ray writes of a refusal itself is dropped: the one line below replaces it
        with _holding_stderr(drop_on=AuthenticationError):
            ray.init(address=address, log_to_driver=False, logging_level=logging.WARNING)
    except AuthenticationError as exc:
        raise RayConnectError(refusal(f"the Ray cluster at {address}", exc.message)) from None
    except ConnectionError as exc:
        raise RayConnectError(
            f"could not join the Ray cluster at {address}: {_first_line(str(exc))}; check the "
            "address (`ray status` on the head prints it) and that this machine reaches it"
        ) from None
    from ray._private.authentication.authentication_utils import is_token_auth_enabled

    # A driver and a cluster must agree on the mode: a driver in token mode is refused by a
    # cluster without authentication, and one without a token by a cluster with it (measured
    # with Ray 2.61, docs/cluster.md). So a driver that got in without token mode has joined a
    # cluster that lets anyone in.
    if not is_token_auth_enabled():
        return [unauthenticated_warning(address)]
    return []


def unauthenticated_warning(address: str) -> str:
    """The warning line for a cluster that lets in drivers without a token."""
    return (
        f"the Ray cluster at {address} runs without token authentication "
        "(RAY_AUTH_MODE=disabled): anyone who can reach its ports can run code on it as you; "
        f"see {SECURITY_DOC} to start it with a token"
    )


def token_source(
    environ: Mapping[str, str] | None = None, home: Path | None = None
) -> tuple[str, Path | None] | None:
    """Where Ray takes this machine's token from, as a user would name it, and its file.

    Ray's order: ``RAY_AUTH_TOKEN``, then the file ``RAY_AUTH_TOKEN_PATH`` names (even when that
    file is missing: Ray then refuses), then ``~/.ray/auth_token``. None when there is none.
    """
    environ = os.environ if environ is None else environ
    if environ.get("RAY_AUTH_TOKEN", "").strip():
        return "RAY_AUTH_TOKEN", None
    if environ.get("RAY_AUTH_TOKEN_PATH"):
        path = Path(environ["RAY_AUTH_TOKEN_PATH"])
        return f"{path} (RAY_AUTH_TOKEN_PATH)", path
    default = (Path.home() if home is None else home) / ".ray" / "auth_token"
    if _readable_token(default):
        return "~/.ray/auth_token", default
    return None


def refusal(
    where: str,
    ray_message: str,
    environ: Mapping[str, str] | None = None,
    home: Path | None = None,
) -> str:
    """The one line for a driver that Ray refused: what is wrong here and what to set.

    Args:
        where: What refused, e.g. ``the Ray cluster at 10.0.0.1:6379``.
        ray_message: Ray's message (``AuthenticationError.message``).
        environ: The environment to read ``RAY_AUTH_*`` from (default: this process's).
        home: The home folder holding ``.ray/auth_token`` (default: this user's).
    """
    environ = os.environ if environ is None else environ
    give = (
        "set RAY_AUTH_TOKEN to the head's token, or put it in ~/.ray/auth_token or in the file "
        f"RAY_AUTH_TOKEN_PATH names ({_HEAD_TOKEN}; {SECURITY_DOC})"
    )
    if environ.get("RAY_AUTH_MODE", "").strip().lower() == "disabled":
        return (
            f"{where} asks for a token and RAY_AUTH_MODE=disabled here sends none: unset "
            f"RAY_AUTH_MODE and {give}"
        )
    source = token_source(environ, home)
    if source is None:
        return f"{where} asks for a token and this machine has none: {give}"
    name, path = source
    if path is not None and not _readable_token(path):
        return (
            f"RAY_AUTH_TOKEN_PATH names {path}, which is missing or empty: put the head's token "
            f"there ({_HEAD_TOKEN}), or set RAY_AUTH_TOKEN"
        )
    # Ray says "invalid" for a token that is not the cluster's, and "no token or the cluster
    # has token authentication disabled" for any token sent to a cluster without it.
    if "invalid" in ray_message.lower():
        fix = "set RAY_AUTH_TOKEN to" if path is None else f"replace the token in {path} with"
        return (
            f"{where} refused the token in {name}: it is not the head's; {fix} the output of "
            "`ray get-auth-token` on the head"
        )
    return (
        f"{where} refused the token in {name}: the cluster runs without token authentication "
        f"(RAY_AUTH_MODE=disabled on its head); restart it with a token ({SECURITY_DOC}), or "
        "set RAY_AUTH_MODE=disabled here to join it as it is"
    )


def _readable_token(path: Path) -> bool:
    try:
        return bool(path.read_text().strip())
    except OSError:
        return False


def _first_line(text: str) -> str:
    lines = [line.strip() for line in str(text).splitlines() if line.strip()]
    return lines[0].rstrip(".") if lines else "no reason given"


@contextlib.contextmanager
def _holding_stderr(drop_on: type[BaseException]) -> Iterator[None]:
    """Hold what is written to file descriptor 2 while Ray connects, and drop it if ``drop_on``
    is raised.

    Ray's C++ GCS client writes its own account of a refused token straight to descriptor 2
    (``gcs_client.cc``), below Python's logging; without this a refusal would be two lines.
    Otherwise what was held is written back afterwards, in the order it came.
    """
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError):  # no descriptor 2 to hold: let Ray write where it may
        yield
        return
    keep = True
    with tempfile.TemporaryFile() as buffer:
        os.dup2(buffer.fileno(), 2)
        try:
            yield
        except drop_on:
            keep = False
            raise
        finally:
            sys.stderr.flush()
            os.dup2(saved, 2)
            os.close(saved)
            if keep:
                buffer.seek(0)
                data = buffer.read()
                if data:
                    os.write(2, data)
