"""sparsevis: TorchRL components for perceptual legged locomotion from sparse depth rays.

- ``sparsevis.envs``: ANYmal B composer task with an 11-ray fan, served as a batched TorchRL env
- ``sparsevis.transforms``: RayClip, RayNoise, RayAblation (any TorchRL env)
- ``sparsevis.curriculum``: the paper's stages and task sampler
- ``sparsevis.train`` / ``sparsevis.evaluate``: Hydra apps
"""

__version__ = "0.1.0"


def load_policy(path):
    """Load a policy file or training checkpoint (see ``sparsevis.policy.load_policy``)."""
    from sparsevis.policy import load_policy as _load

    return _load(path)


__all__ = ["load_policy", "__version__"]
