// What a loopsim built without the renderer (CMake option LOOPSIM_WITH_RENDER=OFF) says where
// frames are asked for: a scene with render.enabled (`loopsim run`, at the render block's line),
// `loopsim render` and Simulation.render(). Everything else (runs without frames, sweeps, the K&C
// rig, the plots) is the same in both builds.
#pragma once

namespace loopsim {

inline constexpr const char* kRenderNotBuilt =
    "rendering is not built into this loopsim (configure with LOOPSIM_WITH_RENDER=ON; needs libosmesa6-dev, "
    "libassimp-dev, libmeshoptimizer-dev)";

}  // namespace loopsim
