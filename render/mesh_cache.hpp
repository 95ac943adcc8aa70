// Mesh files (STL, OBJ, DAE, and whatever else assimp reads) as triangle lists with normals,
// loaded once per file and shared: the renderer asks MeshCache::shared() for every Mesh item it
// has not uploaded yet, so a file is parsed once per process however many renderers draw it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "common/math.hpp"

namespace loopsim::render {

struct MeshData {
  std::string path;                     // the file, absolute and normalized
  std::vector<float> vertices;          // x, y, z, nx, ny, nz per vertex, in the file's frame and units
  std::vector<std::uint32_t> indices;   // three per triangle
  Vec3 min = Vec3::Zero(), max = Vec3::Zero();  // bounding box of the vertices
  std::size_t vertex_count() const { return vertices.size() / 6; }
  std::size_t triangle_count() const { return indices.size() / 3; }
};

// Reads one file through assimp (triangulated, node transforms applied, identical vertices
// joined; smooth normals with a 60° crease where the file has none — STL facet normals are
// always regenerated). Collada's <unit> is applied and its <up_axis> ignored, so coordinates
// stay as written, as URDF tools expect. Throws RenderError naming the path.
MeshData load_mesh_file(const std::string& path);

class MeshCache {
 public:
  // The mesh of `path`, loaded on first use (a failed load is not cached). Thread-safe.
  std::shared_ptr<const MeshData> get(const std::string& path);
  // Files read so far (each successful or failed attempt at a file not yet cached counts one).
  int load_count() const;
  std::size_t size() const;
  void clear();

  // The process-wide cache the renderer uses.
  static MeshCache& shared();

 private:
  mutable std::mutex mutex_;
  std::map<std::string, std::shared_ptr<const MeshData>> meshes_;
  int loads_ = 0;
};

}  // namespace loopsim::render
