"""Obstacle scenes in the Gymnasium envs: the structured observation's obstacle rows and the env checks."""

import warnings

import numpy as np
from gymnasium.utils.env_checker import check_env

from crowdplan.config import config_from_dict
from crowdplan.envs.crowd_env import CrowdNavEnv
from crowdplan.envs.vector_env import CrowdNavVectorEnv
from crowdplan.sim.obstacles import point_segment_distance
from crowdplan.types import H_PX, H_PY

CORRIDOR = {"world": {"scene": "corridor", "observed_obstacles": 3}, "sim": {"n_humans": 3}}


def test_check_env_passes_in_an_obstacle_scene_with_mixed_humans():
    cfg = config_from_dict(
        {
            "world": {
                "scene": "room",
                "human_models": ["social_force", "standing"],
                "model_shares": [0.5, 0.5],
                "human_v_pref_range": [0.5, 1.4],
            },
            "sim": {"n_humans": 4},
        }
    )
    for observation in ("flat", "structured"):
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            check_env(CrowdNavEnv(cfg, observation=observation), skip_render_check=True)


def test_obstacle_rows_are_the_nearest_edge_points_at_rest():
    env = CrowdNavEnv(config_from_dict(CORRIDOR), observation="structured", phase="test")
    obs, _ = env.reset(seed=0)
    assert obs["obstacles"].shape == (3, 5) and obs["obstacle_mask"].tolist() == [1.0, 1.0, 1.0]
    segs = env.state.slot_segments(0)
    robot = env.state.robot_pos[0]
    nearest = np.sort(point_segment_distance(robot, segs))[:3]
    seen = np.linalg.norm(obs["obstacles"][:, [H_PX, H_PY]] - robot, axis=1)
    np.testing.assert_allclose(seen, nearest, atol=1e-5)
    assert not obs["obstacles"][:, 2:].any()  # zero velocity and radius
    flat = CrowdNavEnv(config_from_dict(CORRIDOR), observation="flat").reset(seed=0)[0]
    assert flat.shape == (9 + 5 * 3,)  # the paper's joint state has no obstacles


def test_open_worlds_have_no_obstacle_rows_and_vector_envs_carry_them():
    obs, _ = CrowdNavEnv(config_from_dict({"sim": {"n_humans": 3}}), observation="structured").reset(seed=0)
    assert set(obs) == {"robot", "humans", "mask"}
    venv = CrowdNavVectorEnv(3, config_from_dict(CORRIDOR), observation="structured")
    obs, _ = venv.reset(seed=1)
    assert obs["obstacles"].shape == (3, 3, 5) and venv.single_observation_space["obstacles"].contains(
        obs["obstacles"][0]
    )
    obs, *_ = venv.step(np.zeros(3, dtype=np.int64))
    assert obs["obstacle_mask"].all()


def test_rgb_array_render_draws_the_walls():
    grey = []
    for world in ({"scene": "corridor"}, {}):
        env = CrowdNavEnv(config_from_dict({"world": world, "sim": {"n_humans": 2}}), render_mode="rgb_array")
        env.reset(seed=0)
        frame = env.render()
        grey.append(int((frame.reshape(-1, 3) == [0x44, 0x44, 0x44]).all(axis=1).sum()))
        env.close()
    assert grey[0] > 200 and grey[1] < 20  # an open scene has a stray antialiased pixel or two of that grey
