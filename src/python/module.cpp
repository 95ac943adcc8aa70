// loopsim._core: the Python binding of the C++ API (<loopsim/loopsim.hpp>), wrapped by the
// package loopsim (src/python/loopsim/__init__.py). What it hands out:
//   Scene       a scene file and its model (load_scene); a Simulation keeps its Scene alive
//   Simulation  the Data of one run: start / step / advance_to / finish / run, the state as numpy
//               views (read-only, they follow the run: copy() to keep a value), readings at the
//               current state, joint efforts and driver motion set between steps, one frame
//               rendered to a numpy image
//   model_report / run_scene   `loopsim check --json` and `loopsim run`, as JSON text (the package
//               turns it into dicts)
// Errors: InputError (FILE:LINE: error: ...) → loopsim.InputError (a ValueError);
// std::invalid_argument → ValueError; std::logic_error (a reading before start()) → RuntimeError.
// The long calls (stepping, run_scene) release the GIL.
#include <pybind11/eigen.h>
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstring>
#include <memory>
#include <optional>
#include <stdexcept>

#include "app/rendering.hpp"
#include "app/run_scene.hpp"
#include "loopsim/loopsim.hpp"
#include "solver/mobility.hpp"
#if LOOPSIM_WITH_RENDER
#include "render/frame_settings.hpp"
#include "render/renderer.hpp"
#endif

namespace py = pybind11;

namespace loopsim::python {

namespace {

// A scene and its model, shared by the Python objects that refer to them.
struct PyScene {
  std::shared_ptr<LoadedScene> loaded;
};

// A Simulation with what the binding adds: the renderer of render(), the vehicle channels of
// channels(), both made on first use (no renderer in a build without it: render() raises).
struct PySimulation {
  std::shared_ptr<LoadedScene> loaded;
  std::unique_ptr<Simulation> sim;
#if LOOPSIM_WITH_RENDER
  std::optional<render::FrameSettings> frame;
  std::unique_ptr<render::Renderer> renderer;
#endif
  std::unique_ptr<VehicleChannels> channels;

