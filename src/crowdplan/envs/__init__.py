"""The only Gymnasium code: the env, its vector form, rewards, the action set and rendering.

Importing this package registers the ids (string entry points, so nothing heavy loads here)::

    import crowdplan.envs, gymnasium
    env = gymnasium.make("crowdplan/CircleCrossing-v0")
    envs = gymnasium.make_vec("crowdplan/CircleCrossing-v0", num_envs=64, vectorization_mode="vector_entry_point")
"""

from gymnasium.envs.registration import register, registry

ENV_IDS = {"crowdplan/CircleCrossing-v0": "circle_crossing", "crowdplan/SquareCrossing-v0": "square_crossing"}

for _id, _scenario in ENV_IDS.items():
    if _id not in registry:  # re-imports (reloads, notebooks) must not re-register
        register(
            id=_id,
            entry_point="crowdplan.envs.crowd_env:CrowdNavEnv",
            vector_entry_point="crowdplan.envs.vector_env:CrowdNavVectorEnv",
            kwargs={"scenario": _scenario},
        )
