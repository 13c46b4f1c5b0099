"""Ray's floor, a busy machine's slow start, and nodes that compute otherwise than the driver
(robench/study/ray_connect.py)."""

from __future__ import annotations

import pytest

from robench.study import ray_connect
from robench.study.ray_connect import RayConnectError


def test_a_ray_without_token_authentication_is_refused_in_one_line():
    with pytest.raises(RayConnectError, match=r"Ray 2\.51\.1 is older than 2\.52") as err:
        ray_connect.check_ray_version("2.51.1")
    assert "\n" not in str(err.value) and "requirements/lock.txt" in str(err.value)
    for fine in ("2.52.0", "2.61.0", "3.0.0", "2.62.0.dev0", "nightly"):
        ray_connect.check_ray_version(fine)


class _SlowRay:
    """A Ray whose first ``fails`` starts time out, as on a loaded machine."""

    def __init__(self, fails: int) -> None:
        self.fails, self.inits, self.shutdowns = fails, 0, 0

    def init(self, **_):
        self.inits += 1
        if self.inits <= self.fails:
            raise Exception("The current node timed out during startup. This could happen ...")

    def shutdown(self):
        self.shutdowns += 1


def test_a_local_start_that_times_out_is_tried_once_more(caplog):
    ray = _SlowRay(fails=1)
    with caplog.at_level("WARNING"):
        ray_connect._init_local(ray, 2)
    assert ray.inits == 2 and ray.shutdowns == 1
    assert "starting it once more" in caplog.text


def test_two_timeouts_give_up_in_one_line_that_says_why():
    ray = _SlowRay(fails=5)
    with pytest.raises(RayConnectError, match="timed out starting, 2 times") as err:
        ray_connect._init_local(ray, 2)
    assert ray.inits == 2 and "--executor local" in str(err.value)
    assert "\n" not in str(err.value)


def test_another_error_is_not_retried():
    class Broken(_SlowRay):
        def init(self, **_):
            self.inits += 1
            raise ValueError("bad option")

    ray = Broken(0)
    with pytest.raises(ValueError, match="bad option"):
        ray_connect._init_local(ray, 2)
    assert ray.inits == 1


def test_a_node_that_computes_otherwise_is_named():
    ray = pytest.importorskip("ray")
    from robench import environment

    ray_connect.start_local(ray, 1)
    try:
        assert ray_connect.node_differences(ray) == []  # this machine: the driver's own
        driver = {**environment.here(), "mujoco": "9.9.9", "platform": "aarch64 numpy:ASIMD x"}
        (line,) = ray_connect.node_differences(ray, driver)
    finally:
        ray.shutdown()
    here = environment.here()
    assert line.startswith("node 127.0.0.1 (")
    assert f"runs mujoco {here['mujoco']}, numeric platform {here['platform']} " in line
    assert "(the driver: mujoco 9.9.9, aarch64 numpy:ASIMD x)" in line


def test_the_cluster_guide_installs_from_the_lock_and_the_floor_is_the_guides():
    import re
    from pathlib import Path

    import tomllib

    root = Path(__file__).resolve().parent.parent
    guide = (root / "docs" / "cluster.md").read_text()
    assert "requirements/lock.txt" in guide and "make install" in guide
    assert "pip install 'robench[ray]'" not in guide  # the ranges, not the lock
    project = tomllib.loads((root / "pyproject.toml").read_text())["project"]
    floors = [r for r in project["optional-dependencies"]["ray"] if r.startswith("ray")]
    (floor,) = [re.fullmatch(r"ray>=(\d+)\.(\d+)", r).groups() for r in floors]
    assert tuple(int(x) for x in floor) == ray_connect.RAY_FLOOR
    assert f"Ray must be {'.'.join(floor)} or newer" in " ".join(guide.split())
