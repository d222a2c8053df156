"""Tests of rivernav.dqn: network and config against the paper, TD maths, replay, learning, checkpoints."""

from __future__ import annotations

import os
import signal
from collections import deque

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from rivernav.dqn import (
    Batch,
    DQNAgent,
    DQNConfig,
    QNetwork,
    ReplayBuffer,
    checkpoint,
    evaluate,
    evaluation_seeds,
    summarize,
    train,
)
from rivernav.env import RandomPolicy
from rivernav.errors import RivernavError

torch.set_num_threads(1)


class Corridor(gym.Env):
    """A tiny seeded task: moves of -2..+2 along a line; reach +10 (goal) before -4 (land) or 30 steps."""

    observation_space = gym.spaces.Box(-1.0, 1.0, (4,), np.float32)
    action_space = gym.spaces.Discrete(5)

    def __init__(self, interrupt_at: int | None = None):
        self.interrupt_at, self.total_steps = interrupt_at, 0

    def _obs(self):
        x = self.x / 10.0
        return np.array([x, x * x, self.t / 30.0, 1.0], np.float32).clip(-1, 1)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.x, self.t = float(self.np_random.integers(-2, 3)), 0
        return self._obs(), {}

    def step(self, action):
        self.total_steps += 1
        if self.total_steps == self.interrupt_at:
            os.kill(os.getpid(), signal.SIGINT)  # as if the user pressed Ctrl-C here
        self.x += int(action) - 2 + self.np_random.normal(0.0, 0.3)
        self.t += 1
        success, land = self.x >= 10, self.x <= -4
        reward = 1.0 if success else (-1.0 if land else -0.01)
        outcome = "success" if success else "land" if land else "timeout" if self.t >= 30 else "running"
        info = {"outcome": outcome, "is_success": bool(success), "collision": "land" if land else None}
        return self._obs(), reward, bool(success or land), self.t >= 30, info


TINY = DQNConfig(hidden_sizes=(32, 32), learning_starts=100, epsilon_decay=0.95, eval_interval=200,
                 eval_episodes=5, total_steps=600, buffer_size=2_000, target_sync_interval=50)


# --- config and network against the paper ---

def test_config_defaults_are_the_papers_table_1():
    c = DQNConfig()
    paper = {"gamma": 0.9, "learning_rate": 1e-3, "epsilon_start": 0.9, "epsilon_decay": 0.995, "epsilon_min": 0.1,
             "buffer_size": 20_000, "batch_size": 32, "target_sync_interval": 200, "hidden_sizes": (256, 256),
             "init": "normal", "init_std": 0.01}
    assert {k: getattr(c, k) for k in paper} == paper
    assert c.epsilon_floor_after == 439  # 0.9 * 0.995**439 < 0.1 <= 0.9 * 0.995**438
    assert 0.9 * 0.995**438 >= 0.1 > 0.9 * 0.995**439


def test_config_rejects_bad_values():
    for bad in ({"gamma": 1.0}, {"init": "orthogonal"}, {"batch_size": 64, "buffer_size": 32},
                {"epsilon_min": 0.95}, {"epsilon_schedule": "minute"}):
        with pytest.raises(RivernavError):
            DQNConfig(**bad)
    with pytest.raises(RivernavError, match="no fields"):
        DQNConfig.from_dict({"gama": 0.9})


@pytest.mark.parametrize(("init", "std"), [("normal", lambda i, o: 0.01), ("xavier", lambda i, o: (2 / (i + o)) ** 0.5),
                                           ("he", lambda i, o: (2 / i) ** 0.5)])
def test_network_shapes_and_initial_weight_statistics(init, std):
    net = QNetwork(36, 5, (256, 256), init=init, generator=torch.Generator().manual_seed(1))
    shapes = [(layer.in_features, layer.out_features) for layer in net.linears]
    assert shapes == [(36, 256), (256, 256), (256, 5)]
    assert [type(m).__name__ for m in net.layers] == ["Linear", "ReLU", "Linear", "ReLU", "Linear"]
    for layer in net.linears:
        w = layer.weight.detach().numpy()
        expected = std(layer.in_features, layer.out_features)
        # a sample std of n normal draws has relative error ~ 1/sqrt(2n): allow 5 of those (and >= 3 %)
        tol = max(0.03, 5 / np.sqrt(2 * w.size))
        assert abs(w.std() / expected - 1) < tol, (layer, w.std(), expected)
        assert abs(w.mean()) < 5 * expected / np.sqrt(w.size)
        assert not layer.bias.detach().any()
    assert net(torch.zeros(7, 36)).shape == (7, 5)


def test_network_init_is_seeded():
    a, b, c = (QNetwork(36, 5, generator=torch.Generator().manual_seed(s)) for s in (3, 3, 4))
    assert all(torch.equal(x, y) for x, y in zip(a.parameters(), b.parameters(), strict=True))
    assert not torch.equal(a.linears[0].weight, c.linears[0].weight)


