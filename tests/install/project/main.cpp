// The README's C++ example: a scene loaded, stepped with a PD loop on a joint, and finished.
// Usage: pendulum_steps SCENE.yaml JOINT
#include <cstdio>
#include <loopsim/loopsim.hpp>

int main(int argc, char** argv) {
  if (argc != 3) return 2;
  try {
    auto loaded = loopsim::load_scene(argv[1], {"duration=4"});
    loopsim::Simulation sim(loaded->model, loaded->scene);
    sim.start(sim.initial_state());
    for (int k = 1; k <= 4000; ++k) {  // a PD loop at 1 kHz
      sim.set_joint_effort(argv[2], -50.0 * sim.joint_position(argv[2]) - 10.0 * sim.joint_velocity(argv[2]));
      if (!sim.advance_to(k * 1e-3)) break;
    }
    const loopsim::RunResult r = sim.finish();
    std::printf("loopsim %s: %s at t = %g s, %ld steps, %s = %.6f\n", loopsim::version(), r.ok ? "ok" : r.failure.c_str(), r.t_end,
                r.stats.steps, argv[2], sim.joint_position(argv[2]));
    return r.ok ? 0 : 1;
  } catch (const loopsim::InputError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
}
