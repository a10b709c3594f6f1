"""The canal environment against PettingZoo's and Gymnasium's own checks, seeded."""

import numpy as np
import pytest

pytest.importorskip("pettingzoo")
from gymnasium.utils.env_checker import check_env  # noqa: E402
from pettingzoo.test import parallel_api_test, parallel_seed_test  # noqa: E402

import gracht  # noqa: E402
from conftest import ROOT  # noqa: E402
from gracht.env import CanalEnv, SingleVesselEnv  # noqa: E402


def env(**kw):
    return CanalEnv("prinsengracht", vessels=kw.pop("vessels", 3), regions="high", **kw)


def test_pettingzoo_parallel_api():
    parallel_api_test(env(), num_cycles=200)


def test_pettingzoo_seed_test():
    parallel_seed_test(lambda: env())


def test_gymnasium_check_env():
    e = SingleVesselEnv(map="prinsengracht", vessels=2, regions="high")
    check_env(e, skip_render_check=True)


def test_the_seed_gives_the_scenario_of_gracht_run():
    e = env(vessels=2)
    e.reset(seed=7)
    ref = gracht.run("prinsengracht", vessels=2, seed=7, n_samples=64, n_steps=20)
    first = ref.trajectory[ref.trajectory[:, 0] == 0.0]
    assert np.allclose(e.sim.states(), first[:, [2, 3, 4, 5, 6, 7]])
    a, b = env(vessels=2), env(vessels=2)
    oa, _ = a.reset(seed=9)
    ob, _ = b.reset(seed=9)
    for k in oa:
        assert np.array_equal(oa[k], ob[k])


def test_observations_rewards_and_the_end_of_an_episode():
    e = env(vessels=2)
    obs, infos = e.reset(seed=3)
    a = e.agents[0]
    assert obs[a].shape == e.observation_space(a).shape
    assert infos[a]["status"] == "sailing"
    # Full astern for everyone: nobody arrives, and the episode ends (a collision with the
    # quay, or the timeout) with every agent out.
    steps = 0
    while e.agents and steps < 5000:
        o, r, term, trunc, info = e.step(
            {a: np.array([-100.0, -100.0, 0.0, 0.0]) for a in e.agents}
        )
        steps += 1
    assert not e.agents
    assert any(term.values()) or any(trunc.values())
    last = next(iter(info.values()))
    assert "outcome" in last and last["outcome"]["outcome"] in ("collision", "deadlock")


def test_traffic_of_a_scenario_file_is_part_of_the_environment():
    scenario = ROOT / "scenarios" / "mixed-canal" / "mixed.toml"
    if not scenario.exists():
        pytest.skip("no mixed-canal scenario file")
    e = CanalEnv(str(ROOT / "scenarios" / "mixed-canal" / "canal.yaml"), scenario=str(scenario))
    e.reset(seed=1)
    assert len(e.possible_agents) < len(e.sim.ids)
    assert all(a.startswith("vessel_") for a in e.agents)


def test_an_autopilot_drives_an_agent_beside_a_learned_policy():
    e = env(vessels=2)
    e.reset(seed=3)
    pilot = e.autopilot(e.agents[0], "ia-mppi-cvm", n_samples=128, n_steps=40, n_threads=1)
    other = e.agents[1]
    for _ in range(20):
        actions = {e.agents[0]: e.autopilot_action(e.agents[0], pilot)}
        if other in e.agents:
            actions[other] = e.action_space(other).sample()
        e.step(actions)
    assert e.sim.time_s == pytest.approx(2.0)
