#include "render/draw_list.hpp"

namespace loopsim::render {

std::vector<DrawItem> build_scene(const Model& model, const std::vector<Transform>& X_WL) {
  std::vector<DrawItem> items;
  for (size_t l = 0; l < model.links.size(); ++l) {
    for (const VisualSpec& v : model.links[l].visuals) {
      DrawItem d;
      d.link = static_cast<int>(l);
      d.X_WG = X_WL[l] * v.X_LV;
      const GeometrySpec& g = v.geometry;
      switch (g.kind) {
        case GeometrySpec::Kind::Box:
          d.shape = DrawItem::Shape::Box;
          d.scale = g.size;
          break;
        case GeometrySpec::Kind::Cylinder:
          d.shape = DrawItem::Shape::Cylinder;
          d.scale = Vec3(2 * g.radius, 2 * g.radius, g.length);
          break;
        case GeometrySpec::Kind::Sphere:
          d.shape = DrawItem::Shape::Sphere;
          d.scale = Vec3::Constant(2 * g.radius);
          break;
        case GeometrySpec::Kind::Mesh:
          d.shape = DrawItem::Shape::Mesh;
          d.mesh_path = g.mesh_path;
          d.scale = g.scale;
          break;
      }
      if (v.material.has_color)
        d.rgba = {static_cast<float>(v.material.rgba(0)), static_cast<float>(v.material.rgba(1)),
                  static_cast<float>(v.material.rgba(2)), static_cast<float>(v.material.rgba(3))};
      items.push_back(std::move(d));
    }
  }
  return items;
}

}  // namespace loopsim::render
