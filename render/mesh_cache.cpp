#include "render/mesh_cache.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <system_error>

#include <assimp/Importer.hpp>
#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <meshoptimizer.h>

#include "render/renderer.hpp"

namespace loopsim::render {

namespace fs = std::filesystem;

namespace {

std::string normalized(const std::string& path) {
  if (path.empty()) throw RenderError("a mesh item has an empty mesh_path");
  std::error_code ec;
  const fs::path abs = fs::absolute(path, ec);
  return ec ? path : abs.lexically_normal().string();
}

std::string lower_extension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

}  // namespace

bool closed_outward(const std::vector<float>& v, const std::vector<std::uint32_t>& idx) {
  const std::size_t nv = v.size() / 6;
  if (idx.empty() || idx.size() % 3) return false;
  for (std::uint32_t k : idx)
    if (k >= nv) return false;
  // Each vertex to the first with the same position (bit for bit).
  std::vector<std::uint32_t> weld(idx.size());
  meshopt_generateShadowIndexBuffer(weld.data(), idx.data(), idx.size(), v.data(), nv, 3 * sizeof(float), 6 * sizeof(float));
  const auto p = [&](std::uint32_t k) { return Eigen::Vector3d(v[6 * k], v[6 * k + 1], v[6 * k + 2]); };
  // Connected components (union-find over welded vertices): each must enclose its own positive
  // volume — a mesh of two solids, one wound inwards, is not closed even if the sum is positive.
  std::vector<std::uint32_t> parent(nv);
  for (std::uint32_t k = 0; k < nv; ++k) parent[k] = k;
  const auto root = [&](std::uint32_t k) {
    while (parent[k] != k) k = parent[k] = parent[parent[k]];
    return k;
  };
  // The directed edges grouped by their first vertex (a counting sort: linear in the edges).
  std::vector<std::uint32_t> start(nv + 1, 0), to(weld.size());
  std::size_t edges = 0;
  for (std::size_t t = 0; t < weld.size(); t += 3) {
    const std::uint32_t a = weld[t], b = weld[t + 1], c = weld[t + 2];
    if (a == b || b == c || c == a) continue;  // degenerate: no area, no edges
    parent[root(b)] = root(a);
    parent[root(c)] = root(a);
    ++start[a + 1], ++start[b + 1], ++start[c + 1];
    edges += 3;
  }
  if (edges == 0) return false;
  for (std::size_t k = 0; k < nv; ++k) start[k + 1] += start[k];
  std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
  for (std::size_t t = 0; t < weld.size(); t += 3) {
    const std::uint32_t a = weld[t], b = weld[t + 1], c = weld[t + 2];
    if (a == b || b == c || c == a) continue;
    to[fill[a]++] = b, to[fill[b]++] = c, to[fill[c]++] = a;
  }
  // Each directed edge once (a vertex's edges, a handful, sorted in place), and its reverse too
  // (else a border or an inconsistently wound edge).
  for (std::size_t k = 0; k < nv; ++k) {
    std::sort(to.begin() + start[k], to.begin() + start[k + 1]);
    if (std::adjacent_find(to.begin() + start[k], to.begin() + start[k + 1]) != to.begin() + start[k + 1]) return false;
  }
  for (std::uint32_t k = 0; k < nv; ++k)
    for (std::uint32_t e = start[k]; e < start[k + 1]; ++e) {
      const std::uint32_t b = to[e];
      if (!std::binary_search(to.begin() + start[b], to.begin() + start[b + 1], k)) return false;
    }
  // Per component (indexed by its root): six times the enclosed volume (tetrahedra from the
  // component's first vertex, so that a mesh far from its origin loses no digits), its extent and
  // its triangle count.
  struct Component {
    Eigen::Vector3d origin, lo, hi;
    double volume = 0.0;
    long triangles = 0;
  };
  std::vector<Component> components(nv);
  for (std::size_t t = 0; t < weld.size(); t += 3) {
    const std::uint32_t a = weld[t], b = weld[t + 1], c = weld[t + 2];
    if (a == b || b == c || c == a) continue;
    const Eigen::Vector3d A = p(a), B = p(b), C = p(c);
    Component& k = components[root(a)];
    if (k.triangles == 0) k.origin = A, k.lo = k.hi = A;
    k.volume += (A - k.origin).dot((B - k.origin).cross(C - k.origin));
    k.lo = k.lo.cwiseMin(A.cwiseMin(B).cwiseMin(C)), k.hi = k.hi.cwiseMax(A.cwiseMax(B).cwiseMax(C));
    ++k.triangles;
  }
  // Positive, and not a flat shell (both sides of a sheet pair up too): above the rounding of the
  // sum, whose terms are products of three coordinates of the component's size.
  for (const Component& k : components) {
    if (k.triangles == 0) continue;
    const double size = (k.hi - k.lo).norm();
    if (!(k.volume > 1e-12 * size * size * size * double(k.triangles))) return false;
  }
  return true;
}

MeshData load_mesh_file(const std::string& path_in) {
  const std::string path = normalized(path_in);
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw RenderError("mesh file '" + path + "' does not exist");

  Assimp::Importer importer;
  importer.SetPropertyFloat(AI_CONFIG_PP_GSN_MAX_SMOOTHING_ANGLE, 60.0f);
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
  // The node tree's transforms are applied below, not by aiProcess_PreTransformVertices: in assimp
  // 5.2.4 that step crashes (segmentation fault, abort) on real files, e.g. four of Debian's
  // assimp-testmodels (RAW/WithColor.raw, RAW/WithTexture.raw, OpenGEX/camera.ogex,
  // OpenGEX/collada.ogex), which every other step here reads. Nor aiProcess_SortByPType: the loop
  // below takes the triangles of every mesh and leaves points and lines, and without
  // PreTransformVertices that step rejects a file holding an empty mesh ("Mesh with invalid
  // primitive type": STL/triangle_with_empty_solid.stl).
  unsigned flags = aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_GenSmoothNormals;
  if (lower_extension(path) == ".stl") {
    // STL stores one (often zero or sloppy) normal per facet: drop it and generate smooth ones.
    importer.SetPropertyInteger(AI_CONFIG_PP_RVC_FLAGS, aiComponent_NORMALS);
    flags |= aiProcess_RemoveComponent;
  }
  const aiScene* scene = importer.ReadFile(path, flags);
  if (!scene || !scene->mRootNode || (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE))
    throw RenderError("cannot load mesh '" + path + "': " + importer.GetErrorString());

  MeshData mesh;
  mesh.path = path;
  // Every mesh as often as nodes place it, in the file's frame: points by the nodes' accumulated
  // transform, normals by its inverse transpose, and the winding reversed where the transform
  // mirrors (so that an outward-wound solid stays outward). The tree walked with a stack: a file's
  // nesting depth does not reach the call stack.
  std::vector<std::pair<const aiNode*, aiMatrix4x4>> todo{{scene->mRootNode, scene->mRootNode->mTransformation}};
  while (!todo.empty()) {
    const auto [node, X] = todo.back();
    todo.pop_back();
    for (unsigned c = 0; c < node->mNumChildren; ++c)
      if (node->mChildren[c]) todo.emplace_back(node->mChildren[c], X * node->mChildren[c]->mTransformation);
    aiMatrix3x3 N(X);
    const bool mirrored = N.Determinant() < 0;
    N.Inverse().Transpose();
    for (unsigned i = 0; i < node->mNumMeshes; ++i) {
      if (node->mMeshes[i] >= scene->mNumMeshes) throw RenderError("cannot load mesh '" + path + "': a node names a mesh it does not have");
      const aiMesh* am = scene->mMeshes[node->mMeshes[i]];
      if (!(am->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;  // points and lines
      const auto base = static_cast<std::uint32_t>(mesh.vertex_count());
      for (unsigned v = 0; v < am->mNumVertices; ++v) {
        const aiVector3D p = X * am->mVertices[v];
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
          throw RenderError("cannot load mesh '" + path + "': vertex " + std::to_string(v) + " of mesh " +
                            std::to_string(node->mMeshes[i]) + " is not finite");
        aiVector3D n = am->mNormals ? N * am->mNormals[v] : aiVector3D(0, 0, 0);
        if (n.SquareLength() > 0) n.Normalize();  // a scaling transform changes their length
        mesh.vertices.insert(mesh.vertices.end(), {p.x, p.y, p.z, n.x, n.y, n.z});
      }
      for (unsigned f = 0; f < am->mNumFaces; ++f) {
        const aiFace& face = am->mFaces[f];
        if (face.mNumIndices != 3) continue;
        for (int k = 0; k < 3; ++k)
          if (face.mIndices[k] >= am->mNumVertices)
            throw RenderError("cannot load mesh '" + path + "': a face names vertex " + std::to_string(face.mIndices[k]) +
                              " of " + std::to_string(am->mNumVertices));
        mesh.indices.insert(mesh.indices.end(), {base + face.mIndices[0], base + face.mIndices[mirrored ? 2 : 1],
                                                 base + face.mIndices[mirrored ? 1 : 2]});
      }
    }
  }
  if (mesh.indices.empty()) throw RenderError("mesh '" + path + "' has no triangles");

  // Degenerate or missing normals: the normal of a triangle using the vertex.
  for (std::size_t t = 0; t < mesh.indices.size(); t += 3) {
    float* v[3];
    for (int k = 0; k < 3; ++k) v[k] = &mesh.vertices[6 * mesh.indices[t + k]];
    const Eigen::Map<const Eigen::Vector3f> a(v[0]), b(v[1]), c(v[2]);
    Eigen::Vector3f fn = (b - a).cross(c - a);
    if (fn.squaredNorm() == 0.0f) continue;
    fn.normalize();
    for (int k = 0; k < 3; ++k) {
      Eigen::Map<Eigen::Vector3f> n(v[k] + 3);
      if (!(n.squaredNorm() > 1e-12f) || !n.allFinite()) n = fn;
    }
  }
  mesh.min = Vec3::Constant(INFINITY);
  mesh.max = Vec3::Constant(-INFINITY);
  for (std::size_t i = 0; i < mesh.vertices.size(); i += 6) {
    const Vec3 p(mesh.vertices[i], mesh.vertices[i + 1], mesh.vertices[i + 2]);
    mesh.min = mesh.min.cwiseMin(p);
    mesh.max = mesh.max.cwiseMax(p);
  }
  mesh.closed = closed_outward(mesh.vertices, mesh.indices);
  return mesh;
}

MeshLevels mesh_levels(const std::vector<float>& v, const std::vector<std::uint32_t>& idx_in, bool simplify) {
  MeshLevels c;
  const std::size_t nv = v.size() / 6;
  std::vector<std::uint32_t>& idx = c.indices;
  idx.resize(idx_in.size());
  if (!idx.empty()) meshopt_optimizeVertexCache(idx.data(), idx_in.data(), idx_in.size(), nv);
  c.full_count = static_cast<std::uint32_t>(idx.size());
  if (simplify && idx.size() >= 3 * 256) {
    const double scale = meshopt_simplifyScale(v.data(), nv, 6 * sizeof(float));
    std::vector<std::uint32_t> from(idx), lod(idx.size());
    double bound = 0.0;
    std::size_t target = idx.size() / 8 / 3 * 3;
    float limit = 5e-3f;  // the first level keeps the mesh within 0.5 % of its extent; after it the
                          // triangle count decides (the error is measured and carried in the bound)
    while (from.size() >= 3 * 256) {
      float error = 0.0f;
      lod.resize(meshopt_simplify(lod.data(), from.data(), from.size(), v.data(), nv, 6 * sizeof(float), target, limit, 0,
                                  &error));
      if (lod.empty() || 2 * lod.size() > from.size()) break;
      meshopt_optimizeVertexCache(lod.data(), lod.data(), lod.size(), nv);
      bound += double(error) * scale;
      c.levels.push_back({static_cast<std::uint32_t>(idx.size()), static_cast<std::uint32_t>(lod.size()), bound});
      idx.insert(idx.end(), lod.begin(), lod.end());
      from.assign(lod.begin(), lod.end());
      target = from.size() / 4 / 3 * 3;
      limit = 1.0f;
    }
  }
  return c;
}

std::shared_ptr<const MeshData> MeshCache::get(const std::string& path) {
  const std::string key = normalized(path);
  std::lock_guard<std::mutex> lock(mutex_);
  if (const auto it = meshes_.find(key); it != meshes_.end()) return it->second;
  ++loads_;
  MeshData data = load_mesh_file(key);
  data.drawn = mesh_levels(data.vertices, data.indices, true);  // once per file, for every renderer
  auto mesh = std::make_shared<const MeshData>(std::move(data));
  meshes_.emplace(key, mesh);
  return mesh;
}

int MeshCache::load_count() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return loads_;
}

std::size_t MeshCache::size() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return meshes_.size();
}

void MeshCache::clear() {
  std::lock_guard<std::mutex> lock(mutex_);
  meshes_.clear();
}

MeshCache& MeshCache::shared() {
  static MeshCache cache;
  return cache;
}

}  // namespace loopsim::render
