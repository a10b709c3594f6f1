"""The Python API against the Rust results: maps, the autopilot, the predictor, `run`, errors."""

import json
import os
import subprocess

import numpy as np
import pytest

import gracht
from conftest import ROOT


def small_pilot(method="ia-mppi-cvm", **kw):
    m = gracht.Map("prinsengracht")
    pilot = gracht.Autopilot(m, method=method, n_samples=256, n_steps=40, n_threads=1, **kw)
    pilot.set_goal((9.7, 38.6), (66.1, 29.4))
    return pilot


def test_maps_load_by_name_code_and_file():
    assert "prinsengracht" in gracht.shipped_maps()
    a, b = gracht.Map("prinsengracht"), gracht.Map("PG")
    assert a.name == b.name == "prinsengracht"
    c = gracht.Map(str(ROOT / "maps" / "prinsengracht.toml"))
    assert c.bounds == a.bounds
    assert a.clearance(-100.0, -100.0) < 0.0 < a.clearance(20.0, 38.0)
    patch = a.clearance_patch(20.0, 38.0, 0.0, cells=8, size_m=16.0)
    assert patch.shape == (8, 8) and (patch >= 0).all()


def test_the_autopilot_plans_the_same_as_the_rust_crate_with_the_same_seed():
    # Two autopilots with the same seed give the same thrusts, step after step; a third with
    # another seed does not (the planner's noise is seeded).
    own = np.array([9.7, 38.6, 0.0, 0.0, 0.0, 0.0])
    other = np.array([[37.0, 60.0, -1.57, 0.0, -1.0, 0.0]])
    runs = []
    for seed in (5, 5, 6):
        pilot = small_pilot(seed=seed)
        thrusts = []
        for k in range(5):
            c = pilot.step(k * 0.1, own, other, [7])
            assert c["failure"] is None
            thrusts.append(c["thrust"])
        runs.append(np.array(thrusts))
        assert c["planned"].shape == (41, 6)
        assert c["neighbours"][0]["id"] == 7
        assert c["step_ms"] > 0
        assert c["overtaking"] is None  # [planner.overtake] is off by default
    assert np.array_equal(runs[0], runs[1])
    assert not np.array_equal(runs[0], runs[2])


def test_an_autopilot_sails_the_run_of_gracht_run_exactly():
    # Every vessel of `gracht run --method ia-mppi-cvm --seed 3` replaced by an Autopilot in the
    # canal environment's simulator: the same trajectory, number for number.
    from gracht.env import CanalEnv

    kw = dict(n_samples=128, n_steps=40)
    ref = gracht.run("prinsengracht", method="ia-mppi-cvm", vessels=2, seed=3, **kw)
    env = CanalEnv("prinsengracht", vessels=2, regions="high", seed=3)
    env.reset(seed=3)
    pilots = {a: env.autopilot(a, "ia-mppi-cvm", n_threads=1, **kw) for a in env.agents}
    rows = [env.sim.states()]
    while env.agents:
        env.step({a: env.autopilot_action(a, pilots[a]) for a in env.agents})
        rows.append(env.sim.states())
    traj = ref.trajectory
    for k, states in enumerate(rows[: int(traj[:, 0].max() / 0.1 + 0.5)]):
        at = traj[np.isclose(traj[:, 0], round(k * 0.1, 6))]
        for r in at:
            assert np.allclose(states[int(r[1])], r[[2, 3, 4, 5, 6, 7]], atol=1e-9), (k, r)
    assert ref.outcome == "success"


def test_run_gives_the_summary_of_the_command_line(tmp_path):
    exe = ROOT / "target" / "release" / "gracht"
    if not exe.exists():
        pytest.skip("the release binary is built by the README's commands")
    out = tmp_path / "run"
    subprocess.run(
        [str(exe), "run", "--map", "PG", "--vessels", "2", "--seed", "4", "--samples", "128",
         "--steps", "40", "--quiet", "--out", str(out)],
        check=True,
    )
    cli = json.loads((out / "summary.json").read_text())
    py = gracht.run("PG", vessels=2, seed=4, n_samples=128, n_steps=40)
    assert py.summary["outcome"] == cli["outcome"]
    assert py.summary["vessels"] == cli["vessels"]
    # trajectory.csv: timestamp, vessel_id, x, y, vx, vy, map, experiment_id, heading, yaw_rate, …
    csv = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1, usecols=(0, 1, 2, 3, 4, 5, 8, 9))
    mine = py.trajectory[:, [0, 1, 2, 3, 5, 6, 4, 7]]
    assert csv.shape == mine.shape
    # The CSV holds the numbers as printed (shortest round trip): equal to the last bit.
    assert np.array_equal(csv, mine)


