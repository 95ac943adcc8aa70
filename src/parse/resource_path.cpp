#include "parse/resource_path.hpp"

#include <cstdlib>
#include <filesystem>
#include <sstream>

namespace fs = std::filesystem;

namespace loopsim {

namespace {
void split_into(const char* list, std::vector<std::string>& out) {
  if (!list) return;
  std::stringstream s(list);
  std::string item;
  while (std::getline(s, item, ':'))
    if (!item.empty()) out.push_back(item);
}

bool is_file(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}
}  // namespace

std::vector<std::string> default_package_path() {
  std::vector<std::string> out;
  split_into(std::getenv("LOOPSIM_PACKAGE_PATH"), out);
  split_into(std::getenv("ROS_PACKAGE_PATH"), out);
  return out;
}

std::optional<std::string> resolve_resource(const std::string& uri, const std::string& model_dir,
                                            const std::vector<std::string>& package_path,
                                            std::vector<std::string>* searched) {
  std::vector<fs::path> candidates;
  const std::string pkg_prefix = "package://", file_prefix = "file://";
  if (uri.rfind(pkg_prefix, 0) == 0) {
    const std::string rest = uri.substr(pkg_prefix.size());
    const auto slash = rest.find('/');
    const std::string name = rest.substr(0, slash);
    const std::string inside = slash == std::string::npos ? "" : rest.substr(slash + 1);
    // The path stays inside the package: `..` that climbs out of it (or an absolute rest) would
    // let a model name any file on the machine.
    if (name.empty() || name == "." || name == "..")
      throw std::invalid_argument("'" + uri + "' names no package");
    const fs::path normal = fs::path(inside).lexically_normal();
    if (fs::path(inside).is_absolute() || (!normal.empty() && *normal.begin() == ".."))
      throw std::invalid_argument("'" + uri + "' leaves its package (a '..' above the package root)");
    for (const auto& dir : package_path) {
      candidates.push_back(fs::path(dir) / name / inside);
      if (fs::path(dir).filename() == name) candidates.push_back(fs::path(dir) / inside);
    }
    std::error_code ec;
    for (fs::path a = fs::absolute(model_dir, ec); !a.empty(); a = a.parent_path()) {
      if (a.filename() == name) candidates.push_back(a / inside);
      candidates.push_back(a / name / inside);
      if (a == a.parent_path()) break;
    }
  } else if (uri.rfind(file_prefix, 0) == 0) {
    candidates.push_back(fs::path(uri.substr(file_prefix.size())));
  } else if (fs::path(uri).is_absolute()) {
    candidates.push_back(fs::path(uri));
  } else {
    candidates.push_back(fs::path(model_dir) / uri);
  }
  for (const auto& c : candidates) {
    if (searched) searched->push_back(c.lexically_normal().string());
    if (is_file(c)) {
      std::error_code ec;
      const fs::path abs = fs::weakly_canonical(c, ec);
      return (ec ? c : abs).string();
    }
  }
  return std::nullopt;
}

}  // namespace loopsim
