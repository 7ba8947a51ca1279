#!/usr/bin/env python3
"""Environment steps per second from Python, in one run on one machine.

    pip install ./crates/python mujoco==4.0.1
    cargo build --release                        # export-mjcf
    python3 benches/python_env.py [--seconds 3]

Prints, each as a ratio against a reference measured in the same run:

- `serpens/Sidewinding-v0` (the Gymnasium environment, its default CPG
  action, 0.1 s control steps of 24 physics steps) against a MuJoCo-backed
  environment of the same robot (`serpens export-mjcf sidewinding`, Python
  `mujoco` stepping the same 24 frames per control step with its joints'
  targets as the action, observing `qpos`, `qvel`), and against gymnasium's
  `Swimmer-v5` (4 frames of 0.01 s per step) for orientation;
- the Python overhead of `env.step` (the gymnasium wrappers and the
  conversions) as a fraction of the native step (`serpens.Environment.step`
  called directly), the median of 5 alternating rounds;
- the vector environment's control steps per second at N = 1, 8, 64 with 1
  and 2 threads, and its speed-up on 2 threads (rounds alternate, so that a
  virtual machine's drifting second core moves both alike).
"""
import argparse
import os
import subprocess
import tempfile
import time

import gymnasium
import numpy as np

import serpens


def rate(step, seconds):
    """Calls of `step` per second over about `seconds` of wall time (after a warm-up call)."""
    step()
    n, began = 0, time.perf_counter()
    while time.perf_counter() - began < seconds:
        step()
        n += 1
    return n / (time.perf_counter() - began)


class MujocoSnake:
    """The exported robot in MuJoCo as a minimal environment: the action sets every joint's
    position target, a step is `frames` `mj_step`s, the observation is `qpos` and `qvel`."""

    def __init__(self, xml, frames):
        import mujoco
        self.mujoco = mujoco
        self.model = mujoco.MjModel.from_xml_path(xml)
        self.data = mujoco.MjData(self.model)
        self.frames = frames

    def step(self, action):
        self.data.ctrl[:] = action
        self.mujoco.mj_step(self.model, self.data, nstep=self.frames)
        return np.concatenate([self.data.qpos, self.data.qvel])


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seconds", type=float, default=3.0, help="wall time per measurement")
    p.add_argument("--serpens", default=os.path.join(os.environ.get("CARGO_TARGET_DIR", "target"), "release", "serpens"))
    a = p.parse_args()

    env = gymnasium.make("serpens/Sidewinding-v0")
    env.reset(seed=0)
    action = env.unwrapped.scene_action
    frames = round(env.unwrapped.definition.control_dt / env.unwrapped.definition.dt)

    def gym_step():
        if env.step(action)[3]:
            env.reset()

    native = env.unwrapped._env

    def native_step():
        if native.step(action)[3]:
            native.reset(0)

    # Alternating rounds, the median of each: the two differ by less than the machine drifts.
    rounds = [(rate(gym_step, a.seconds / 3), rate(native_step, a.seconds / 3)) for _ in range(5)]
    ours = sorted(r[0] for r in rounds)[2]
    raw = sorted(r[1] for r in rounds)[2]
    print(f"serpens/Sidewinding-v0: {ours:.0f} steps/s ({frames} physics steps each); "
          f"the native step alone {raw:.0f} steps/s")
    print(f"Python overhead per env.step: {raw / ours - 1:.1%} of the native step")

    with tempfile.TemporaryDirectory() as tmp:
        xml = os.path.join(tmp, "sidewinding.xml")
        subprocess.run([a.serpens, "export-mjcf", "sidewinding", "-o", xml], check=True)
        mj = MujocoSnake(xml, frames)
        targets = np.zeros(mj.model.nu)
        theirs = rate(lambda: mj.step(targets), a.seconds)
    print(f"MuJoCo, the exported robot, {frames} frames a step: {theirs:.0f} steps/s; "
          f"serpens / MuJoCo = {ours / theirs:.2f}")
    try:
        swimmer = gymnasium.make("Swimmer-v5")
        swimmer.reset(seed=0)
        zero = np.zeros(swimmer.action_space.shape)
        swim = rate(lambda: swimmer.step(zero), a.seconds)
        print(f"gymnasium Swimmer-v5 (3 links, 4 frames a step): {swim:.0f} steps/s; serpens / Swimmer = {ours / swim:.3f}")
    except Exception as e:  # gymnasium's MuJoCo extras missing
        print(f"Swimmer-v5 not measured: {e}")

    print("vector environment, control steps per second (N worlds × steps/s), "
          "the median of 5 rounds alternating 1 and 2 threads:")
    for n in (1, 8, 64):
        batches = {}
        for threads in (1, 2):
            envs = gymnasium.make_vec("serpens/Sidewinding-v0", num_envs=n, vectorization_mode="vector_entry_point",
                                      threads=threads)
            envs.reset(seed=0)
            batches[threads] = envs
        actions = np.tile(action, (n, 1))
        rounds = [{t: n * rate(lambda: batches[t].step(actions), a.seconds / 5) for t in (1, 2)} for _ in range(5)]
        median = {t: sorted(r[t] for r in rounds)[2] for t in (1, 2)}
        ratios = sorted(r[2] / r[1] for r in rounds)
        print(f"  N = {n:2d}: 1 thread {median[1]:6.0f}, 2 threads {median[2]:6.0f}; "
              f"2 / 1 threads {ratios[2]:.2f}× (rounds {ratios[0]:.2f}–{ratios[-1]:.2f}×)")

if __name__ == "__main__":
    main()
