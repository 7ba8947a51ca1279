"""The Python package against what it must agree with: the command line's CSV and
messages, Gymnasium's own environment checker, N single environments, a Python thread."""

import os
import pathlib
import subprocess
import threading

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import serpens
from serpens.gym import ENVIRONMENTS

REPO = pathlib.Path(__file__).resolve().parents[3]


def serpens_cli():
    """The command line built beside the package (`cargo build --release`)."""
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    binary = target / "release" / "serpens"
    if not binary.exists():
        pytest.fail(f"{binary} is missing: build it with `cargo build --release` (the CSV and messages are compared to it)")
    return str(binary)


@pytest.mark.parametrize("env_id", sorted(ENVIRONMENTS))
def test_gymnasiums_checker_passes_every_registered_id(env_id):
    env = gymnasium.make(env_id)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


def test_every_id_makes_a_vector_environment_through_its_entry_point():
    for env_id in ENVIRONMENTS:
        envs = gymnasium.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point")
        assert isinstance(envs, serpens.gym.SerpensVectorEnv), env_id
        observations, _ = envs.reset(seed=0)
        assert observations.shape == (2,) + envs.single_observation_space.shape
        envs.close()


def rollout(env, seed, steps):
    env.action_space.seed(seed)
    observation, _ = env.reset(seed=seed)
    trace = [observation]
    rewards = []
    for _ in range(steps):
        observation, reward, terminated, truncated, _ = env.step(env.action_space.sample())
        trace.append(observation)
        rewards.append(reward)
        assert not terminated and not truncated
    return np.array(trace), np.array(rewards)


def test_the_same_seed_gives_the_same_trajectory_bit_for_bit():
    a, ra = rollout(gymnasium.make("serpens/Sidewinding-v0"), 7, 20)
    b, rb = rollout(gymnasium.make("serpens/Sidewinding-v0"), 7, 20)
    assert np.array_equal(a, b) and np.array_equal(ra, rb)
    c, _ = rollout(gymnasium.make("serpens/Sidewinding-v0"), 8, 20)
    assert not np.array_equal(a, c), "another seed starts the CPG elsewhere"


def test_the_scene_action_keeps_the_presets_gait_and_earns_its_speed():
    env = gymnasium.make("serpens/Sidewinding-v0", energy_weight=0.0, reset_noise=0.0)
    env.reset(seed=0)
    action = env.unwrapped.scene_action
    rewards = [env.step(action)[1] for _ in range(100)]
    sim = serpens.Simulation("sidewinding", sample_hz=None)
    sim.run(10.0)
    # Away from the start over 10 s: the preset's own run covers the same distance.
    start = serpens.Simulation("sidewinding", sample_hz=None).com
    distance = np.hypot(*(sim.com - start)[:2])
    assert sum(rewards) * 0.1 == pytest.approx(distance, rel=1e-9)
    assert distance > 0.8, "sidewinding: 0.93 m in its first 10 s, start-up included"


def test_a_bad_scene_raises_value_error_with_the_command_lines_message(tmp_path):
    bad = REPO / "tests" / "bad_scenes" / "syntax_unknown_field.ron"
    with pytest.raises(ValueError) as error:
        serpens.Simulation(str(bad))
    cli = subprocess.run([serpens_cli(), "check", str(bad)], capture_output=True, text=True)
    assert cli.returncode == 2
    assert "syntax_unknown_field.ron:3:36: Unexpected field named `frequncy`" in str(error.value)
    assert cli.stderr == "".join(f"error: {line}\n" for line in str(error.value).splitlines())
    with pytest.raises(ValueError, match="nor is it a preset scene"):
        serpens.Simulation("no/such/scene.ron")
    with pytest.raises(ValueError, match="needs a scene with physics"):
        gymnasium.make("serpens/Sidewinding-v0", scene="figure8")
    sim = serpens.Simulation("sidewinding")
    with pytest.raises(ValueError, match=r"parameter `Unit\(\"yaw\", Amplitud\)`"):
        sim.set_parameter('Unit("yaw", Amplitud)', 0.3)
    with pytest.raises(ValueError, match="unknown unit|no unit"):
        sim.set_parameter('Unit("roll", Amplitude)', 0.3)
    with pytest.raises(ValueError, match="to = NaN: a parameter's new value is finite"):
        sim.set_parameter('Unit("yaw", Amplitude)', float("nan"))
    with pytest.raises(ValueError, match="a duration > 0 s"):
        sim.set_parameter('Unit("yaw", Amplitude)', 0.3, duration=0.0)
    with pytest.raises(ValueError, match="shape `cubic`"):
        sim.set_parameter('Unit("yaw", Amplitude)', 0.3, shape="cubic")


