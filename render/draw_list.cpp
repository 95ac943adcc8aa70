#include "render/draw_list.hpp"

#include <limits>

#include "render/mesh_cache.hpp"
#include "render/renderer.hpp"

namespace loopsim::render {

namespace {

// A visual whose mesh file is missing (the parser warned): the link's first primitive collision
// shape if it has one, else a 2 cm magenta marker cube at the visual's origin.
const VisualSpec* stand_in(const Link& link) {
  for (const VisualSpec& c : link.collisions)
    if (c.geometry.kind != GeometrySpec::Kind::Mesh) return &c;
  return nullptr;
}

}  // namespace

std::vector<DrawItem> build_scene(const Model& model, const std::vector<Transform>& X_WL) {
  std::vector<DrawItem> items;
  for (size_t l = 0; l < model.links.size(); ++l) {
    for (const VisualSpec& visual : model.links[l].visuals) {
      DrawItem d;
      d.link = static_cast<int>(l);
      const bool missing = visual.geometry.kind == GeometrySpec::Kind::Mesh && visual.geometry.mesh_path.empty();
      const VisualSpec* collision = missing ? stand_in(model.links[l]) : nullptr;
      const VisualSpec& v = collision ? *collision : visual;
      d.X_WG = X_WL[l] * v.X_LV;
      const GeometrySpec& g = v.geometry;
      if (missing && !collision) {
        d.shape = DrawItem::Shape::Box;
        d.scale = Vec3::Constant(0.02);
        d.rgba = {0.9f, 0.1f, 0.8f, 1.0f};
        items.push_back(std::move(d));
        continue;
      }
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
      if (visual.material.has_color)
        d.rgba = {static_cast<float>(visual.material.rgba(0)), static_cast<float>(visual.material.rgba(1)),
                  static_cast<float>(visual.material.rgba(2)), static_cast<float>(visual.material.rgba(3))};
      items.push_back(std::move(d));
    }
  }
  return items;
}

std::pair<Vec3, Vec3> bounding_box(const std::vector<DrawItem>& items) {
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const DrawItem& d : items) {
    Vec3 a = -0.5 * d.scale.cwiseAbs(), b = -a;  // box, cylinder, sphere: centred, scale = extents
    if (d.shape == DrawItem::Shape::Mesh) {
      try {
        const auto mesh = MeshCache::shared().get(d.mesh_path);
        a = mesh->min.cwiseProduct(d.scale);
        b = mesh->max.cwiseProduct(d.scale);
        const Vec3 lo_ab = a.cwiseMin(b), hi_ab = a.cwiseMax(b);
        a = lo_ab;
        b = hi_ab;
      } catch (const RenderError&) {
        a = b = Vec3::Zero();  // the renderer reports the file
      }
    }
    for (int k = 0; k < 8; ++k) {
      const Vec3 corner((k & 1) ? b.x() : a.x(), (k & 2) ? b.y() : a.y(), (k & 4) ? b.z() : a.z());
      const Vec3 w = d.X_WG * corner;
      lo = lo.cwiseMin(w);
      hi = hi.cwiseMax(w);
    }
  }
  if (items.empty()) return {Vec3::Zero(), Vec3::Zero()};
  return {lo, hi};
}

}  // namespace loopsim::render
