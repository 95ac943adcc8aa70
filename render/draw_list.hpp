// Plain draw items, no GL (DESIGN.md §6, MuJoCo's mjvScene): what to draw, where, in which colour.
// build_scene() turns a model's visuals and the world poses of its links into this list; the GL
// renderer draws it. Both sides can be tested alone.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "common/math.hpp"
#include "model/model.hpp"

namespace loopsim::render {

struct DrawItem {
  enum class Shape { Box, Cylinder, Sphere, Mesh };
  Shape shape = Shape::Box;
  std::string mesh_path;                 // Mesh: resolved file (loaded once through assimp)
  Transform X_WG;                        // geometry frame in the world
  Vec3 scale = Vec3::Ones();             // box: edge lengths; cylinder: (2r, 2r, length) along z;
                                         // sphere: (2r, 2r, 2r); mesh: the URDF scale
  std::array<float, 4> rgba{0.7f, 0.7f, 0.7f, 1.0f};
  int link = -1;                         // index in Model::links
};

// X_WL per link (Model::links order), e.g. from link_poses(model, q) or a bodies.csv row.
std::vector<DrawItem> build_scene(const Model& model, const std::vector<Transform>& X_WL);

// The world axis-aligned bounding box of the items (meshes by their vertices' box, scaled):
// {lo, hi}; {0, 0} when there are none.
std::pair<Vec3, Vec3> bounding_box(const std::vector<DrawItem>& items);

}  // namespace loopsim::render
