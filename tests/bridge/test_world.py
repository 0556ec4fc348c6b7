"""The world node's motion-capture stand-in: published states lag by ``world.latency`` and carry noise."""

from __future__ import annotations

import numpy as np
from hydra import compose, initialize_config_dir

from sgnav._conf import CONF_DIR
from sgnav.bridge.messages import decode_state
from sgnav.bridge.world import WorldNode


class FakePublisher:
    def __init__(self) -> None:
        self.payloads: list[bytes] = []

    def put(self, payload: bytes) -> None:
        self.payloads.append(payload)


def world(*overrides: str) -> WorldNode:
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        cfg = compose("bridge", ["env.num_humans=2", *overrides])
    node = WorldNode(cfg)
    node.pubs = {c: FakePublisher() for c in node.cars}
    ticks = np.arange(0, 2.0, 0.025)
    node.record = {
        "t": list(ticks),
        "pos": [np.array([[t, 0.0], [0.0, t], [t, t]]) for t in ticks],
        "vel": [np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]) for _ in ticks],
    }
    return node


def last_state(node: WorldNode, car: str):
    return decode_state(node.pubs[car].payloads[-1], None, car)


def test_states_are_published_with_the_configured_latency():
    node = world("world.latency=0.5")
    node.publish_states(1.975)
    s = last_state(node, "robot")
    assert s.x == node.record["pos"][-1 - 20][0, 0]  # 0.5 s = 20 ticks old
    assert s.stamp == 1.975 and s.vx == 1.0


def test_noise_and_freezing():
    node = world("world.noise_std=0.1", "world.freeze_car=car_1", "world.freeze_at=1.0")
    errors = []
    for _ in range(400):
        node.publish_states(1.975)
        errors.append(last_state(node, "robot").x - node.record["pos"][-1][0, 0])
    assert 0.08 < np.std(errors) < 0.12 and abs(np.mean(errors)) < 0.02
    assert not node.pubs["car_1"].payloads  # frozen from t = 1.0 s on
    node.publish_states(0.5)
    assert node.pubs["car_1"].payloads


def test_the_world_judges_contact_with_the_scenes_walls_apart_from_the_cars():
    node = world("env=corridor")  # walls at x = -1.5 and 1.5 m (segments), the cars' starts inside
    node.record["cmd"] = []
    assert node.status()["obstacles"] == [[[-1.5, -6.0], [-1.5, 6.0]], [[1.5, -6.0], [1.5, 6.0]]]
    node.pos[0] = (1.3, 0.0)  # robot radius 0.3 m: 0.1 m into the right wall
    node.pos[1:] = ((-1.0, 3.0), (0.0, -3.0))
    car_gap, wall_gap = node.gaps()
    assert np.isclose(wall_gap, -0.1) and np.isclose(car_gap, np.hypot(1.3, 3.0) - 0.6)
    node.pos[0] = (0.0, 0.0)
    assert np.isclose(node.gaps()[1], 1.2)
    assert world().gaps()[1] == np.inf  # circle crossing has no obstacles
