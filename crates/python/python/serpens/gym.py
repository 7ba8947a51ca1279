"""Gymnasium environments of serpens' presets, driven through the CPG.

Each registered id (``serpens/Sidewinding-v0``, …, see ``ENVIRONMENTS``) is
a :class:`SerpensEnv` of one preset scene; ``gymnasium.make_vec(id,
num_envs=N, vectorization_mode="vector_entry_point")`` gives a
:class:`SerpensVectorEnv`, which steps its N worlds in Rust across threads
in one call.

Per control step (``control_dt``, default 0.1 s, a whole number of physics
steps):

- **action** (``action="cpg"``, the default): the CPG's high-level
  parameters, each clipped to its bounds and moved there over the control
  step on the paper's sigmoid, as a scene's transition moves it. By default:
  the frequency of every unit together in ``[f/2, 2f]``; per unit its
  amplitude in ``[0, max(2A, 0.2)]`` (within the joint limit), its offset in
  ``[-0.3, 0.3]`` rad and, with two joints or more, its lag in ``[-pi, pi]``;
  per rhythm coupling its phase bias in ``[-pi, pi]`` (each range widened to
  hold the scene's value). ``parameters=[('Unit("yaw", Amplitude)', 0.2,
  1.0), ...]`` chooses others (any parameter a scene names, or
  ``Every(Frequency)``). ``env.unwrapped.scene_action`` keeps the preset's gait.
  ``action="joints"``: every joint's target angle (rad, within the joint
  limit), the CPG's commands overridden.
- **observation**: joint angles and velocities, the head's orientation
  quaternion ``(qw, qx, qy, qz)``, the COM velocity over the last control
  step (m/s) and, with ``observe_phases=True``, ``sin`` and ``cos`` of every
  rhythm and pattern neuron's phase (``env.unwrapped.observation_names``).
- **reward**: ``forward_weight * ds/dt - energy_weight * dE/dt``: ``ds`` the
  COM's progress along ``target_heading`` (rad from +x; default ``None``:
  away from where the episode started), ``dE`` the joints' mechanical work
  ``sum |tau * dq/dt| * dt`` over the step (J). Defaults 1.0 per m/s and
  0.01 per W.
- **terminated** when the physics or the CPG fails (``info["fault"]`` says
  when and where); **truncated** after ``episode_seconds`` (default 20 s).
- ``reset(seed=...)``: the rhythm neurons start at the scene's phases plus a
  uniform draw in ``±reset_noise`` rad (default 0.1); the same seed gives the
  same trajectory, bit for bit.
- ``render_mode="rgb_array"``: a top and a side view of the links
  (``render_size``, default 640 × 320); ``render_mode="rerun"``: each
  episode streams to a Rerun viewer (``rerun_url``, default
  ``rerun+http://127.0.0.1:9876/proxy``) and/or records to ``rerun_path``.
"""

import numpy as np
import gymnasium
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ._native import EnvSpec, Environment, EnvironmentBatch

#: Registered ids and their preset scenes: the 3D gaits and the terrains.
ENVIRONMENTS = {
    "serpens/Sidewinding-v0": "sidewinding",
    "serpens/Sidewinding2x10-v0": "sidewinding_2x10",
    "serpens/LateralRolling-v0": "lateral_rolling",
    "serpens/LateralUndulation-v0": "lateral_undulation",
    "serpens/VerticalUndulation-v0": "vertical_undulation",
    "serpens/CircularTravellingWave-v0": "circular_travelling_wave",
    "serpens/Spinning-v0": "spinning",
    "serpens/ThreeUnits-v0": "three_units",
    "serpens/RollingToSidewinding-v0": "rolling_to_sidewinding",
    "serpens/TerrainRough-v0": "terrain_rough",
    "serpens/TerrainSlope-v0": "terrain_slope",
    "serpens/TerrainPegs-v0": "terrain_pegs",
    "serpens/Swimming-v0": "swimming",
    "serpens/MudPatch-v0": "mud_patch",
}

DEFAULT_RERUN_URL = "rerun+http://127.0.0.1:9876/proxy"