# --- TD update, replay, exploration ---

def _fixed_batch(rng, n=32, obs_dim=36, terminated=None):
    return Batch(rng.uniform(-1, 1, (n, obs_dim)).astype(np.float32), rng.integers(0, 5, n),
                 rng.normal(0, 1, n).astype(np.float32), rng.uniform(-1, 1, (n, obs_dim)).astype(np.float32),
                 rng.random(n) < 0.3 if terminated is None else terminated, np.zeros(n, bool))


def test_one_learning_step_reduces_the_td_loss_on_its_batch():
    agent = DQNAgent(36, 5, DQNConfig(), seed=0)
    batch = _fixed_batch(np.random.default_rng(0))
    before = agent.td_loss(batch).item()
    assert agent.learn(batch) == pytest.approx(before)
    assert agent.td_loss(batch).item() < before


def test_td_target_bootstraps_on_truncation_not_on_termination():
    agent = DQNAgent(4, 5, DQNConfig(hidden_sizes=(8,), init="he"), seed=0)
    rng = np.random.default_rng(1)
    obs, next_obs = rng.uniform(-1, 1, (2, 4)).astype(np.float32), rng.uniform(-1, 1, (2, 4)).astype(np.float32)
    buffer = ReplayBuffer(2, 4)
    buffer.add(obs[0], 1, 0.5, next_obs[0], terminated=True, truncated=False)
    buffer.add(obs[1], 1, 0.5, next_obs[1], terminated=False, truncated=True)
    batch = Batch(*(getattr(buffer, n) for n in ("obs", "actions", "rewards", "next_obs", "terminated", "truncated")))
    q_online = agent.q_values(obs)[:, 1]
    q_next = agent.q_values(next_obs).max(axis=1)  # target == online before the first sync
    expected_targets = np.array([0.5, 0.5 + 0.9 * q_next[1]])
    assert abs(q_next[1]) > 1e-3  # so the two readings differ measurably
    expected_loss = np.mean((q_online - expected_targets) ** 2)
    assert agent.td_loss(batch).item() == pytest.approx(expected_loss, rel=1e-5)


def test_target_network_syncs_every_200_gradient_steps():
    agent = DQNAgent(36, 5, DQNConfig(), seed=0)
    batch = _fixed_batch(np.random.default_rng(2))
    first_target = agent.target.linears[0].weight.clone()
    for _ in range(199):
        agent.learn(batch)
    assert torch.equal(agent.target.linears[0].weight, first_target)
    agent.learn(batch)
    assert torch.equal(agent.target.linears[0].weight, agent.online.linears[0].weight)


@settings(max_examples=30, deadline=None)
@given(capacity=st.integers(1, 6), flags=st.lists(st.tuples(st.booleans(), st.booleans()), min_size=0, max_size=15))
def test_replay_buffer_keeps_the_last_transitions_with_their_flags(capacity, flags):
    buffer, model = ReplayBuffer(capacity, 3), deque(maxlen=capacity)
    for i, (term, trunc) in enumerate(flags):
        buffer.add(np.full(3, i), i % 5, float(i), np.full(3, i + 1), term, trunc)
        model.append((i, term, trunc))
    assert len(buffer) == len(model)
    stored = sorted(zip(buffer.rewards[: len(buffer)].astype(int), buffer.terminated[: len(buffer)],
                        buffer.truncated[: len(buffer)], strict=True))
    assert stored == sorted(model)
    if model:
        batch = buffer.sample(64, np.random.default_rng(0))
        by_id = {i: (te, tr) for i, te, tr in model}
        assert all(by_id[int(r)] == (te, tr) for r, te, tr in zip(batch.rewards, batch.terminated, batch.truncated,
                                                                  strict=True))
        assert np.array_equal(batch.next_obs[:, 0], batch.obs[:, 0] + 1)


def test_epsilon_decays_per_step_by_default_and_per_episode_on_request():
    stepwise = DQNAgent(4, 5, DQNConfig(hidden_sizes=(8,)), seed=0)
    for _ in range(3):
        stepwise.observe(np.zeros(4), 0, 0.0, np.zeros(4), False, False)
    stepwise.end_episode()
    assert stepwise.epsilon == pytest.approx(0.9 * 0.995**3)
    for _ in range(500):
        stepwise.observe(np.zeros(4), 0, 0.0, np.zeros(4), False, False)
    assert stepwise.epsilon == pytest.approx(0.1)
    episodic = DQNAgent(4, 5, DQNConfig(hidden_sizes=(8,), epsilon_schedule="episode"), seed=0)
    for _ in range(10):
        episodic.observe(np.zeros(4), 0, 0.0, np.zeros(4), False, False)
    assert episodic.epsilon == 0.9
    for _ in range(2):
        episodic.end_episode()
    assert episodic.epsilon == pytest.approx(0.9 * 0.995**2)


