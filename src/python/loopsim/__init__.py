"""loopsim: mechanisms with kinematic loops, simulated in Cartesian coordinates with the modified
local parametrization method.

    import loopsim
    scene = loopsim.load("models/examples/four_bar.yaml")
    sim = loopsim.Simulation(scene)
    sim.start()
    while sim.time < 2.0:
        sim.set_joint_effort("crank", 5.0 * (1.0 - sim.joint_position("crank")) - 0.5 * sim.joint_velocity("crank"))
        sim.advance_to(sim.time + 1e-3)
    print(sim.finish()["stats"]["steps"])

check(urdf) returns the model report of `loopsim check --json` as a dict; run_scene(scene) runs
a scene to its output folder as `loopsim run` does and returns its summary.json as a dict.
"""
import json as _json

from ._core import InputError, OutputError, Scene, Simulation, __version__, load
from . import _core

__all__ = ["InputError", "OutputError", "Scene", "Simulation", "__version__", "load", "check", "run_scene"]


def check(urdf, *, floating_base=False, package_path=(), loops="", strict=False):
    """The model report (`loopsim check --json`) of a URDF with loop tags, as a dict."""
    return _json.loads(_core._model_report(str(urdf), floating_base, [str(p) for p in package_path], str(loops), strict))


def run_scene(scene, out="", *, overrides=(), package_path=()):
    """Runs a scene to its outputs in `out` (default out/<scene name>), as `loopsim run` does.

    Returns a dict: exit ("ok", "failed", "interrupted"), dir, summary (summary.json as a dict),
    report (the text `loopsim run` prints), error (one line, empty when ok), warnings.
    Raises InputError for a bad scene, model, output folder or reference block.
    """
    r = _core._run_scene(str(scene), str(out), [str(o) for o in overrides], [str(p) for p in package_path])
    if r["exit"] == "bad_input":
        raise InputError(r["error"])
    r["summary"] = _json.loads(r["summary"]) if r["summary"] else None
    return r