def test_the_predictor_forecasts_in_batches():
    m = gracht.Map("prinsengracht")
    h1 = np.array([[t * 0.1, 10 + t * 0.1, 38.0, 0.0, 1.0, 0.0, 0.0] for t in range(60)])
    h2 = np.array([[t * 0.1, 40.0, 60 - t * 0.1, -1.57, 0.0, -1.0, 0.0] for t in range(60)])
    cvm = gracht.Predictor("cvm")
    (f1, f2), dt = cvm.predict(m, [h1, h2], horizon_s=4.0)
    assert dt == pytest.approx(0.4) and f1.shape == (10, 2)
    assert np.allclose(f1[-1], [15.9 + 4.0, 38.0])
    lbm = gracht.Predictor("lbm")
    batch, _ = lbm.predict(m, [h1, h2])
    one, _ = lbm.predict(m, [h1, h2], agents=[1])
    assert np.allclose(batch[1], one[0], atol=1e-6)
    assert batch[0].shape[1] == 2


def test_bad_input_raises_with_the_command_lines_message(tmp_path):
    with pytest.raises(gracht.GrachtError, match="unknown map `nowhere`"):
        gracht.Map("nowhere")
    with pytest.raises(gracht.GrachtError, match="unknown goal estimator `nothing`"):
        gracht.Autopilot(gracht.Map("PG"), method="ia-mppi-nothing")
    bad = tmp_path / "bad.toml"
    bad.write_text("code = 'X'\nname = 'x'\nwidth_m = -1\n")
    with pytest.raises(gracht.GrachtError, match="bad.toml"):
        gracht.Map(str(bad))
    pilot = small_pilot()
    with pytest.raises(gracht.GrachtError, match="six numbers"):
        pilot.step(0.0, np.zeros(5))
    with pytest.raises(gracht.GrachtError, match="not finite"):
        pilot.step(0.0, np.array([np.nan, 0, 0, 0, 0, 0.0]))
    pilot.step(1.0, np.array([9.7, 38.6, 0, 0, 0, 0.0]))
    with pytest.raises(gracht.GrachtError, match="time goes back"):
        pilot.step(0.5, np.array([9.7, 38.6, 0, 0, 0, 0.0]))
    with pytest.raises(gracht.GrachtError, match="2 states but 1 ids"):
        pilot.step(2.0, np.zeros(6), np.zeros((2, 6)), [3])
    with pytest.raises(gracht.GrachtError, match="model"):
        gracht.Predictor("lbm", model=str(tmp_path / "missing"))


def test_the_example_script_crosses_the_junction():
    import runpy

    ns = runpy.run_path(str(ROOT / "examples" / "python" / "plan_crossing.py"), run_name="example")
    arrived, gap, inside, wall = ns["sail"](samples=256, threads=1)
    assert arrived is not None and arrived < 120
    assert gap > 2.0
    assert len(wall) == len(inside) and (wall >= inside).all()


def test_suite_gives_the_rows_of_the_command_line(tmp_path):
    exe = ROOT / "target" / "release" / "gracht"
    if not exe.exists():
        pytest.skip("the release binary is built by the README's commands")
    args = dict(methods=["centralized", "ia-mppi-cvm"], experiments=1, maps=["PG"],
                n_samples=64, n_steps=20)
    rows = gracht.suite("high", tmp_path / "py", **args)
    assert [r["method"] for r in rows] == ["centralized", "ia-mppi-cvm"]
    assert rows[0]["experiment"] == "prinsengracht-000"
    subprocess.run(
        [str(exe), "suite", "high", "--methods", "centralized,ia-mppi-cvm", "--experiments", "1",
         "--maps", "PG", "--samples", "64", "--steps", "20", "--quiet",
         "--out", str(tmp_path / "cli")],
        check=True,
    )
    assert (tmp_path / "py" / "runs.csv").read_text() == (tmp_path / "cli" / "runs.csv").read_text()
    with pytest.raises(gracht.GrachtError, match="unknown suite"):
        gracht.suite("nothing", tmp_path / "x")


def test_configs_come_as_dicts_or_files(tmp_path):
    m = gracht.Map("PG")
    own = np.array([9.7, 38.6, 0.0, 0.0, 0.0, 0.0])
    a = gracht.Autopilot(m, method="ia-mppi-cvm", config={"planner": {"n_samples": 128, "n_steps": 30, "n_threads": 1, "seed": 2}})
    f = tmp_path / "c.toml"
    f.write_text("[planner]\nn_samples = 128\nn_steps = 30\nn_threads = 1\nseed = 2\n")
    b = gracht.Autopilot(m, method="ia-mppi-cvm", config=str(f))
    for p in (a, b):
        p.set_goal((9.7, 38.6), (66.1, 29.4))
    ca, cb = a.step(0.0, own), b.step(0.0, own)
    assert ca["planned"].shape == (31, 6)
    assert np.array_equal(ca["thrust"], cb["thrust"])
    with pytest.raises(gracht.GrachtError, match="n_sample"):
        gracht.Autopilot(m, config={"planner": {"n_sample": 5}})
    f.write_text("[planner]\nn_samples = -1\n")
    with pytest.raises(gracht.GrachtError, match="c.toml"):
        gracht.Autopilot(m, config=str(f))