def test_the_arrays_and_the_csv_equal_the_command_lines_run(tmp_path):
    ours, theirs = tmp_path / "python.csv", tmp_path / "cli.csv"
    sim = serpens.Simulation("sidewinding")
    sim.run(2.0)
    sim.to_csv(str(ours))
    subprocess.run([serpens_cli(), "run", "sidewinding", "--duration", "2", "--csv", str(theirs), "--no-rrd",
                    "--quiet"], check=True)
    assert ours.read_bytes() == theirs.read_bytes()
    header = theirs.read_text().splitlines()[0].split(",")
    last = np.array([float(v) for v in theirs.read_text().splitlines()[-1].split(",")])
    column = lambda name: last[header.index(name)]
    assert np.array_equal(sim.joint_angles, [column(f"joint.{j}.angle") for j in sim.joints])
    assert np.array_equal(sim.joint_velocities, [column(f"joint.{j}.velocity") for j in sim.joints])
    assert np.array_equal(sim.joint_torques, [column(f"joint.{j}.torque") for j in sim.joints])
    assert np.array_equal(sim.commands, [column(f"out.{j}") for j in sim.joints])
    assert np.array_equal(sim.com, [column("com.x"), column("com.y"), column("com.z")])
    assert sim.heading == column("heading")
    assert np.array_equal(sim.rows[-1], last)
    assert sim.link_poses.shape == (13, 7) and sim.link_velocities.shape == (13, 6)
    assert np.allclose(sim.link_poses[:, :3].mean(axis=0), sim.com, atol=1e-12)


def test_set_parameter_moves_the_gait_as_a_scene_transition_does():
    sim = serpens.Simulation("sidewinding", sample_hz=None)
    assert sim.scene_parameter('Unit("yaw", Amplitude)') != pytest.approx(0.2)
    sim.run(2.0)
    sim.set_parameter('Unit("yaw", Amplitude)', 0.2, duration=1.0)
    sim.run(3.0)
    yaw = [i for i, j in enumerate(sim.joints) if j.startswith("yaw.")]
    peak = 0.0
    for _ in range(240):  # one period at 1 Hz or more
        sim.step()
        peak = max(peak, np.abs(sim.outputs[yaw]).max())
    assert peak == pytest.approx(0.2, rel=0.05)


def test_the_vector_environment_steps_the_worlds_n_single_environments_step():
    n, seed, steps = 3, 11, 12
    envs = gymnasium.make_vec("serpens/Sidewinding-v0", num_envs=n, vectorization_mode="vector_entry_point",
                              threads=2)
    assert envs.threads == 2
    rng = np.random.default_rng(0)
    low, high = envs.single_action_space.low, envs.single_action_space.high
    actions = rng.uniform(low, high, size=(steps, n, low.size))
    batch, _ = envs.reset(seed=seed)
    trace = [batch]
    for a in actions:
        observations, _, _, _, _ = envs.step(a)
        trace.append(observations)
    for i in range(n):
        env = gymnasium.make("serpens/Sidewinding-v0")
        single = [env.reset(seed=seed + i)[0]]
        single += [env.step(a[i])[0] for a in actions]
        assert np.array_equal(np.array(single), np.array([t[i] for t in trace])), f"world {i}"


def test_the_vector_environment_autoresets_on_the_next_step():
    envs = gymnasium.make_vec("serpens/Sidewinding-v0", num_envs=2, vectorization_mode="vector_entry_point",
                              episode_seconds=0.3, observe_phases=True)
    first, _ = envs.reset(seed=3)
    action = np.tile(envs.unwrapped.definition.scene_action, (2, 1))
    flags = [envs.step(action)[3].tolist() for _ in range(3)]
    assert flags == [[False, False], [False, False], [True, True]], "truncated after 3 control steps"
    observations, rewards, terminated, truncated, _ = envs.step(action)
    assert rewards.tolist() == [0.0, 0.0] and not terminated.any() and not truncated.any()
    # A new episode's first observation: the robot at rest (its COM velocity
    # not yet measured), the CPG's phases from a seed of the world's own stream.
    vx = envs.unwrapped.definition.observation_names.index("com.vx")
    assert np.array_equal(observations[:, vx:vx + 3], np.zeros((2, 3)))
    assert not np.array_equal(observations, first)


