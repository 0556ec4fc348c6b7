from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def validated_bridge_config() -> None:
    """Validates a driver's bridge config once in this process, as every node does when it starts (the
    roles that need no checkpoint share its checks): the check that the crowd can be placed compiles
    numba's placement kernels, cached on disk, which a node started after this loads instead of compiling
    them (on a cold cache and a busy core, most of the minute a realtime test waits for its nodes)."""
    from hydra import compose, initialize_config_dir

    from sgnav._conf import CONF_DIR
    from sgnav.config import validate_as

    with initialize_config_dir(CONF_DIR, version_base="1.3"):
        validate_as(compose("bridge", ["role=driver", "car_id=robot"]), "bridge")


@pytest.fixture(autouse=True)
def _nodes_start_compiled(request: pytest.FixtureRequest) -> None:
    """A realtime test's startup waits are for the nodes to connect, not for numba to compile their config's
    checks."""
    if request.node.get_closest_marker("realtime"):
        request.getfixturevalue("validated_bridge_config")
