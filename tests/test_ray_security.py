"""Ray without open doors (issue 39): the local instance of ``--executor ray`` listens on
loopback only; a driver that a token-authenticated cluster refuses gets one line and exit 2
naming what to set; joining a cluster without authentication warns. Every Ray process these
tests start is ended by its PID (the slow end-to-end run on an authenticated cluster is in
``tests/test_cluster_slow.py``)."""

from __future__ import annotations

import json
import os
import secrets
import subprocess
import sys
from pathlib import Path

import pytest
from ray_processes import command, descendants, end, is_loopback, parse_address, sockets

from robench.study.ray_connect import SECURITY_DOC, refusal, token_source

ADDRESS = "10.0.0.1:6379"
WHERE = f"the Ray cluster at {ADDRESS}"
INVALID = "RPC error: InvalidAuthToken: Authentication token is missing or incorrect."
NO_TOKEN_OR_DISABLED = (
    "Token authentication is enabled on this client, but it has no token or the cluster has "
    "token authentication disabled."
)
SUITE = {
    "name": "auth",
    "tasks": ["hopper"],
    "methods": {"dr-g": {"episodes_per_round": 4}},
    "seeds": [2],
    "budget": {"iterations": 2},
    "ppo": {"defaults": {"steps_per_iteration": 0, "num_envs": 4, "n_epochs": 2}},
    "evaluation": {"test_size": 3, "grid_cells": 0},
}


# --- the one line, case by case (Ray's messages as Ray 2.61 words them) ---


def test_no_token_anywhere_names_the_three_places(tmp_path):
    line = refusal(WHERE, NO_TOKEN_OR_DISABLED, environ={}, home=tmp_path)
    assert line == (
        f"{WHERE} asks for a token and this machine has none: set RAY_AUTH_TOKEN to the head's "
        "token, or put it in ~/.ray/auth_token or in the file RAY_AUTH_TOKEN_PATH names "
        f"(`ray get-auth-token` on the head prints it; {SECURITY_DOC})"
    )


def test_a_wrong_token_is_named_by_where_it_came_from(tmp_path):
    line = refusal(WHERE, INVALID, environ={"RAY_AUTH_TOKEN": "0" * 64}, home=tmp_path)
    assert line == (
        f"{WHERE} refused the token in RAY_AUTH_TOKEN: it is not the head's; set RAY_AUTH_TOKEN "
        "to the output of `ray get-auth-token` on the head"
    )
    (tmp_path / ".ray").mkdir()
    (tmp_path / ".ray" / "auth_token").write_text("1" * 64)
    assert refusal(WHERE, INVALID, environ={}, home=tmp_path).startswith(
        f"{WHERE} refused the token in ~/.ray/auth_token: it is not the head's; replace the "
        f"token in {tmp_path / '.ray' / 'auth_token'} with"
    )


def test_a_token_path_to_nothing_is_named(tmp_path):
    missing = tmp_path / "nowhere"
    line = refusal(WHERE, NO_TOKEN_OR_DISABLED, {"RAY_AUTH_TOKEN_PATH": str(missing)}, tmp_path)
    assert line == (
        f"RAY_AUTH_TOKEN_PATH names {missing}, which is missing or empty: put the head's token "
        "there (`ray get-auth-token` on the head prints it), or set RAY_AUTH_TOKEN"
    )


def test_a_token_refused_by_a_cluster_without_authentication_says_so(tmp_path):
    token = tmp_path / "token"
    token.write_text("2" * 64)
    line = refusal(WHERE, NO_TOKEN_OR_DISABLED, {"RAY_AUTH_TOKEN_PATH": str(token)}, tmp_path)
    assert line.startswith(
        f"{WHERE} refused the token in {token} (RAY_AUTH_TOKEN_PATH): the cluster runs without "
        "token authentication"
    )
    assert "RAY_AUTH_MODE=disabled here" in line


def test_a_driver_with_authentication_off_is_told_to_turn_it_on(tmp_path):
    line = refusal(WHERE, INVALID, {"RAY_AUTH_MODE": "disabled"}, tmp_path)
    assert line.startswith(
        f"{WHERE} asks for a token and RAY_AUTH_MODE=disabled here sends none: unset "
        "RAY_AUTH_MODE and set RAY_AUTH_TOKEN"
    )


def test_ray_s_order_of_token_sources(tmp_path):
    path = tmp_path / "t"
    both = {"RAY_AUTH_TOKEN": "x", "RAY_AUTH_TOKEN_PATH": str(path)}
    assert token_source(both, tmp_path) == ("RAY_AUTH_TOKEN", None)
    assert token_source({"RAY_AUTH_TOKEN_PATH": str(path)}, tmp_path) == (
        f"{path} (RAY_AUTH_TOKEN_PATH)",
        path,
    )
    assert token_source({}, tmp_path) is None


# --- real Ray processes, each ended by its PID ---


@pytest.fixture
def ray_pids():
    """The test's Ray processes: ``ray_pids.snapshot()`` before a shutdown records them, and
    whatever of them outlives it is ended by PID."""

    class Pids:
        def __init__(self) -> None:
            self.seen: dict[int, str] = {}

        def snapshot(self) -> None:
            self.seen |= descendants(os.getpid())

    pids = Pids()
    yield pids
    pids.snapshot()
    end(pids.seen)


def test_address_parsing_and_loopback():
    assert parse_address("0100007F:1F90") == ("127.0.0.1", 8080)
    assert parse_address("00000000:0050") == ("0.0.0.0", 80)
    mapped = "0000000000000000FFFF00000100007F:0050"
    assert parse_address(mapped) == ("::ffff:127.0.0.1", 80)
    assert is_loopback("::ffff:127.0.0.1") and is_loopback("::1") and is_loopback("127.0.0.1")
    assert not is_loopback("::") and not is_loopback("0.0.0.0") and not is_loopback("192.0.2.2")


