"""``role=robot``: the robot car, running a learned (or any registered) policy."""

from __future__ import annotations

import numpy as np
import torch
from omegaconf import DictConfig

from sgnav.bridge.car import CarNode
from sgnav.bridge.messages import FLOAT32_ARRAY, ODOMETRY, CarState, encode_attention, encode_state
from sgnav.bridge.node import ROBOT, key


class RobotNode(CarNode):
    """The robot car: runs a registered policy (SG-HDRL from a checkpoint, or e.g. ``orca``) with its
    own T+1 history, and publishes its current subgoal on ``sgnav/robot/subgoal`` (Odometry pose) and its
    attention over the humans on ``sgnav/robot/attention`` (Float32MultiArray, one weight per human car in
    the fleet's order), where the policy has them."""

    def __init__(self, cfg: DictConfig, car_id: str = ROBOT) -> None:
        from sgnav.bridge.policy_step import PolicyStepper

        super().__init__(cfg, car_id)
        torch.set_num_threads(1)
        self.stepper = PolicyStepper(cfg.policy, cfg.env, cfg.checkpoint)
        self.goal = np.array(self.env.scene.robot_goal)

    def setup(self) -> None:
        self.subgoal_pub = self.publisher(key(self.car_id, "subgoal"), ODOMETRY, control=False)
        self.attention_pub = self.publisher(key(self.car_id, "attention"), FLOAT32_ARRAY, control=False)
        super().setup()

    def warm_up(self) -> None:
        super().warm_up()
        self.stepper.reset()

    def decide(self, own: CarState, others: dict[str, CarState]) -> tuple[float, float]:
        cfg = self.env
        robot = [*self.goal, cfg.robot_v_pref, own.x, own.y, own.vx, own.vy, cfg.scene.robot_radius]
        humans = [[others[c].x, others[c].y, others[c].vx, others[c].vy, cfg.scene.human_radius] for c in self.cars[1:]]
        vel = self.stepper.step(np.array(robot), np.array(humans).reshape(-1, 5))
        if self.stepper.subgoal is not None:
            sx, sy = self.stepper.subgoal
            self.subgoal_pub.put(encode_state(CarState(self.car_id, max(self.clock.now(), 0.0), sx, sy, 0.0, 0.0)))
        weights = self.stepper.attention()
        if weights is not None:
            self.attention_pub.put(encode_attention(weights))
        return vel