  explicit PySimulation(const PyScene& s) : loaded(s.loaded), sim(std::make_unique<Simulation>(loaded->model, loaded->scene)) {}
};

py::dict stats_dict(const RunStats& st) {
  py::dict d;
  d["wall_time_s"] = st.wall_time_s;
  d["cpu_time_s"] = st.cpu_time_s;
  d["steps"] = st.steps;
  d["rejected_steps"] = st.rejected_steps;
  d["rhs_evaluations"] = st.rhs_evaluations;
  d["factorizations"] = st.factorizations;
  d["jacobian_evaluations"] = st.jacobian_evaluations;
  d["newton_iterations"] = st.newton_iterations;
  d["position_iterations"] = st.position_iterations;
  d["velocity_iterations"] = st.velocity_iterations;
  d["projections_at_floor"] = st.projections_at_floor;
  d["singular_steps"] = st.singular_steps;
  d["singular_passages"] = st.singular_passages;
  d["max_position_violation"] = st.max_position_violation;
  d["max_velocity_violation"] = st.max_velocity_violation;
  d["energy_tracked"] = st.energy_tracked;
  if (st.energy_tracked) {
    d["energy_initial"] = st.energy_initial;
    d["energy_final"] = st.energy_final;
    d["max_energy_drift"] = st.max_energy_drift;
  }
  return d;
}

py::dict result_dict(const RunResult& r) {
  py::dict d;
  d["ok"] = r.ok;
  d["interrupted"] = r.interrupted;
  d["output_failed"] = r.output_failed;
  d["failure"] = r.failure;
  d["t_end"] = r.t_end;
  d["stats"] = stats_dict(r.stats);
  return d;
}

// A read-only numpy view of a vector the simulation owns; `owner` keeps it alive, and a new
// start() reuses the vector (Simulation::start), so the view stays valid across runs.
py::array view(const VecX& x, py::handle owner) {
  py::array a(py::dtype::of<double>(), {x.size()}, {sizeof(double)}, x.data(), owner);
  a.attr("flags").attr("writeable") = false;
  return a;
}

py::array_t<double> matrix4(const Transform& X) {
  py::array_t<double> m({4, 4});
  auto r = m.mutable_unchecked<2>();
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) r(i, j) = i < 3 ? (j < 3 ? X.R(i, j) : X.p(i)) : (j < 3 ? 0.0 : 1.0);
  return m;
}

std::vector<std::string> scalar_joint_names(const Model& m) {
  std::vector<std::string> names;
  for (const Joint& j : m.joints)
    if (has_scalar_coordinate(j.type)) names.push_back(j.name);
  return names;
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "loopsim: mechanisms with kinematic loops in Cartesian coordinates (modified local parametrization)";
  m.attr("__version__") = version();
  py::register_exception<InputError>(m, "InputError", PyExc_ValueError);
  py::register_exception<OutputError>(m, "OutputError", PyExc_OSError);

  py::class_<PyScene>(m, "Scene", "A scene file and the model it names (loopsim.load)")
      .def_property_readonly("name", [](const PyScene& s) { return s.loaded->scene.name; })
      .def_property_readonly("file", [](const PyScene& s) { return s.loaded->scene.file; })
      .def_property_readonly("model_file", [](const PyScene& s) { return s.loaded->scene.model; })
      .def_property_readonly("duration", [](const PyScene& s) { return s.loaded->scene.duration; })
      .def_property_readonly("nb", [](const PyScene& s) { return s.loaded->model.nb(); }, "moving bodies")
      .def_property_readonly("ngc", [](const PyScene& s) { return s.loaded->model.ngc(); }, "6 per body")
      .def_property_readonly("ncn", [](const PyScene& s) { return s.loaded->model.ncn(); }, "constraint rows")
      .def_property_readonly("bodies", [](const PyScene& s) {
        std::vector<std::string> n;
        for (const Body& b : s.loaded->model.bodies) n.push_back(b.name);
        return n;
      })
      .def_property_readonly("links", [](const PyScene& s) {
        std::vector<std::string> n;
        for (const Link& l : s.loaded->model.links) n.push_back(l.name);
        return n;
      })
      .def_property_readonly("joints", [](const PyScene& s) { return scalar_joint_names(s.loaded->model); },
                             "1-DOF joints and loops (those with a position, a velocity and an effort)")
      .def_property_readonly("drivers", [](const PyScene& s) {
        std::vector<std::string> n;
        for (const Driver& d : s.loaded->model.drivers) n.push_back(d.name);
        return n;
      })
      .def_property_readonly("warnings", [](const PyScene& s) {
        std::vector<std::string> w;
        for (const Diagnostic& d : s.loaded->warnings) w.push_back(d.str());
        return w;
      });

  m.def(
      "load",
      [](const std::string& scene, const std::vector<std::string>& overrides, const std::vector<std::string>& package_path) {
        return PyScene{std::shared_ptr<LoadedScene>(load_scene(scene, overrides, package_path))};
      },
      py::arg("scene"), py::arg("overrides") = std::vector<std::string>{}, py::arg("package_path") = std::vector<std::string>{},
      "Reads a scene (YAML) and its model; overrides are 'key=value' as loopsim run --set takes them");

  m.def(
      "_model_report",
      [](const std::string& urdf, bool floating_base, const std::vector<std::string>& package_path, const std::string& loops,
         bool strict) {
        UrdfOptions o;
        o.strict = strict;
        o.package_path = package_path;
        o.loops_file = loops;
        o.base = floating_base ? BaseMode::Floating : BaseMode::Fixed;
        Diagnostics diag;
        const Model model = load_model(urdf, o, diag);
        const MobilityReport rep = analyze_mobility(model);
        return model_report_json(model, rep, diag);
      },
      py::arg("urdf"), py::arg("floating_base") = false, py::arg("package_path") = std::vector<std::string>{},
      py::arg("loops") = std::string(), py::arg("strict") = false);

  m.def(
      "_run_scene",
      [](const std::string& scene, const std::string& out, const std::vector<std::string>& overrides,
         const std::vector<std::string>& package_path) {
        RunRequest rq;
        rq.scene = scene;
        rq.out = out;
        rq.sets = overrides;
        rq.package_path = package_path;
        RunOutcome o;
        {
          py::gil_scoped_release release;
          o = run_scene(rq);
        }
        const char* exit = o.exit == RunExit::Ok ? "ok" : o.exit == RunExit::Failed ? "failed" : o.exit == RunExit::BadInput ? "bad_input" : "interrupted";
        py::dict d;
        d["exit"] = exit;
        d["dir"] = o.dir.string();
        d["summary"] = o.summary ? run_summary_text(*o.summary) : std::string();
        d["report"] = o.report;
        d["error"] = o.error;
        d["warnings"] = o.warnings;
        return d;
      },
      py::arg("scene"), py::arg("out") = std::string(), py::arg("overrides") = std::vector<std::string>{},
      py::arg("package_path") = std::vector<std::string>{});

  py::class_<PySimulation>(m, "Simulation", "One run of a scene: start, step / advance_to, finish")
      .def(py::init<const PyScene&>(), py::arg("scene"))
      .def(
          "start",
          [](PySimulation& s, std::optional<Eigen::Ref<const VecX>> q, std::optional<Eigen::Ref<const VecX>> v) {
            State st;
            if (q || v) {
              if (!q || !v) throw std::invalid_argument("start(q, v): give both or neither");
              st.q = *q;
              st.v = *v;
            } else {
              st = s.sim->initial_state();
            }
            s.sim->start(st);
          },
          py::arg("q") = py::none(), py::arg("v") = py::none(),
          "Starts at t = 0 from the scene's assembled initial state, or from (q, v) given")
      .def("step", [](PySimulation& s) { return s.sim->step(); }, py::call_guard<py::gil_scoped_release>(),
           "One accepted step; False when the run failed, was stopped or is at end_time")
      .def("advance_to", [](PySimulation& s, double t) { return s.sim->advance_to(t); }, py::arg("t"), py::call_guard<py::gil_scoped_release>(),
           "Steps until the time is exactly t; False when the run fails first")
      .def("finish", [](PySimulation& s) { return result_dict(s.sim->finish()); })
      .def(
          "run",
          [](PySimulation& s) {
            RunResult r;
            {
              py::gil_scoped_release release;
              State st = s.sim->initial_state();
              r = s.sim->run(st, {});
            }
            return result_dict(r);
          },
          "Runs the scene from its initial state to its duration (no files written)")
      .def_property("end_time", [](PySimulation& s) { return s.sim->end_time(); }, [](PySimulation& s, double t) { s.sim->set_end_time(t); })
      .def_property_readonly("started", [](PySimulation& s) { return s.sim->started(); })
      .def_property_readonly("time", [](PySimulation& s) { return s.sim->time(); })
      .def_property_readonly("q", [](py::object self) { return view(self.cast<PySimulation&>().sim->state().q, self); },
                             "positions (7 per body: COM position, unit quaternion w x y z); a read-only view")
      .def_property_readonly("v", [](py::object self) { return view(self.cast<PySimulation&>().sim->state().v, self); },
                             "velocities (6 per body: COM velocity in the world, angular velocity in body axes); a read-only view")
      .def_property_readonly("z", [](py::object self) { return view(self.cast<PySimulation&>().sim->state().z, self); },
                             "the effects' auxiliary states; a read-only view")
      .def_property_readonly("result", [](PySimulation& s) { return result_dict(s.sim->result()); })
      .def("accelerations", [](PySimulation& s) { return VecX(s.sim->accelerations()); }, "v̇ at the current state (Eq. 23)")
      .def("multipliers", [](PySimulation& s) { return VecX(s.sim->multipliers()); }, "λ at the current state (Eq. 23)")
      .def("energy", [](PySimulation& s) { return s.sim->energy(s.sim->state()); }, "kinetic + potential of the active effects (J)")
      .def("joint_position", [](PySimulation& s, const std::string& j) { return s.sim->joint_position(j); }, py::arg("joint"))
      .def("joint_velocity", [](PySimulation& s, const std::string& j) { return s.sim->joint_velocity(j); }, py::arg("joint"))
      .def("link_pose", [](PySimulation& s, const std::string& l) { return matrix4(s.sim->link_pose(l)); }, py::arg("link"),
           "the link frame in the world as a 4x4 homogeneous matrix")
      .def("set_joint_effort", [](PySimulation& s, const std::string& j, double u) { s.sim->set_joint_effort(j, u); },
           py::arg("joint"), py::arg("effort"), "N m (revolute) or N (prismatic), held until set again")
      .def("set_driver", [](PySimulation& s, const std::string& d, double value, double rate) { s.sim->set_driver(d, value, rate); },
           py::arg("driver"), py::arg("value"), py::arg("rate") = 0.0, "the driver's motion from now: value + rate (t - now)")
      .def(
          "reactions",
          [](PySimulation& s, std::optional<std::vector<std::string>> names) {
            const Model& model = s.loaded->model;
            std::vector<int> joints;
            if (names) {
              for (const std::string& n : *names) {
                const int j = model.find_joint(n);
                if (j < 0) throw std::invalid_argument("reactions: '" + n + "' is not a joint or loop of " + model.file);
                joints.push_back(j);
              }
            } else {
              OutputSettings all;
              all.all_reactions = true;
              joints = reaction_joints(model, all);
            }
            const VecX& lambda = s.sim->multipliers();
            const auto r = joint_reactions(model, joints, s.sim->state().q, lambda);
            py::dict d;
            for (size_t k = 0; k < joints.size(); ++k) {
              py::dict w;
              w["force"] = Vec3(r[k].force);
              w["torque"] = Vec3(r[k].torque);
              w["point"] = Vec3(r[k].point);
              d[py::str(model.joints[joints[k]].name)] = w;
            }
            return d;
          },
          py::arg("joints") = py::none(),
          "the wrench each joint's predecessor exerts on its successor (world frame; torque about 'point')")
      .def(
          "channels",
          [](PySimulation& s) {
            if (!s.channels) s.channels = std::make_unique<VehicleChannels>(*s.sim, std::string());
            const State& st = s.sim->state();
            const VecX& vdot = s.sim->accelerations();
            const std::vector<double> row = s.channels->evaluate(st.t, st.q, st.v, st.z, &vdot);
            py::dict d;
            const auto& cols = VehicleChannels::columns();
            for (size_t k = 0; k < cols.size(); ++k) d[py::str(cols[k])] = row[k];
            return d;
          },
          "the vehicle channels (channels.csv's columns) at the current state")
      .def(
          "render",
          [](PySimulation& s, int width, int height) -> py::array_t<std::uint8_t> {
#if !LOOPSIM_WITH_RENDER
            (void)s, (void)width, (void)height;
            throw std::runtime_error(kRenderNotBuilt);  // RuntimeError in Python
#else
            const Scene& scene = s.loaded->scene;
            if (!s.frame) s.frame = render::frame_settings(scene.render);
            render::FrameSettings& f = *s.frame;
            if (width > 0 && height > 0 && (width != f.options.width || height != f.options.height)) {
              f.options.width = width;
              f.options.height = height;
              s.renderer.reset();
            }
            if (!s.renderer) s.renderer = std::make_unique<render::Renderer>(f.options);
            const State& st = s.sim->state();
            const render::Image img = render::draw_frame(*s.renderer, s.loaded->model, f, link_poses(s.loaded->model, st.q), st.t);
            py::array_t<std::uint8_t> a({img.height, img.width, 4});
            std::memcpy(a.mutable_data(), img.rgba.data(), img.rgba.size());
            return a;
#endif
          },
          py::arg("width") = 0, py::arg("height") = 0,
          "the current pose drawn with the scene's render settings, as an (height, width, 4) RGBA uint8 array");
}

}  // namespace loopsim::python
