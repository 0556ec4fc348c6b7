"""The obstacle points the robot observes: hand-computed nearest edges, padding, and the env's key."""

from __future__ import annotations

import pytest
import torch
from torchrl.envs.utils import check_env_specs

from sgnav.envs import CrowdNavEnv
from sgnav.sim.config import CrowdNavConfig
from sgnav.sim.obstacle_points import nearest_edge_points
from sgnav.sim.obstacles import ObstacleSet
from sgnav.sim.scenarios import ScenarioConfig

PILLAR = ((1.0, -0.5), (2.0, -0.5), (2.0, 0.5), (1.0, 0.5))
WALL = ((-3.0, 2.0), (3.0, 2.0))


def edges(*polygons):
    return tuple(torch.from_numpy(e) for e in ObstacleSet(polygons).edges())


def test_the_nearest_edges_give_their_closest_points_nearest_first():
    points = nearest_edge_points(torch.tensor([[0.0, 0.0], [0.0, 3.0]], dtype=torch.float64), *edges(PILLAR, WALL), 3)
    # From the origin: the pillar's left edge (1 m), its bottom and top edges at their left ends (~1.118 m).
    assert points[0, 0].tolist() == [1.0, 0.0, 1.0]
    assert sorted(points[0, 1:, :2].tolist()) == [[1.0, -0.5], [1.0, 0.5]]
    # From (0, 3): the wall (1 m), then the pillar's corner (1, 0.5) (2.69 m), where its top and left edges meet.
    assert points[1, 0].tolist() == [0.0, 2.0, 1.0]
    assert points[1, 1, :2].tolist() == [1.0, 0.5]


def test_rows_beyond_the_edges_are_zero_padding():
    points = nearest_edge_points(torch.zeros(2, 2, dtype=torch.float64), *edges(WALL), 4)
    assert points.shape == (2, 4, 3)
    assert points[:, 0].tolist() == [[0.0, 2.0, 1.0]] * 2 and not points[:, 1:].any()
    empty = torch.zeros(0, 2, dtype=torch.float64)
    assert not nearest_edge_points(torch.zeros(1, 2, dtype=torch.float64), empty, empty, 2).any()


@pytest.mark.parametrize("backend", ["numba", "torch"])
def test_the_env_shows_the_obstacle_points_when_asked(backend):
    cfg = CrowdNavConfig(obstacle_points=3, scene=ScenarioConfig(obstacles=(PILLAR, WALL)))
    env = CrowdNavEnv(2, 5, seed=1000, config=cfg, backend=backend)
    check_env_specs(env)
    td = env.rollout(4)
    assert td["next", "obstacle_points"].shape == (2, 4, 3, 3)
    pos = td["next", "robot_state"][..., 3:5].reshape(-1, 2).double()
    expected = nearest_edge_points(pos, *edges(PILLAR, WALL), 3).reshape(2, 4, 3, 3)
    torch.testing.assert_close(td["next", "obstacle_points"], expected.float(), atol=1e-5, rtol=0)
    assert "obstacle_points" not in CrowdNavEnv(2, 5).observation_spec.keys()