def test_stepping_releases_the_gil():
    sim = serpens.Simulation("sidewinding", sample_hz=None)
    counter = [0]
    running = threading.Event()
    stop = threading.Event()

    def count():
        running.set()
        while not stop.is_set():
            counter[0] += 1

    thread = threading.Thread(target=count)
    thread.start()
    running.wait()
    before = counter[0]
    sim.run(3.0)
    during = counter[0] - before
    stop.set()
    thread.join()
    # Holding the GIL for the whole run, the thread would count only at the run's ends.
    assert during > 10_000, during


def test_rgb_frames_show_the_links_and_move_with_them():
    env = gymnasium.make("serpens/Sidewinding-v0", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (320, 640, 3) and frame.dtype == np.uint8
    body = np.all(frame == [31, 119, 180], axis=-1)
    assert body[:, :320].sum() > 500 and body[:, 320:].sum() > 100, "the top and the side view show links"
    for _ in range(10):
        env.step(env.unwrapped.scene_action)
    assert not np.array_equal(env.render(), frame)


def test_the_joint_mode_holds_the_joints_at_their_targets():
    env = gymnasium.make("serpens/Sidewinding-v0", action="joints")
    env.reset(seed=0)
    target = np.linspace(-0.3, 0.3, env.action_space.shape[0])
    for _ in range(20):
        observation, *_ = env.step(target)
    angles = observation[: target.size]
    assert np.abs(angles - target).max() < 0.05


def test_a_recording_is_written_and_finished(tmp_path):
    path = tmp_path / "run.rrd"
    sim = serpens.Simulation("sidewinding", sample_hz=None)
    sim.record(str(path))
    sim.run(1.0)
    assert pathlib.Path(sim.close()) == path
    assert sim.close() is None, "finished once"
    assert path.stat().st_size > 10_000
    with pytest.raises(ValueError, match="needs a file"):
        sim.record()


def test_the_rerun_render_mode_records_each_episode(tmp_path):
    path = tmp_path / "episode.rrd"
    env = gymnasium.make("serpens/Sidewinding-v0", render_mode="rerun", rerun_path=str(path))
    env.reset(seed=0)
    for _ in range(5):
        env.step(env.unwrapped.scene_action)
    env.close()
    assert path.stat().st_size > 10_000
    with pytest.raises(ValueError, match="render_mode = 'ansi'"):
        serpens.gym.SerpensEnv("sidewinding", render_mode="ansi")


def test_a_diverging_run_raises_simulation_error_with_when_and_where(tmp_path):
    scene = tmp_path / "huge.ron"
    scene.write_text('(simulation: (physics: false), units: [(name: "a", joints: 2, amplitude: 1e308)])')
    sim = serpens.Simulation(str(scene))
    with pytest.raises(serpens.SimulationError, match=r"at t = .* s: the CPG diverged: the state of mnl\.a\.\d"):
        sim.run(5.0)
    cli = subprocess.run([serpens_cli(), "run", str(scene), "--no-rrd", "--quiet"], capture_output=True, text=True)
    assert cli.returncode == 1 and "the CPG diverged" in cli.stderr


def test_the_rgb_array_environment_passes_the_checker_with_its_render():
    env = gymnasium.make("serpens/Sidewinding-v0", render_mode="rgb_array")
    check_env(env.unwrapped)


def test_a_bad_action_raises_value_error_and_leaves_the_episode_going():
    env = gymnasium.make("serpens/Sidewinding-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="an action of 3 values; this environment's has 8"):
        env.step(np.zeros(3))
    action = env.unwrapped.scene_action.copy()
    action[1] = np.nan
    with pytest.raises(ValueError, match=r'action\[1\] \(Unit\("pitch", Amplitude\)\) is NaN'):
        env.step(action)
    _, _, terminated, truncated, _ = env.step(env.unwrapped.scene_action)
    assert not terminated and not truncated
    envs = gymnasium.make_vec("serpens/Sidewinding-v0", num_envs=2, vectorization_mode="vector_entry_point")
    envs.reset(seed=0)
    actions = np.tile(env.unwrapped.scene_action, (2, 1))
    actions[1, 0] = np.inf
    with pytest.raises(ValueError, match=r"world 1: action\[0\] \(Every\(Frequency\)\) is inf"):
        envs.step(actions)
