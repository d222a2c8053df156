"""The DQN teaching aids: the network figure shows the real network, the loop figure the real config, and the
schedule widget's callback computes what DQNAgent does."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest
import torch
import torch.nn.functional as F

from rivernav.dqn import Batch, DQNAgent, DQNConfig, QNetwork, ReplayBuffer
from rivernav.errors import RivernavError
from rivernav.teaching import dqn_figures, dqn_schedule


def _texts(ax) -> str:
    return "\n".join(t.get_text() for t in ax.texts) + "\n" + ax.get_title()


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def test_network_figure_reads_the_sizes_of_the_network_it_is_given():
    fig, ax = plt.subplots()
    drawing = dqn_figures.draw_network(ax, DQNConfig())
    assert drawing.sizes == [36, 256, 256, 5]
    net = QNetwork(36, 5)
    assert drawing.parameters == sum(p.numel() for p in net.parameters())
    assert drawing.drawn == [36, dqn_figures.MAX_NODES, dqn_figures.MAX_NODES, 5]
    text = _texts(ax)
    assert "36-256-256-5" in text and "turn +2d" in text and "8 tentacles [28-35]" in text

    fig, ax = plt.subplots()
    other = dqn_figures.draw_network(ax, QNetwork(7, 3, hidden_sizes=(64, 4, 9)))
    assert other.sizes == [7, 64, 4, 9, 3] and other.drawn == [7, dqn_figures.MAX_NODES, 4, 9, 3]
    assert "7-64-4-9-3" in _texts(ax) and "tentacles" not in _texts(ax)
    assert other.parameters == sum(p.numel() for p in QNetwork(7, 3, hidden_sizes=(64, 4, 9)).parameters())


def test_network_figure_of_a_config_follows_its_hidden_sizes_and_rejects_other_objects():
    fig, ax = plt.subplots()
    assert dqn_figures.draw_network(ax, DQNConfig(hidden_sizes=(32,))).sizes == [36, 32, 5]
    with pytest.raises(RivernavError, match="QNetwork or a DQNConfig"):
        dqn_figures.layer_sizes(torch.nn.Linear(3, 4))


def test_action_labels_are_the_five_heading_changes():
    assert dqn_figures.action_labels() == ["-2d", "-d", "0", "+d", "+2d"]


def test_loop_figure_is_labelled_from_the_config():
    config = DQNConfig(buffer_size=5000, batch_size=64, gamma=0.97, target_sync_interval=123,
                       epsilon_schedule="episode", learning_rate=3e-4)
    fig, ax = plt.subplots()
    stages = dqn_figures.draw_training_loop(ax, config)
    titles = [title for title, _ in stages]
    assert titles == ["environment", "replay buffer", "minibatch", "TD target", "loss", "optimiser",
                      "target sync", "epsilon-greedy"]
    text = _texts(ax)
    for shown in ("5,000", "64 uniform", "0.97 (1 - terminated)", "every 123 gradient", "per episode", "0.0003"):
        assert shown in text, shown


def test_the_loop_figure_says_mse_because_the_agent_uses_mse():
    """The 'loss' box says MSE: the agent's td_loss is exactly the MSE to the terminated-masked target."""
    agent = DQNAgent(4, 3, DQNConfig(init="he", buffer_size=8, batch_size=8), seed=1)
    rng = np.random.default_rng(0)
    batch = Batch(rng.uniform(-1, 1, (8, 4)).astype(np.float32), rng.integers(0, 3, 8),
                  rng.normal(size=8).astype(np.float32), rng.uniform(-1, 1, (8, 4)).astype(np.float32),
                  np.arange(8) % 3 == 0, np.arange(8) % 3 == 1)
    with torch.no_grad():
        q = agent.online(torch.from_numpy(batch.obs))[torch.arange(8), torch.from_numpy(batch.actions)]
        y = torch.from_numpy(batch.rewards) + 0.9 * (1 - torch.from_numpy(batch.terminated).float()) * \
            agent.target(torch.from_numpy(batch.next_obs)).max(1).values
    assert agent.td_loss(batch).item() == pytest.approx(F.mse_loss(q, y).item(), rel=1e-6)
    assert "MSE" in dict(dqn_figures.loop_stages(agent.config))["loss"]


