"""ObstacleNodes: the obstacle points appended to the humans as static humans of radius 0."""

from __future__ import annotations

import pytest
import torch
from torchrl.envs import Compose, TransformedEnv, check_env_specs

from sgnav.envs import CrowdNavEnv, human_history
from sgnav.envs.transforms import NextHumanStates, ObstacleNodes
from sgnav.sim.config import CrowdNavConfig
from sgnav.sim.scenarios import ScenarioConfig

# Two walls, x = +-1.5 m for |y| <= 6 m (the corridor's, as segments), and a pillar off the robot's line.
WALLS = (((-1.5, -6.0), (-1.5, 6.0)), ((1.5, -6.0), (1.5, 6.0)))
PILLAR = ((3.0, 3.0), (3.6, 3.0), (3.6, 3.6), (3.0, 3.6))


def env(num_envs: int, k: int, *transforms, obstacles=WALLS, num_humans: int = 5):
    cfg = CrowdNavConfig(scene=ScenarioConfig(obstacles=obstacles), obstacle_points=k)
    base = CrowdNavEnv(num_envs, num_humans, seed=1000, config=cfg)
    return TransformedEnv(base, Compose(*transforms)) if transforms else base


def test_specs_hold_with_the_history_and_the_next_states():
    check_env_specs(env(3, 4, ObstacleNodes(), human_history(3)))
    check_env_specs(env(3, 4, NextHumanStates(), ObstacleNodes()))


def test_the_points_follow_the_humans_as_static_humans_of_radius_zero():
    e = env(2, 4, NextHumanStates(), ObstacleNodes())
    td = e.reset()
    base = env(2, 4).reset()  # the same seeds: the same episodes
    assert td["human_states"].shape == (2, 9, 5) and td["human_mask"].shape == (2, 9)
    torch.testing.assert_close(td["human_states"][:, :5], base["human_states"])
    torch.testing.assert_close(td["human_states_true"], base["human_states"])
    # The robot starts at (0, -4): the walls' closest points are (+-1.5, -4), equally near; two edges only,
    # so two padding rows.
    points = td["human_states"][:, 5:]
    torch.testing.assert_close(points[:, :2, 0].sort(-1).values, torch.tensor([[-1.5, 1.5]] * 2))
    torch.testing.assert_close(points[:, :2, 1], torch.full((2, 2), -4.0))
    assert not points[:, :, 2:].any() and not points[:, 2:].any()
    assert td["human_mask"][:, 5:].tolist() == [[True, True, False, False]] * 2
    torch.testing.assert_close(td["human_next_states"][:, 5:], td["human_states"][:, 5:])  # points stay put
    td["action"] = torch.zeros(2, dtype=torch.long)  # stop
    nxt = e.step(td)["next"]
    torch.testing.assert_close(nxt["human_states"][:, 5:], td["human_states"][:, 5:])


def test_a_pillar_is_seen_by_the_edges_nearest_to_the_robot():
    e = env(1, 2, ObstacleNodes(), obstacles=(PILLAR,), num_humans=1)
    points = e.reset()["human_states"][0, 1:]
    # From (0, -4) the pillar's bottom edge y = 3 and left edge x = 3 are nearest, both at the corner (3, 3).
    torch.testing.assert_close(points[:, :2], torch.tensor([[3.0, 3.0], [3.0, 3.0]]))


def test_without_obstacle_points_it_says_what_to_set():
    with pytest.raises(ValueError, match="env.obstacle_points > 0"):
        _ = env(1, 0, ObstacleNodes()).observation_spec
    with pytest.raises(ValueError, match="env.obstacle_points > 0"):
        env(1, 0, ObstacleNodes()).reset()


def test_a_padding_point_changes_no_network_output():
    from sgnav.models import STGANetQ

    torch.manual_seed(0)
    e = env(2, 4, ObstacleNodes(), human_history(3))
    td = e.reset()
    net = STGANetQ(81)
    q = net(td["robot_state"], td["human_history"], td["human_history_mask"])
    moved = td["human_history"].clone()
    moved[..., 7:, :] = torch.randn_like(moved[..., 7:, :]) * 5  # the two padding rows
    torch.testing.assert_close(net(td["robot_state"], moved, td["human_history_mask"]), q)
    real = td["human_history"].clone()
    real[..., 5, 0] += 0.5  # a real point moved: the output moves
    assert not torch.allclose(net(td["robot_state"], real, td["human_history_mask"]), q)
