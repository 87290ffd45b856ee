"""shepherd_core: the ROS-free core of shepherd (physics, selection, controllers, env, training, evaluation).

Importing the package registers the Gymnasium env :data:`DRIVING_ENV_ID`, so
``gymnasium.make("shepherd_core:shepherd/Driving-v0")`` works from a fresh interpreter.
"""

from __future__ import annotations

DRIVING_ENV_ID = "shepherd/Driving-v0"


def register_envs() -> None:
    """Register the 1H-1T driving env with Gymnasium (idempotent)."""
    from gymnasium.envs.registration import register, registry

    if DRIVING_ENV_ID not in registry:
        register(id=DRIVING_ENV_ID, entry_point="shepherd_core.driving_env:DrivingEnv")


try:
    register_envs()
except ImportError:  # gymnasium missing: the physics still works
    pass