def test_the_local_ray_instance_listens_on_loopback_only(ray_pids, monkeypatch):
    ray = pytest.importorskip("ray")
    from ray._private.authentication_test_utils import reset_auth_token_state

    from robench.study.executors import RayExecutor

    monkeypatch.setenv("RAY_AUTH_TOKEN", secrets.token_hex(32))  # none made in ~/.ray
    reset_auth_token_state()
    executor = RayExecutor(workers=1)
    try:
        assert executor.connect() == []
        # a task, so that a worker and its port exist too
        assert ray.get(ray.remote(num_cpus=1)(lambda: 1).remote()) == 1
        ray_pids.snapshot()
        found = sockets([os.getpid(), *ray_pids.seen])
        names = {pid: command(pid) for *_, pid in found}
    finally:
        ray_pids.snapshot()
        executor.shutdown()
        reset_auth_token_state()
    print("\n".join(f"{p} {a}:{n} {names[pid]} ({pid})" for p, a, n, pid in sorted(found)))
    assert len({pid for *_, pid in found}) >= 3  # the GCS, the raylet, a worker at least
    open_ = [f"{p} {a}:{n} ({names[pid]})" for p, a, n, pid in found if not is_loopback(a)]
    assert not open_, f"beyond loopback: {open_}"


def _robench_run(tmp_path: Path, address: str, env: dict[str, str]) -> subprocess.Popen:
    suite = tmp_path / "auth.yaml"
    suite.write_text(json.dumps(SUITE))
    cmd = [sys.executable, "-m", "robench.cli", "run", str(suite), "--results"]
    cmd += [str(tmp_path / "r"), "--executor", "ray", "--address", address]
    return subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _without_tokens(home: Path) -> dict[str, str]:
    """This environment less every RAY_AUTH_* variable, and a home without ~/.ray/auth_token."""
    home.mkdir(exist_ok=True)
    env = {k: v for k, v in os.environ.items() if not k.startswith("RAY_AUTH")}
    return {**env, "HOME": str(home)}


def _head(tmp_path: Path, monkeypatch, token: bool):
    """A head node alone (no CPUs, no dashboard) in this process, with or without token
    authentication; its token is in a file of ``tmp_path``, never in ~/.ray."""
    from ray.cluster_utils import Cluster

    (tmp_path / "token").write_text(secrets.token_hex(32))
    monkeypatch.setenv("RAY_AUTH_TOKEN_PATH", str(tmp_path / "token"))
    monkeypatch.delenv("RAY_AUTH_TOKEN", raising=False)
    head = {"num_cpus": 0, "include_dashboard": False}
    return Cluster(initialize_head=True, head_node_args=head, enable_token_auth=token)


def test_a_driver_without_the_right_token_gets_one_line_and_exit_2(tmp_path, monkeypatch, ray_pids):
    pytest.importorskip("ray")
    cluster = _head(tmp_path, monkeypatch, token=True)
    address = cluster.address
    try:
        env = _without_tokens(tmp_path / "home")
        runs = {
            "missing": _robench_run(tmp_path, address, env),
            "wrong": _robench_run(tmp_path, address, {**env, "RAY_AUTH_TOKEN": "0" * 64}),
        }
        out = {name: run.communicate(timeout=120) for name, run in runs.items()}
    finally:
        ray_pids.snapshot()
        cluster.shutdown()
    for name, run in runs.items():
        stdout, stderr = out[name]
        print(f"{name}: {stderr}")
        assert run.returncode == 2, stdout + stderr
        assert len(stderr.splitlines()) == 1 and "Traceback" not in stderr, stderr
        assert stderr.startswith(f"error: the Ray cluster at {address} ")
        assert "RAY_AUTH_TOKEN" in stderr
    assert "asks for a token and this machine has none" in out["missing"][1]
    assert "~/.ray/auth_token" in out["missing"][1] and "RAY_AUTH_TOKEN_PATH" in out["missing"][1]
    assert "refused the token in RAY_AUTH_TOKEN: it is not the head's" in out["wrong"][1]
    assert not (tmp_path / "r").exists()  # refused before anything ran


def test_a_cluster_without_authentication_is_joined_with_a_warning(tmp_path, monkeypatch, ray_pids):
    ray = pytest.importorskip("ray")
    from robench.study.executors import RayExecutor
    from robench.study.ray_connect import unauthenticated_warning

    cluster = _head(tmp_path, monkeypatch, token=False)  # RAY_AUTH_MODE=disabled here too
    address = cluster.address
    try:
        # a driver that keeps token authentication on is refused, on one line
        env = {**_without_tokens(tmp_path / "home"), "RAY_AUTH_TOKEN": "3" * 64}
        _, stderr = _robench_run(tmp_path, address, env).communicate(timeout=120)
        # one that turned it off (as this process has) gets in, warned once: a later wave of
        # retries joins again without repeating it
        executor = RayExecutor(address)
        notes = executor.connect()
        executor.shutdown()
        again = executor.connect()
        executor.shutdown()
    finally:
        ray_pids.snapshot()
        cluster.shutdown()
    print(stderr)
    assert len(stderr.splitlines()) == 1 and "the cluster runs without token" in stderr, stderr
    assert notes == [unauthenticated_warning(address)] and again == []
    assert not ray.is_initialized()
    assert SECURITY_DOC in notes[0] and "RAY_AUTH_MODE=disabled" in notes[0]
