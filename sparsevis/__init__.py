"""sparsevis: TorchRL components for perceptual legged locomotion from sparse depth rays.

- ``sparsevis.envs``: ANYmal B composer task with an 11-ray fan, served as a batched TorchRL env
- ``sparsevis.transforms``: RayClip, RayNoise, RayAblation (any TorchRL env)
- ``sparsevis.curriculum``: the paper's stages and task sampler
- ``sparsevis.train`` / ``sparsevis.evaluate``: Hydra apps
- ``sparsevis.export``: a policy as one ONNX / TorchScript graph
- ``sparsevis.gym_env``: the env behind the Gymnasium API (``GYM_ENV_ID``)
"""

__version__ = "0.1.0"


def load_policy(path):
    """Load a policy file or training checkpoint (see ``sparsevis.policy.load_policy``)."""
    from sparsevis.policy import load_policy as _load

    return _load(path)


#: The Gymnasium id of the locomotion env (``sparsevis.gym_env``), registered on import where
#: gymnasium is installed (the ``gym`` extra): ``gymnasium.make("sparsevis/AnymalB-v0")``.
GYM_ENV_ID = "sparsevis/AnymalB-v0"


def _register_gymnasium() -> None:
    from importlib.util import find_spec

    if find_spec("gymnasium") is None:
        return
    import gymnasium

    if GYM_ENV_ID not in gymnasium.registry:  # string entry points: nothing heavy is imported here
        gymnasium.register(
            GYM_ENV_ID,
            entry_point="sparsevis.gym_env:AnymalBEnv",
            vector_entry_point="sparsevis.gym_env:AnymalBVectorEnv",
        )


_register_gymnasium()

__all__ = ["load_policy", "GYM_ENV_ID", "__version__"]
