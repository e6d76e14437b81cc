"""Parameter sharing over the parallel env, the scenario mixture and the curriculum."""

from __future__ import annotations

import numpy as np
import pytest

from agents.rl.config import TrainConfig
from agents.rl.curriculum import CurriculumCallback, Stage, curriculum_stages
from agents.rl.envs import make_single_env
from agents.rl.multiagent import make_shared_vec_env, team_scenario
from agents.rl.policy import load_sb3_controller
from agents.rl.train import train

MA = TrainConfig(
    multiagent=True, n_agents=2, n_envs=2, perception=None, time_limit=3.0, norm_obs=False
)


def test_shared_vec_env_slots_and_episode_ends():
    venv = make_shared_vec_env(MA)
    assert venv.num_envs == 4 and venv.observation_space.shape == (51,)
    obs = venv.reset()
    assert obs.shape == (4, 51) and np.all(np.abs(obs) <= 1)
    rng = np.random.default_rng(0)
    ends = 0
    for _ in range(130):  # 3 s = 60 steps per episode: at least two rounds
        obs, rew, done, infos = venv.step(rng.uniform(-1, 1, (4, 4)).astype(np.float32))
        for s in range(4):
            if infos[s].get("dead"):  # its robot reached the ball, a team-mate plays on
                assert done[s] and rew[s] == 0.0
            elif done[s]:
                ends += 1
                assert infos[s]["episode"]["l"] <= 60
                assert "episode_metrics" in infos[s] and "terminal_observation" in infos[s]
                assert isinstance(infos[s]["is_success"], bool)
    assert ends >= 8  # every slot finished at least twice
    assert venv.env_is_wrapped(__import__("stable_baselines3").common.monitor.Monitor) == [True] * 4


def test_shared_vec_env_is_seeded():
    def roll(seed):
        venv = make_shared_vec_env(MA)
        venv.seed(seed)
        out = [venv.reset()]
        acts = np.full((4, 4), 0.5, np.float32)
        out += [venv.step(acts)[0] for _ in range(10)]
        return np.stack(out)

    np.testing.assert_array_equal(roll(3), roll(3))
    assert not np.array_equal(roll(3), roll(4))


def test_team_scenario_validates_and_targets_each_robot():
    sc = team_scenario(3, "interceptor", "hard")
    assert sc.external_names() == ("blue_0", "blue_1", "blue_2")
    assert [r.params["target"] for r in sc.robots if r.team == "red"] == [
        "blue_0", "blue_1", "blue_2"
    ]  # fmt: skip
    with pytest.raises(ValueError, match="n_agents must be in"):
        team_scenario(0)


def test_multiagent_ppo_trains_and_loads_as_controller(tmp_path):
    cfg = MA.replace(
        total_timesteps=1024, n_steps=128, batch_size=64, n_epochs=1, net_arch=(16,),
        eval_freq=512, n_eval_episodes=2, progress_bar=False,
        out_dir=str(tmp_path / "ma"), log_dir=str(tmp_path / "ma_log"),
    )  # fmt: skip
    result = train(cfg)
    assert result.num_timesteps >= 1024
    ctrl = load_sb3_controller(result.out_dir)
    assert ctrl.act(np.zeros(51, np.float32), {}).shape == (4,)


def test_mixture_is_seeded_and_stage_switch_applies():
    cfg = TrainConfig(scenario="rl_mix", perception=None)
    a, b = make_single_env(cfg), make_single_env(cfg)
    oa, _ = a.reset(seed=11)
    ob, _ = b.reset(seed=11)
    np.testing.assert_array_equal(oa, ob)
    a.set_stage(tier="easy", perception="low")
    a.reset(seed=1)
    assert a.stage() == {"tier": "easy", "perception": "low"}
    inner = a._current.par.scenario
    assert all(r.params["tier"] == "easy" for r in inner.robots if not r.external)


def test_curriculum_stages_end_on_the_target():
    cfg = TrainConfig(curriculum="full", opponent_tier="hard", perception="default")
    st = curriculum_stages(cfg)
    assert [s.start for s in st] == [0.0, 0.25, 0.5, 0.75]
    assert (st[0].tier, st[0].perception) == ("easy", None)
    assert (st[-1].tier, st[-1].perception) == ("hard", "default")
    with pytest.raises(ValueError, match="curriculum must be one of"):
        curriculum_stages(cfg.replace(curriculum="bogus"))
    with pytest.raises(ValueError, match="stage starts must increase"):
        CurriculumCallback([Stage(0.0, "easy", None), Stage(0.0, "hard", None)], 100)


def test_curriculum_switches_the_training_envs(tmp_path):
    cfg = TrainConfig(
        curriculum="tiers", opponent_tier="hard", perception=None, time_limit=3.0,
        scenario="rl_interceptor", total_timesteps=768, n_envs=2, n_steps=64, batch_size=64,
        n_epochs=1, net_arch=(16,), eval_freq=0, checkpoint_freq=0, progress_bar=False,
        out_dir=str(tmp_path / "c"), log_dir=str(tmp_path / "c_log"),
    )  # fmt: skip
    cb = CurriculumCallback(curriculum_stages(cfg), cfg.total_timesteps)
    train(cfg, extra_callbacks=[cb])
    assert [i for _, i in cb.history] == [0, 1, 2]
    assert [t for t, _ in cb.history][1:] == [256, 512]
    assert cb.training_env.env_method("stage") == [{"tier": "hard", "perception": None}] * 2


def test_match_task_trains_single_agent(tmp_path):
    cfg = TrainConfig(
        env_id="soccer_env/Match-v0", scenario="rl_interceptor", perception=None, time_limit=3.0,
        total_timesteps=256, n_envs=2, n_steps=64, batch_size=64, n_epochs=1, net_arch=(16,),
        eval_freq=0, checkpoint_freq=0, progress_bar=False,
        out_dir=str(tmp_path / "m"), log_dir=str(tmp_path / "m_log"),
    )  # fmt: skip
    env = make_single_env(cfg)
    _, info = env.reset(seed=0)
    _, _, _, _, info = env.step(env.action_space.sample())
    assert set(info["rewards"]) == {"goal", "ball_progress", "collision", "time"}
    result = train(cfg)
    assert result.num_timesteps >= 256
    assert load_sb3_controller(result.out_dir).config["env_id"] == "soccer_env/Match-v0"