# --- learning ---

def test_short_training_run_beats_the_random_policy_clearly():
    config = TINY.replace(total_steps=2_500, eval_interval=0, epsilon_decay=0.97)
    result = train(Corridor, config, seed=0, progress=False)
    seeds = evaluation_seeds(40)
    trained = summarize(evaluate(Corridor(), result.agent, seeds))["success_rate"]
    random = summarize(evaluate(Corridor(), RandomPolicy(5, seed=0), seeds))["success_rate"]
    assert random < 0.4
    assert trained >= 0.9 and trained > random + 0.5


# --- checkpoints ---

def _same_run(a, b):
    pd.testing.assert_frame_equal(a.episodes, b.episodes)
    pd.testing.assert_frame_equal(a.evaluations, b.evaluations)
    pd.testing.assert_frame_equal(a.finals, b.finals)
    assert a.best_step == b.best_step and len(a.finals) == 3  # TINY: three validations, all finalists
    for key, value in a.best_online.items():
        assert torch.equal(value, b.best_online[key])
    for x, y in zip(a.agent.online.parameters(), b.agent.online.parameters(), strict=True):
        assert torch.equal(x, y)


def test_resume_mid_run_gives_the_same_metrics_as_an_uninterrupted_run(tmp_path):
    whole = train(Corridor, TINY, seed=3, progress=False)
    ckpt = tmp_path / "run.pt"
    first = train(Corridor, TINY.replace(total_steps=320), seed=3, checkpoint_path=ckpt, progress=False)
    assert first.steps == 320 and len(first.episodes) < len(whole.episodes)
    assert len(checkpoint.load(ckpt)["loop"]["actions"]) > 0  # cut mid-episode: the replay path is exercised
    resumed = train(Corridor, TINY, seed=3, checkpoint_path=ckpt, resume=True, progress=False)
    _same_run(whole, resumed)
    assert len(whole.evaluations) == 3 and whole.best_step > 0


def test_ctrl_c_saves_a_checkpoint_that_resumes_exactly(tmp_path):
    whole = train(Corridor, TINY, seed=4, progress=False)
    ckpt, metrics = tmp_path / "run.pt", tmp_path / "metrics.csv"
    with pytest.raises(KeyboardInterrupt, match="resume"):
        train(lambda: Corridor(interrupt_at=251), TINY, seed=4, checkpoint_path=ckpt, metrics_path=metrics,
              progress=False)
    assert len(checkpoint.load(ckpt)["loop"]["actions"]) > 0 and metrics.exists()
    resumed = train(Corridor, TINY, seed=4, checkpoint_path=ckpt, resume=True, metrics_path=metrics, progress=False)
    _same_run(whole, resumed)
    pd.testing.assert_frame_equal(pd.read_csv(metrics), whole.episodes.assign(
        collision=whole.episodes.collision.replace("", np.nan)), check_dtype=False)


def test_saved_agent_loads_and_acts_identically(tmp_path):
    agent = DQNAgent(36, 5, DQNConfig(init="xavier"), seed=5)
    path = agent.save(tmp_path / "agent.pt", note="test")
    loaded = DQNAgent.load(path)
    obs = np.random.default_rng(0).uniform(-1, 1, (20, 36)).astype(np.float32)
    assert np.array_equal(loaded.q_values(obs), agent.q_values(obs))
    assert loaded.config == agent.config and loaded.metadata == {"note": "test"}
    assert path.stat().st_size < 400_000  # the shipped file is the online weights only


def test_nothing_is_overwritten_without_overwrite(tmp_path):
    agent = DQNAgent(4, 5, DQNConfig(hidden_sizes=(8,)), seed=0)
    path = agent.save(tmp_path / "a.pt")
    before = path.read_bytes()
    with pytest.raises(RivernavError, match="overwrite=True"):
        DQNAgent(4, 5, DQNConfig(hidden_sizes=(16,)), seed=1).save(path)
    assert path.read_bytes() == before
    with pytest.raises(RivernavError, match="resume=True"):
        train(Corridor, TINY.replace(total_steps=10), checkpoint_path=path, progress=False)
    assert path.read_bytes() == before
    DQNAgent(4, 5, DQNConfig(hidden_sizes=(16,)), seed=1).save(path, overwrite=True)
    assert DQNAgent.load(path).config.hidden_sizes == (16,)