@pytest.mark.parametrize("schedule", ["step", "episode"])
def test_epsilon_per_step_is_what_the_agent_uses_for_each_action(schedule):
    config = DQNConfig(epsilon_start=0.8, epsilon_decay=0.9, epsilon_min=0.2, epsilon_schedule=schedule)
    steps_per_episode, total = 7, 60
    agent = DQNAgent.__new__(DQNAgent)  # only the exploration state: no networks needed
    agent.config, agent.epsilon, agent.buffer = config, config.epsilon_start, ReplayBuffer(total, 1)
    used = []
    for t in range(total):
        used.append(agent.epsilon)  # act() at step t reads this epsilon
        agent.observe(np.zeros(1), 0, 0.0, np.zeros(1), False, False)
        if (t + 1) % steps_per_episode == 0:
            agent.end_episode()
    np.testing.assert_allclose(dqn_schedule.epsilon_per_step(config, total, steps_per_episode), used, rtol=1e-12)


def test_summary_of_the_paper_schedule():
    summary = dqn_schedule.summarize_schedule(DQNConfig(), total_steps=1000, steps_per_episode=300)
    assert summary.floor_step == DQNConfig().epsilon_floor_after == 439
    decaying = 0.9 * (1 - 0.995**439) / (1 - 0.995)  # geometric sum of the steps before the floor
    assert summary.random_actions == pytest.approx(decaying + 0.1 * (1000 - 439))
    assert summary.horizon == pytest.approx(10.0) and summary.horizon_m == pytest.approx(150.0)
    assert summary.tenth_weight_step == 22  # 0.9**21 = 0.109, 0.9**22 = 0.098
    assert dqn_schedule.steps_until_weight(0.0, 0.1) == 1


def test_widget_callback_draws_the_schedule_it_reports():
    fig = plt.figure()
    summary = dqn_schedule.draw_schedule(fig, epsilon_start=1.0, epsilon_decay=0.99, epsilon_min=0.05,
                                         gamma=0.5, steps_per_episode=100, total_steps=800)
    ax_eps, ax_gamma = fig.axes
    per_step, per_episode = (line.get_ydata() for line in ax_eps.get_lines()[:2])
    np.testing.assert_allclose(per_step, np.maximum(0.05, 0.99 ** np.arange(800)))
    np.testing.assert_allclose(per_episode, np.maximum(0.05, 0.99 ** (np.arange(800) // 100)))
    assert summary.floor_step == 299 and summary.horizon == pytest.approx(2.0)  # 0.99**299 < 0.05 <= 0.99**298
    heights = [bar.get_height() for bar in ax_gamma.patches]
    np.testing.assert_allclose(heights, 0.5 ** np.arange(len(heights)))
    assert "random actions expected" in ax_eps.get_legend().get_texts()[0].get_text()
    # moving a slider redraws: a second call replaces the panels rather than adding to them
    dqn_schedule.draw_schedule(fig, gamma=0.9)
    assert len(fig.axes) == 2


def test_bad_schedule_input_names_the_problem():
    with pytest.raises(RivernavError, match="gamma"):
        dqn_schedule.discount_weights(1.0, 10)
    with pytest.raises(RivernavError, match="total_steps"):
        dqn_schedule.epsilon_per_step(DQNConfig(), 0, 10)


def test_widget_builds_headless(monkeypatch):
    pytest.importorskip("ipywidgets")
    import IPython.display

    shown = []
    monkeypatch.setattr(IPython.display, "display", lambda *a, **k: shown.append(a))
    box = dqn_schedule.schedule_widget(total_steps=500)
    assert shown == []  # returned, not displayed: the notebook's cell shows it once, as its value
    sliders = [w for row in box.children[:2] for w in row.children]
    assert len(sliders) == 5
    sliders[3].value = 0.5  # gamma: the callback runs again without error


def test_action_tracks_turn_as_the_actions_say_and_leave_the_env_alone():
    from rivernav.env import EnvConfig, RiverEnv, TrafficConfig, WorldConfig

    env = RiverEnv(EnvConfig(world=WorldConfig(map_name="river_bend"), traffic=TrafficConfig(n_obstacles=0)))
    env.reset(seed=9)
    position, heading = env.position.copy(), env.heading
    tracks = dqn_figures.action_tracks(env, steps=3)
    np.testing.assert_array_equal(env.position, position)  # copies stepped, not the env
    assert env.heading == heading and env.steps == 0
    assert len(tracks) == env.action_space.n and all(len(t) == 4 for t in tracks)
    # in the body frame, the larger the action the further left (counter-clockwise) the track ends
    ends = [(-np.sin(heading) * d[0] + np.cos(heading) * d[1]) for d in (t[-1] - t[0] for t in tracks)]
    assert all(np.diff(ends) > 0), ends
    with pytest.raises(RivernavError, match="steps"):
        dqn_figures.action_tracks(env, steps=0)
