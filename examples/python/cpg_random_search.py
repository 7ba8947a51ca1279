#!/usr/bin/env python3
"""A faster sidewinding, found from Python by random search over the CPG action.

    pip install ./crates/python
    python3 examples/python/cpg_random_search.py [--generations 6] [--population 16]

The action of `serpens/Sidewinding-v0` is the CPG's high-level parameters
(frequency, amplitudes, offsets, lags, the pitch→yaw phase bias). Each
candidate holds one action for a whole 10 s episode; its score is the
episode's return with the energy cost off: the distance its centre of mass
travels away from the start, per second. The search keeps the best action
so far and samples the next population around it (Gaussian, 10 % of each
parameter's range, shrinking by a quarter each generation); a vector
environment scores a whole population in one call per control step,
across every core. It starts from the preset's own action and prints both.
"""
import argparse

import gymnasium
import numpy as np

import serpens  # registers the environments


def scores(envs, actions, seed):
    """Each row of `actions` held for one episode of its world: the mean speed (m/s)."""
    envs.reset(seed=seed)
    total = np.zeros(len(actions))
    done = np.zeros(len(actions), dtype=bool)
    steps = 0
    while not done.all():
        _, rewards, terminated, truncated, _ = envs.step(actions)
        total += np.where(done, 0.0, rewards)
        done |= terminated | truncated
        steps += 1
    return total / steps


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--generations", type=int, default=6)
    p.add_argument("--population", type=int, default=16)
    p.add_argument("--seed", type=int, default=1)
    a = p.parse_args()
    envs = gymnasium.make_vec("serpens/Sidewinding-v0", num_envs=a.population, vectorization_mode="vector_entry_point",
                              energy_weight=0.0, episode_seconds=10.0)
    space = envs.single_action_space
    names = envs.unwrapped.definition.action_names
    preset = np.asarray(envs.unwrapped.definition.scene_action)
    best, best_score = preset, scores(envs, np.tile(preset, (a.population, 1)), a.seed)[0]
    print(f"preset: {best_score * 1000:.1f} mm/s")
    rng = np.random.default_rng(a.seed)
    sigma = 0.1 * (space.high - space.low)
    for generation in range(a.generations):
        candidates = np.clip(best + sigma * rng.standard_normal((a.population, best.size)), space.low, space.high)
        candidates[0] = best  # the best so far, re-scored on this generation's starts
        found = scores(envs, candidates, a.seed)
        i = int(np.argmax(found))
        if found[i] > best_score:
            best, best_score = candidates[i], found[i]
        sigma *= 0.75
        print(f"generation {generation + 1}: best {found[i] * 1000:.1f} mm/s, so far {best_score * 1000:.1f} mm/s")
    print("best action:")
    for name, value, start in zip(names, best, preset):
        print(f"  {name:40s} {value:8.4f}   (preset {start:.4f})")


if __name__ == "__main__":
    main()
