"""The Python module held to the CLI it wraps and to closed-form motions.

Run by ctest (tests/CMakeLists.txt) with PYTHONPATH=build/python, LOOPSIM_EXE (the CLI) and
LOOPSIM_MODELS_DIR set.
"""
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import loopsim

MODELS = Path(os.environ.get("LOOPSIM_MODELS_DIR", Path(__file__).resolve().parents[2] / "models"))
EXE = os.environ.get("LOOPSIM_EXE", "loopsim")


def test_load_names_the_model():
    s = loopsim.load(str(MODELS / "examples/four_bar.yaml"))
    assert s.nb == 3 and s.ngc == 18
    assert "crank_pivot" in s.joints and "coupler_rocker" in s.joints
    assert s.duration == 10.0
    assert loopsim.load(str(MODELS / "examples/four_bar.yaml"), overrides=["duration=2"]).duration == 2.0


def test_bad_input_is_an_input_error_with_its_location(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("model: nowhere.urdf\nduration: 1\n")
    with pytest.raises(loopsim.InputError, match=r"nowhere\.urdf:0: error: no such file"):
        loopsim.load(str(bad))
    bad.write_text("model: ../four_bar.urdf\nduration: 1\neffects: [gravity, wind]\n")
    with pytest.raises(loopsim.InputError, match=r"bad\.yaml:3: error: .*wind"):
        loopsim.load(str(bad))
    with pytest.raises(loopsim.InputError, match=r"duration"):
        loopsim.load(str(MODELS / "examples/four_bar.yaml"), overrides=["duration=-1"])


def test_check_is_the_clis_report():
    urdf = str(MODELS / "examples/four_bar.urdf")
    cli = json.loads(subprocess.run([EXE, "check", urdf, "--json"], check=True, capture_output=True, text=True).stdout)
    assert loopsim.check(urdf) == cli
    assert cli["dof_rank"] == 1 and cli["loops"][0]["name"] == "coupler_rocker"


def test_run_is_deterministic_and_counts_like_the_cli(tmp_path):
    scene = str(MODELS / "examples/four_bar.yaml")
    sim = loopsim.Simulation(loopsim.load(scene, overrides=["duration=1"]))
    r = sim.run()
    assert r["ok"], r["failure"]
    out = loopsim.run_scene(scene, str(tmp_path / "run"), overrides=["duration=1"])
    assert out["exit"] == "ok" and out["summary"]["status"] == "ok"
    assert (tmp_path / "run" / "joints.csv").exists()
    # The same integration: the step loop is the same code with or without outputs.
    assert r["stats"]["steps"] == out["summary"]["steps"]
    assert r["stats"]["rhs_evaluations"] == out["summary"]["rhs_evaluations"]


def test_state_is_a_read_only_view_that_follows_the_run():
    sim = loopsim.Simulation(loopsim.load(str(MODELS / "examples/pendulum.yaml")))
    sim.start()
    q = sim.q
    assert q.shape == (7,) and not q.flags.writeable
    before = q.copy()
    sim.advance_to(0.1)
    assert sim.time == 0.1
    assert not np.array_equal(q, before), "a view, not a copy: it moved with the run"
    with pytest.raises(ValueError):
        q[0] = 1.0
    np.testing.assert_allclose(np.linalg.norm(sim.q[3:7]), 1.0, atol=1e-15)
    # A new run reuses the state's storage: the view reads it, it does not dangle.
    sim.start()
    sim.advance_to(0.05)
    np.testing.assert_array_equal(q, sim.q)


def test_readings_before_start_and_unknown_names_say_why():
    sim = loopsim.Simulation(loopsim.load(str(MODELS / "examples/pendulum.yaml")))
    with pytest.raises(RuntimeError, match="start"):
        sim.step()
    sim.start()
    with pytest.raises(ValueError, match="nowhere"):
        sim.set_joint_effort("nowhere", 1.0)
    with pytest.raises(ValueError, match="nowhere"):
        sim.link_pose("nowhere")


def test_pd_loop_settles_where_its_torque_balances_gravity():
    # The pendulum (1 kg at 1 m, horizontal at 0, gravity's moment m g cos(theta) about its axis)
    # under u = kp (0 - theta) - kd theta' at 1 kHz settles where kp theta = m g cos(theta) (the C++
    # test Stepping.PdLoopThroughStepSettlesWhereItsTorqueBalancesGravity holds the same loop to
    # 1e-8 rad; here the module's path: names, views, the GIL released while stepping).
    sim = loopsim.Simulation(loopsim.load(str(MODELS / "examples/pendulum.yaml")))
    sim.start()
    kp, kd, g = 50.0, 10.0, 9.81
    for k in range(1, 8001):
        sim.set_joint_effort("pivot", -kp * sim.joint_position("pivot") - kd * sim.joint_velocity("pivot"))
        assert sim.advance_to(k * 1e-3)
    theta = 0.0
    for _ in range(30):
        theta -= (-kp * theta + g * math.cos(theta)) / (-kp - g * math.sin(theta))
    assert abs(sim.joint_position("pivot") - theta) < 1e-8
    assert not sim.finish()["stats"]["energy_tracked"]


def test_hanging_pendulum_reaction_and_pose():
    sim = loopsim.Simulation(loopsim.load(str(MODELS / "examples/pendulum.yaml")))
    # Start from a state given as arrays: the bob straight below the pivot, at rest.
    q = np.array([0.0, 0.0, -1.0, math.cos(math.pi / 4), 0.0, math.sin(math.pi / 4), 0.0])
    sim.start(q, np.zeros(6))
    r = sim.reactions()["pivot"]
    np.testing.assert_allclose(r["force"], [0.0, 0.0, 9.81], atol=1e-9)
    assert np.abs(sim.accelerations()).max() < 1e-9
    X = sim.link_pose("arm")
    np.testing.assert_allclose(X @ [1.0, 0.0, 0.0, 1.0], [0.0, 0.0, -1.0, 1.0], atol=1e-12)


def test_render_gives_an_rgba_image():
    sim = loopsim.Simulation(loopsim.load(str(MODELS / "examples/four_bar.yaml")))
    sim.start()
    try:
        img = sim.render(160, 120)
    except RuntimeError as e:
        # A loopsim built without the renderer (LOOPSIM_WITH_RENDER=OFF) says so, and only that.
        if str(e).startswith("rendering is not built into this loopsim"):
            pytest.skip(str(e))
        raise
    assert img.shape == (120, 160, 4) and img.dtype == np.uint8
    # The links are drawn: more than the ground's and the sky's colours in the picture.
    assert len(np.unique(img.reshape(-1, 4), axis=0)) > 20


@pytest.mark.parametrize("script,args", [("four_bar_pd.py", []), ("jturn_channels.py", ["PLOT"])])
def test_examples_run_from_their_folder(script, args, tmp_path):
    folder = MODELS / "examples" / "python"
    argv = [sys.executable, script] + [str(tmp_path / "plot.png") if a == "PLOT" else a for a in args]
    p = subprocess.run(argv, cwd=folder, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    if script == "four_bar_pd.py":
        # The crank starts at 2 rad/s; the loop brings it to rest (measured 2e-5 rad/s at 4 s, the
        # transient of a loop whose inertia changes with the pose). Without the loop it keeps
        # turning at O(1) rad/s: 1e-4 separates the two by four decades either way.
        rate = float(p.stdout.split("rate ")[-1].split(" rad/s")[0])
        assert abs(rate) < 1e-4, p.stdout
    else:
        # The J-turn stepped from Python (advance_to every 10 ms) ends where `loopsim run` ends:
        # its last channels.csv row. The 10 ms landings change the step sequence at tolerance
        # 1e-6; the printed figures have two decimals, so they agree to 0.01.
        printed = p.stdout.split("J-turn to t = ")[1]
        yaw = float(printed.split("yaw rate ")[1].split(" deg/s")[0])
        roll = float(printed.split("roll ")[1].split(" deg")[0])
        out = loopsim.run_scene(str(MODELS / "scenes/jturn.yaml"), str(tmp_path / "cli"), overrides=["render.enabled=false"])
        rows = (tmp_path / "cli" / "channels.csv").read_text().splitlines()
        cols, last = rows[0].split(","), rows[-1].split(",")
        assert out["exit"] == "ok"
        assert abs(yaw - float(last[cols.index("yaw_rate_deg_s")])) <= 0.01
        assert abs(roll - float(last[cols.index("roll_deg")])) <= 0.01


def _readme_block(language):
    text = (MODELS.parent / "README.md").read_text()
    start = text.index("## loopsim as a library")
    fence = "```" + language + "\n"
    at = text.index(fence, start) + len(fence)
    return text[at:text.index("```", at)]


def test_readme_python_block_runs_from_the_repository_root():
    p = subprocess.run([sys.executable, "-c", _readme_block("python")], cwd=MODELS.parent, capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    t, angle = map(float, lines[0].split()[:2])
    assert t == 4.0 and abs(angle - 0.192573) < 1e-5  # where 50 theta = 9.81 cos(theta)
    assert lines[1] == "1"


def test_readme_cpp_block_is_the_program_the_install_test_builds():
    assert _readme_block("cpp") == (MODELS.parent / "tests/install/project/main.cpp").read_text()
