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

// A mesh's triangles reordered for the post-transform vertex cache (llvmpipe's vertex stage is the
// cost of a large mesh), then, with `simplify`, for meshes of 256 triangles or more, a chain of
// simplified levels (meshoptimizer) after them in the same index array: the first at ≤ 0.5 % of
// the mesh's extent and at most an eighth of its triangles, each next one simplified from the one
// before to a quarter of its triangles, until fewer than 256 are left or a level would keep more
// than half of its input. A level's error bound is the sum of the deviations of the
// simplifications that led to it (each measured against its own input), so it bounds the
// deviation from the full mesh.
struct MeshLevels {
  std::vector<std::uint32_t> indices;  // the full mesh, then each simplified level
  std::uint32_t full_count = 0;        // the full mesh: indices [0, full_count)
  struct Level {
    std::uint32_t first = 0, count = 0;  // its index range
    double error = 0.0;                  // bound on its deviation from the full mesh, mesh units
  };
  std::vector<Level> levels;           // coarser after finer
};
MeshLevels mesh_levels(const std::vector<float>& vertices, const std::vector<std::uint32_t>& indices, bool simplify);

struct MeshData {
  std::string path;                     // the file, absolute and normalized
  std::vector<float> vertices;          // x, y, z, nx, ny, nz per vertex, in the file's frame and units
  std::vector<std::uint32_t> indices;   // three per triangle
  Vec3 min = Vec3::Zero(), max = Vec3::Zero();  // bounding box of the vertices
  bool closed = false;                  // closed_outward(vertices, indices): back faces may be culled
  MeshLevels drawn;                     // what the renderers draw (MeshCache::get makes it, once per file)
  std::size_t vertex_count() const { return vertices.size() / 6; }
  std::size_t triangle_count() const { return indices.size() / 3; }
};

// Reads one file through assimp (triangulated, node transforms applied, identical vertices
// joined; smooth normals with a 60° crease where the file has none — STL facet normals are
// always regenerated). Collada's <unit> is applied and its <up_axis> ignored, so coordinates
// stay as written, as URDF tools expect. Throws RenderError naming the path.
MeshData load_mesh_file(const std::string& path);

// True when the triangles bound solids wound outwards: with vertices welded by position (normals
// may split them at creases), every directed edge (a, b) occurs once and its reverse (b, a) once,
// and every connected component encloses a positive signed volume. From outside such a mesh no back face is ever seen,
// so the renderer culls them (and stores back faces in the shadow map); CAD exports of solids are
// usually closed. Degenerate triangles are ignored; a mesh with an open border, a non-manifold or
// inconsistently wound edge, or inward winding is not closed and is drawn from both sides.
bool closed_outward(const std::vector<float>& vertices, const std::vector<std::uint32_t>& indices);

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