def _spaces(definition):
    action = spaces.Box(np.asarray(definition.action_low), np.asarray(definition.action_high), dtype=np.float64)
    size = len(definition.observation_names)
    observation = spaces.Box(-np.inf, np.inf, shape=(size,), dtype=np.float64)
    return action, observation


def _seed(rng):
    return int(rng.integers(0, 2**63))


class SerpensEnv(gymnasium.Env):
    """One robot of a preset (or any scene file) driven through its CPG; see the module's docs."""

    metadata = {"render_modes": ["rgb_array", "rerun"], "render_fps": 10}

    def __init__(self, scene="sidewinding", *, render_mode=None, render_size=(640, 320), rerun_url=None,
                 rerun_path=None, **options):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode = {render_mode!r}: expected one of {self.metadata['render_modes']} or None")
        self.definition = EnvSpec(scene, **options)
        self._env = Environment(self.definition)
        self.action_space, self.observation_space = _spaces(self.definition)
        self.metadata = dict(self.metadata, render_fps=1.0 / self.definition.control_dt)
        self.render_mode = render_mode
        self.render_size = tuple(render_size)
        self.rerun_url = rerun_url if rerun_url is not None or rerun_path is not None else DEFAULT_RERUN_URL
        self.rerun_path = rerun_path

    @property
    def scene_action(self):
        """The action that keeps the scene's own gait."""
        return np.asarray(self.definition.scene_action)

    @property
    def action_names(self):
        return list(self.definition.action_names)

    @property
    def observation_names(self):
        return list(self.definition.observation_names)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        observation = self._env.reset(seed if seed is not None else _seed(self.np_random))
        if self.render_mode == "rerun":
            self._env.record(self.rerun_path, connect=self.rerun_url)
        return observation, {"time": self._env.time}

    def step(self, action):
        action = np.asarray(action, dtype=np.float64).reshape(-1)
        observation, reward, terminated, truncated, fault = self._env.step(action)
        info = {"time": self._env.time}
        if fault is not None:
            info["fault"] = fault
        return observation, reward, terminated, truncated, info

    def render(self):
        if self.render_mode == "rgb_array":
            return self._env.render_rgb(*self.render_size)
        return None

    def close(self):
        self._env.close()


class SerpensVectorEnv(VectorEnv):
    """``num_envs`` worlds of one scene stepped in Rust across ``threads`` threads (default: every
    core) in one call, with Gymnasium's next-step autoreset: the step after an episode ends
    starts the next (its observation, reward 0, neither flag set) and ignores that world's action."""

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, scene="sidewinding", num_envs=1, *, threads=None, render_mode=None, **options):
        if render_mode is not None:
            raise ValueError("the vector environment does not render; render one SerpensEnv instead")
        self.definition = EnvSpec(scene, **options)
        self._batch = EnvironmentBatch(self.definition, num_envs, threads)
        self.num_envs = num_envs
        self.single_action_space, self.single_observation_space = _spaces(self.definition)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.render_mode = None

    @property
    def threads(self):
        return self._batch.threads

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        if seed is None:
            seeds = [_seed(self.np_random) for _ in range(self.num_envs)]
        elif isinstance(seed, int):
            seeds = [seed + i for i in range(self.num_envs)]
        else:
            seeds = [int(s) if s is not None else _seed(self.np_random) for s in seed]
        return self._batch.reset(seeds), {}

    def step(self, actions):
        actions = np.asarray(actions, dtype=np.float64).reshape(self.num_envs, -1)
        observations, rewards, terminated, truncated, faults = self._batch.step(actions)
        infos = {}
        if any(f is not None for f in faults):
            infos["fault"] = np.array(faults, dtype=object)
            infos["_fault"] = np.array([f is not None for f in faults])
        return observations, rewards, terminated, truncated, infos


def register_environments():
    """Register every id of ``ENVIRONMENTS`` (done on ``import serpens``)."""
    for env_id, scene in ENVIRONMENTS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(
                id=env_id,
                entry_point="serpens.gym:SerpensEnv",
                vector_entry_point="serpens.gym:SerpensVectorEnv",
                kwargs={"scene": scene},
            )