def test_corrupt_or_mismatched_checkpoints_give_clear_errors(tmp_path):
    ckpt = tmp_path / "run.pt"
    train(Corridor, TINY.replace(total_steps=120, eval_interval=0), seed=0, checkpoint_path=ckpt, progress=False)
    truncated = tmp_path / "truncated.pt"
    truncated.write_bytes(ckpt.read_bytes()[: ckpt.stat().st_size // 2])
    with pytest.raises(RivernavError, match="corrupt"):
        DQNAgent.load(truncated)
    with pytest.raises(RivernavError, match="does not exist"):
        DQNAgent.load(tmp_path / "missing.pt")
    foreign = tmp_path / "foreign.pt"
    torch.save({"weights": torch.zeros(3)}, foreign)
    with pytest.raises(RivernavError, match="not a rivernav DQN checkpoint"):
        DQNAgent.load(foreign)
    with pytest.raises(RivernavError, match="different config"):
        train(Corridor, TINY.replace(total_steps=200, gamma=0.5), checkpoint_path=ckpt, resume=True, progress=False)
    with pytest.raises(RivernavError, match="seed"):
        train(Corridor, TINY.replace(total_steps=200, eval_interval=0), seed=1, checkpoint_path=ckpt, resume=True,
              progress=False)
    agent_file = DQNAgent(4, 5, DQNConfig(hidden_sizes=(8,)), seed=0).save(tmp_path / "agent.pt")
    with pytest.raises(RivernavError, match="'training'"):
        train(Corridor, TINY, checkpoint_path=agent_file, resume=True, progress=False)
    bigger = gym.wrappers.TransformObservation(Corridor(), lambda o: np.concatenate([o, o]),
                                               gym.spaces.Box(-1.0, 1.0, (8,), np.float32))
    with pytest.raises(RivernavError, match="obs_dim"):
        train(lambda: bigger, TINY.replace(eval_interval=0), seed=0, checkpoint_path=ckpt, resume=True,
              progress=False)


# --- RiverEnv and the command line ---

def test_agent_trains_and_acts_on_river_env(tmp_path):
    from rivernav.env import EnvConfig, RiverEnv, TrafficConfig, WorldConfig

    make_env = lambda: RiverEnv(EnvConfig(world=WorldConfig(map_name="river_bend"),  # noqa: E731
                                          traffic=TrafficConfig(n_obstacles=2)))
    config = DQNConfig(total_steps=60, learning_starts=20, eval_interval=0)
    result = train(make_env, config, seed=0, checkpoint_path=tmp_path / "run.pt", progress=False)
    assert (result.agent.obs_dim, result.agent.n_actions) == (36, 5)
    assert result.agent.gradient_steps == 60 - 32 + 1  # one per step from the first full batch (step 32) on
    agent = DQNAgent.load(result.agent.save(tmp_path / "agent.pt"))
    obs, _ = make_env().reset(seed=1)
    assert agent.act(obs, greedy=True) == result.agent.act(obs, greedy=True)


def test_cli_refuses_to_overwrite_shipped_files(tmp_path, capsys):
    from rivernav.__main__ import main

    out = tmp_path / "agent.pt"
    out.write_bytes(b"precious")
    assert main(["train", "--profile", "quick", "--out", str(out), "--no-progress"]) == 2
    assert "--overwrite" in capsys.readouterr().err and out.read_bytes() == b"precious"
    with pytest.raises(SystemExit):
        main(["train", "--profile", "nonsense"])


# ----- the train command: files only under --out, exact hints, total time ----------------------------------
@pytest.fixture
def tiny_profile(monkeypatch):
    """The quick profile shrunk to seconds: 80 steps on the bend, one evaluation episode."""
    from dataclasses import replace

    from rivernav.study import profiles

    run = profiles.TrainingRun(DQNConfig(total_steps=80, learning_starts=20, batch_size=16, eval_interval=0,
                                         checkpoint_interval=40, hidden_sizes=(16,)),
                               out="build/checkpoints/never_written.pt",
                               env={"map_name": "river_bend", "n_obstacles": 1}, test_episodes=1)
    monkeypatch.setitem(profiles.PROFILES, "quick", replace(profiles.PROFILES["quick"], training=run))
    return run


def test_train_out_keeps_every_file_of_the_run_beside_it(tmp_path, tiny_profile, capsys):
    from rivernav.__main__ import main

    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir(), b.mkdir()
    for folder in (a, b):  # same file name, different folders: no collision
        assert main(["train", "--profile", "quick", "--out", str(folder / "agent.pt"), "--no-progress"]) == 0
    for folder in (a, b):
        assert {p.name for p in folder.iterdir()} == {"agent.pt", "agent.full.pt", "agent.metrics.csv",
                                                      "agent.metrics.eval.csv", "agent.eval.json", "agent.eval.csv"}
    assert not (tmp_path.parent / "never_written.pt").exists()


def test_train_out_in_a_missing_folder_is_refused_before_training(tmp_path, tiny_profile, capsys, monkeypatch):
    from rivernav.__main__ import main
    from rivernav.study import training_run

    monkeypatch.setattr(training_run, "train", lambda *a, **k: pytest.fail("trained before checking --out"))
    assert main(["train", "--out", str(tmp_path / "nowhere" / "agent.pt"), "--no-progress"]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_an_interrupt_before_anything_was_saved_does_not_suggest_resume(tmp_path, tiny_profile, capsys, monkeypatch):
    from rivernav.__main__ import main
    from rivernav.study import training_run

    def stop(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(training_run, "train", stop)
    out = tmp_path / "agent.pt"
    assert main(["train", "--out", str(out), "--no-progress"]) == 130
    err = capsys.readouterr().err
    assert "nothing was saved" in err and "--resume" not in err and f"--out {out}" in err
    assert list(tmp_path.iterdir()) == []


def test_an_interrupted_run_hints_resume_with_its_out_and_reports_total_minutes(tmp_path, tiny_profile, capsys,
                                                                                 monkeypatch):
    from rivernav.__main__ import main
    from rivernav.study import training_run

    real_train = training_run.train

    def train_then_stop(*args, **kwargs):
        real_train(*args, **{**kwargs, "progress": False})  # writes the resumable checkpoint
        raise KeyboardInterrupt("training stopped")

    monkeypatch.setattr(training_run, "train", train_then_stop)
    out = tmp_path / "agent.pt"
    assert main(["train", "--out", str(out), "--no-progress"]) == 130
    err = capsys.readouterr().err
    assert f"--out {out} --resume" in err
    monkeypatch.setattr(training_run, "train", real_train)
    assert main(["train", "--out", str(out), "--resume", "--no-progress"]) == 0
    assert "all parts of the resumed run" in capsys.readouterr().out
    data = checkpoint.load(tmp_path / "agent.full.pt")
    assert data["loop"]["wall_seconds"] > 0  # the first part's time is kept in the run's state


def test_resume_without_a_checkpoint_is_refused(tmp_path, tiny_profile, capsys):
    from rivernav.__main__ import main

    assert main(["train", "--out", str(tmp_path / "agent.pt"), "--resume", "--no-progress"]) == 2
    assert "nothing to resume" in capsys.readouterr().err


# ----- checkpoints that cannot drive the env, bad configs ---------------------------------------------------
def _agent_file(tmp_path, obs_dim=36, n_actions=5, nan=False):
    agent = DQNAgent(obs_dim, n_actions, DQNConfig(hidden_sizes=(8,)), seed=0)
    if nan:
        with torch.no_grad():
            next(agent.online.parameters()).fill_(float("nan"))
    return agent.save(tmp_path / f"agent_{obs_dim}_{n_actions}_{nan}.pt")


class _Spaces:
    observation_space = gym.spaces.Box(-1, 1, shape=(36,))
    action_space = gym.spaces.Discrete(5)


@pytest.mark.parametrize("obs_dim, n_actions, phrase", [(35, 5, "35 observation values"), (36, 7, "7 actions")])
def test_a_checkpoint_for_another_network_is_refused_at_load(tmp_path, obs_dim, n_actions, phrase):
    path = _agent_file(tmp_path, obs_dim, n_actions)
    with pytest.raises(RivernavError, match=phrase) as err:
        DQNAgent.load(path, env=_Spaces())
    assert "gives 36 values and has 5 actions" in str(err.value) and "trained on this" in str(err.value)


def test_a_checkpoint_with_nan_weights_is_refused(tmp_path):
    with pytest.raises(RivernavError, match="NaN or infinite weights"):
        DQNAgent.load(_agent_file(tmp_path, nan=True))


def test_navigate_refuses_a_foreign_checkpoint_before_any_work(tmp_path, capsys, monkeypatch):
    from rivernav.__main__ import main
    from rivernav.study import navigation_runs

    monkeypatch.setattr(navigation_runs, "run_navigation_comparison", lambda *a, **k: pytest.fail("navigated"))
    assert main(["navigate", "--checkpoint", str(_agent_file(tmp_path, 35, 5)), "--episodes", "1"]) == 2
    assert "35 observation values" in capsys.readouterr().err


@pytest.mark.parametrize("changes, phrase", [
    (dict(learning_rate=float("inf")), "learning_rate must be a finite number"),
    (dict(init_std=float("inf")), "init_std must be a finite number"),
    (dict(gamma=float("nan")), "gamma must be a finite number"),
    (dict(batch_size=32.0), "batch_size must be a whole number, got 32.0; write 32"),
    (dict(buffer_size=1e6), "buffer_size must be a whole number, got 1000000.0; write 1_000_000"),
    (dict(total_steps="100"), "total_steps must be a whole number"),
    (dict(fused_adam=1), "fused_adam must be a bool"),
    (dict(hidden_sizes=(256.5,)), "hidden_sizes must be whole layer widths"),
    (dict(learning_rate=-1e-3), "learning_rate must be > 0"),
    (dict(finalist_factor=0), "finalist_factor >= 1"),
    (dict(finalists=-1), "finalists >= 0"),
    (dict(eval_episodes=200_000, finalist_factor=3), "validation seed range"),
])
def test_dqn_config_refuses_non_finite_and_mistyped_values(changes, phrase):
    with pytest.raises(RivernavError, match=phrase.replace("(", "\\(").replace(")", "\\)")):
        DQNConfig(**changes)


def test_the_agent_leaves_torchs_thread_setting_alone():
    before = torch.get_num_threads()
    torch.set_num_threads(2)
    try:
        agent = DQNAgent(4, 5, DQNConfig(hidden_sizes=(8,), torch_threads=1), seed=0)
        agent.q_values(np.zeros(4, np.float32))
        assert torch.get_num_threads() == 2
    finally:
        torch.set_num_threads(before)


# --- the fast paths of training keep its answers ---

def test_two_trainings_with_the_same_seed_end_with_identical_weights():
    from rivernav.env import EnvConfig, RiverEnv, TrafficConfig, WorldConfig

    make_env = lambda: RiverEnv(EnvConfig(world=WorldConfig(map_name="river_bend"),  # noqa: E731
                                          traffic=TrafficConfig(n_obstacles=3)))
    config = DQNConfig(total_steps=300, learning_starts=50, train_freq=2, eval_interval=150, eval_episodes=2,
                       target_sync_interval=20)
    first, second = (train(make_env, config, seed=3, progress=False) for _ in range(2))
    other = train(make_env, config, seed=4, progress=False)
    for a, b in zip(first.agent.online.state_dict().values(), second.agent.online.state_dict().values(), strict=True):
        assert torch.equal(a, b)
    assert first.agent.gradient_steps == 126  # one per 2 steps from step 50 on: the learner did run
    pd.testing.assert_frame_equal(first.episodes, second.episodes)
    assert not torch.equal(first.agent.online.linears[0].weight, other.agent.online.linears[0].weight)


def test_the_numpy_greedy_action_is_the_torch_argmax_on_the_live_weights():
    agent = DQNAgent(36, 5, DQNConfig(init="he"), seed=0)
    rng = np.random.default_rng(1)
    obs = rng.uniform(-1, 1, (300, 36)).astype(np.float32)
    for _ in range(2):  # before and after learning steps, which change the weights in place
        q = agent.q_values(obs)
        clear = np.sort(q, axis=1)[:, -1] - np.sort(q, axis=1)[:, -2] > 1e-4 * np.abs(q).max()
        assert clear.sum() > 250
        assert [agent.numpy_greedy(o) for o in obs[clear]] == list(np.argmax(q[clear], axis=1))
        for i in range(64):
            agent.observe(obs[i], i % 5, float(i % 3), obs[i + 1], False, False)
        for _ in range(20):
            agent.learn()
    agent.epsilon = 0.0
    assert agent.act(obs[0]) == agent.numpy_greedy(obs[0])


def test_learning_leaves_denormals_as_they_were():
    agent = DQNAgent(4, 5, DQNConfig(hidden_sizes=(8,), batch_size=2), seed=0)
    for _ in range(4):
        agent.observe(np.zeros(4, np.float32), 1, 1.0, np.zeros(4, np.float32), False, False)
    agent.learn()
    tiny = torch.tensor([1e-40], dtype=torch.float32)
    assert float(tiny * 1.0) > 0  # outside learn(), denormals are kept (flushing is learn's own setting)


def test_the_numpy_learner_takes_the_torch_learners_steps():
    """Same batches, same start: the hand-written TD step and Adam follow autograd + torch.optim.Adam."""
    rng = np.random.default_rng(0)
    agents = {name: DQNAgent(36, 5, DQNConfig(learner=name, target_sync_interval=7), seed=1)
              for name in ("numpy", "torch")}
    for i in range(200):
        obs = rng.uniform(-1, 1, 36).astype(np.float32)
        obs[16:28] = 0.0  # empty obstacle slots: inputs whose weights get zero gradients
        step = (obs, int(rng.integers(5)), float(rng.normal()), rng.uniform(-1, 1, 36).astype(np.float32),
                bool(i % 9 == 0), bool(i % 13 == 0))
        for agent in agents.values():
            agent.observe(*step)
    losses = {name: [] for name in agents}
    for _ in range(25):
        batch = agents["numpy"].buffer.sample(32, rng)
        for name, agent in agents.items():
            losses[name].append(agent.learn(batch))
    np.testing.assert_allclose(losses["numpy"], losses["torch"], rtol=1e-5)
    for (key, a), b in zip(agents["numpy"].online.state_dict().items(),
                           agents["torch"].online.state_dict().values(), strict=True):
        np.testing.assert_allclose(a.numpy(), b.numpy(), rtol=1e-4, atol=1e-6, err_msg=key)
    assert not torch.equal(agents["numpy"].online.linears[0].weight, DQNAgent(36, 5, seed=1).online.linears[0].weight)


def test_a_checkpoint_of_one_learner_is_refused_by_the_other(tmp_path):
    path = tmp_path / "run.pt"
    train(Corridor, TINY.replace(learner="torch", total_steps=150), seed=0, checkpoint_path=path, progress=False)
    with pytest.raises(RivernavError, match="learner='torch'"):
        agent = DQNAgent(4, 5, TINY, seed=0)
        agent.load_state_dict(checkpoint.load(path)["agent"], path)


def test_seed_runs_are_written_and_summarised(tmp_path):
    from rivernav.dqn.seed_runs import load_seed_runs, train_seed_run

    config = TINY.replace(total_steps=400)
    for seed in (0, 1, 2):
        train_seed_run(Corridor, config, seed, tmp_path, test_episodes=6, commit="abc")
    runs = load_seed_runs(tmp_path)
    summary = runs.summary()
    held = [runs.summaries[s]["held_out"]["success_rate"] for s in (0, 1, 2)]
    assert summary["seeds"] == [0, 1, 2] and summary["held_out_median"] == sorted(held)[1]
    assert (summary["held_out_min"], summary["held_out_max"]) == (min(held), max(held))
    assert list(runs.curve_spread()["step"]) == [200, 400] and (runs.curve_spread()["count"] == 3).all()
    assert set(runs.episodes["seed"]) == {0, 1, 2} and runs.summaries[1]["commit"] == "abc"
    finals = runs.summaries[1]["finals"]  # the re-validation that chose the shipped weights: both validations
    assert [row["step"] for row in finals] == [200, 400] and all(row["episodes"] == 25 for row in finals)
    assert runs.summaries[1]["best_step"] == max(finals, key=lambda r: (r["success_rate"], r["validation_success"],
                                                                        r["step"]))["step"]
    again = train_seed_run(Corridor, config, 1, tmp_path / "again", test_episodes=6)
    assert again["held_out"] == runs.summaries[1]["held_out"]  # same seed, same answer
    with pytest.raises(RivernavError, match="no seed runs"):
        load_seed_runs(tmp_path / "empty")
    import matplotlib.pyplot as plt

    from rivernav.dqn.seed_runs import draw_seed_curves

    ax = draw_seed_curves(runs)
    assert len(ax.lines) == 6 and "seed 1: held-out" in ax.get_legend().get_texts()[1].get_text()
    plt.close(ax.figure)


def _closest_to_a_relu_kink(net: QNetwork, obs: np.ndarray) -> float:
    """The smallest |pre-activation| of any hidden unit on `obs`: where float32 rounding picks the ReLU's side."""
    x, closest = torch.from_numpy(obs), np.inf
    with torch.no_grad():
        for layer in net.linears[:-1]:
            x = layer(x)
            closest = min(closest, float(x.abs().min()))
            x = torch.relu(x)
    return closest


def test_the_numpy_learner_is_torch_adams_step_at_every_state_of_a_table_1_run():
    """Step by step along 450 Table 1 gradient steps (two target syncs): from the torch learner's weights, target
    and Adam moments, one NumPy step lands where one autograd + torch.optim.Adam (single-tensor) step does.

    Float32 rounding differs between the two, so a hidden unit whose pre-activation on the batch is within ~1e-9
    of zero may be on for one and off for the other: that step's gradients then differ in that unit, as they do
    between torch's fused and single-tensor Adam. Such a step must be one with a unit that close to the kink;
    every other step must agree to rounding. (Whole runs part at the first such step, as two seeds do.)"""
    rng = np.random.default_rng(0)
    torch_agent = DQNAgent(36, 5, DQNConfig(learner="torch", fused_adam=False), seed=1)
    numpy_agent = DQNAgent(36, 5, DQNConfig(), seed=1)
    for i in range(2_000):
        obs = rng.uniform(-1, 1, 36).astype(np.float32)
        obs[16:28] = 0.0  # empty obstacle slots: inputs whose weights get zero gradients
        torch_agent.observe(obs, int(rng.integers(5)), float(rng.normal()), rng.uniform(-1, 1, 36).astype(np.float32),
                            bool(i % 9 == 0), bool(i % 13 == 0))
    params, learner = list(torch_agent.online.parameters()), numpy_agent.optimizer
    kinks, worst = [], {"loss": 0.0, "weights": 0.0, "m": 0.0, "v": 0.0}
    for step in range(450):
        numpy_agent.online.load_state_dict(torch_agent.online.state_dict())
        numpy_agent.target.load_state_dict(torch_agent.target.state_dict())
        if step:
            states = [torch_agent.optimizer.state[p] for p in params]
            for m, v, state in zip(learner.m, learner.v, states, strict=True):
                m[...], v[...] = state["exp_avg"].numpy(), state["exp_avg_sq"].numpy()
            learner.steps = int(states[0]["step"])
        numpy_agent.gradient_steps = torch_agent.gradient_steps
        batch = torch_agent.buffer.sample(32, rng)
        closest = _closest_to_a_relu_kink(torch_agent.online, batch.obs)
        losses = numpy_agent.learn(batch), torch_agent.learn(batch)
        states = [torch_agent.optimizer.state[p] for p in params]
        gaps = {"loss": abs(losses[0] - losses[1]) / losses[1], "weights": 0.0, "m": 0.0, "v": 0.0}
        for ours, theirs, m, v, state in zip(numpy_agent.online.parameters(), params, learner.m, learner.v, states,
                                             strict=True):
            gaps["weights"] = max(gaps["weights"], float((ours - theirs).detach().abs().max()))
            gaps["m"] = max(gaps["m"], float(np.abs(m - state["exp_avg"].numpy()).max()))
            gaps["v"] = max(gaps["v"], float(np.abs(v - state["exp_avg_sq"].numpy()).max()))
        if gaps["weights"] > 1e-6:
            kinks.append((step, closest))
        else:
            worst = {k: max(worst[k], gaps[k]) for k in worst}
        if step in (199, 399):  # both synced their target with this gradient step
            for net in (numpy_agent, torch_agent):
                assert all(torch.equal(a, b) for a, b in zip(net.target.parameters(), net.online.parameters(),
                                                              strict=True))
    # an Adam step moves a weight by ~lr = 1e-3 (lr g / (|g| + eps)): the steps agree to 1e-3 of that, what float32
    # rounding of a gradient that nearly cancels (|g| ~ eps) leaves; a wrong eps, bias correction or loss scale
    # moves weights by a large part of lr
    assert worst["loss"] < 1e-5 and worst["weights"] < 1e-6 and worst["m"] < 1e-7 and worst["v"] < 1e-8, worst
    assert len(kinks) <= 5 and all(closest < 1e-7 for _, closest in kinks), kinks
    assert torch_agent.gradient_steps == numpy_agent.gradient_steps == 450


class _SeedLog(Corridor):
    """The Corridor task recording every episode seed it is reset with."""

    seeds: list = []

    def reset(self, *, seed=None, options=None):
        _SeedLog.seeds.append(seed)
        return super().reset(seed=seed, options=options)


def test_the_shipped_weights_are_the_finalist_with_most_fresh_validation_successes(tmp_path):
    from rivernav.dqn.evaluation import final_validation_seeds, validation_seeds

    _SeedLog.seeds = []
    config = TINY.replace(total_steps=1_000, finalists=2, finalist_factor=4)  # 5 validations, 2 finalists, 20 eps
    result = train(_SeedLog, config, seed=2, progress=False, metrics_path=tmp_path / "m.csv")
    screened = result.evaluations.sort_values(["success_rate", "step"], ascending=False).head(2)
    assert sorted(result.finals["step"]) == sorted(screened["step"])
    assert (result.finals["episodes"] == 20).all()
    winner = result.finals.sort_values(["success_rate", "validation_success", "step"]).iloc[-1]
    assert result.best_step == winner["step"]
    pd.testing.assert_frame_equal(pd.read_csv(tmp_path / "m.finals.csv"), result.finals, check_dtype=False)
    # the shipped weights are the ones the run had at that step (training ignores validation, so a shorter run
    # ends there), and the live agent keeps its final weights
    short = train(Corridor, config.replace(total_steps=int(winner["step"]), eval_interval=0), seed=2, progress=False)
    for key, value in short.agent.online.state_dict().items():
        assert torch.equal(result.best_online[key], value)
    last = train(Corridor, config.replace(eval_interval=0), seed=2, progress=False)
    assert all(torch.equal(a, b) for a, b in zip(last.agent.online.parameters(), result.agent.online.parameters(),
                                                  strict=True))
    # the finals sail validation seeds none of the periodic validations, training or evaluation use
    periodic, finals = set(validation_seeds(5)), set(final_validation_seeds(20))
    seen = set(_SeedLog.seeds)
    assert periodic <= seen and finals <= seen and not periodic & finals
    assert all(s < 10**9 for s in seen - periodic - finals) and not seen & set(evaluation_seeds(10**4))
    assert _SeedLog.seeds.count(min(finals)) == 2  # once per finalist


def test_without_finalists_the_best_periodic_validation_is_shipped():
    result = train(Corridor, TINY.replace(total_steps=1_000, finalists=0), seed=2, progress=False)
    first_best = result.evaluations.loc[result.evaluations["success_rate"].idxmax(), "step"]
    assert result.finals.empty and result.best_step == first_best


def test_the_finalist_pick_prefers_fresh_successes_then_the_periodic_validation_then_the_later_step():
    from rivernav.dqn.training import pick_finalist

    rows = [{"step": 10, "validation_success": 0.95, "success_rate": 0.84},
            {"step": 20, "validation_success": 0.85, "success_rate": 0.90},
            {"step": 30, "validation_success": 0.80, "success_rate": 0.90},
            {"step": 40, "validation_success": 0.85, "success_rate": 0.88}]
    assert pick_finalist(rows)["step"] == 20
    rows[2]["validation_success"] = 0.85
    assert pick_finalist(rows)["step"] == 30
