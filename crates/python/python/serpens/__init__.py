"""serpens from Python: CPG-controlled snake robots simulated in Rust.

    >>> import serpens
    >>> sim = serpens.Simulation("sidewinding")      # a scene file or a preset's name
    >>> sim.run(5.0)                                  # the GIL is released while it steps
    >>> sim.com, sim.joint_angles                     # NumPy arrays
    >>> sim.set_parameter('Unit("yaw", Amplitude)', 0.5, duration=2.0)

Importing the package registers the Gymnasium environments
(``gymnasium.make("serpens/Sidewinding-v0")``, one per 3D gait and terrain
preset; see :mod:`serpens.gym`).
"""

from ._native import EnvSpec, Environment, EnvironmentBatch, Simulation, SimulationError, presets

__all__ = ["Simulation", "SimulationError", "presets", "EnvSpec", "Environment", "EnvironmentBatch", "gym"]

try:
    from . import gym
except ImportError as e:  # gymnasium missing: the simulation still works
    if getattr(e, "name", None) != "gymnasium":
        raise
else:
    gym.register_environments()
