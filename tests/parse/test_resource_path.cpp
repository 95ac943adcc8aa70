#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "parse/resource_path.hpp"
#include "test_util.hpp"

namespace loopsim {
namespace {

namespace fs = std::filesystem;

bool same(const std::optional<std::string>& a, const std::string& b) { return a && fs::equivalent(*a, b); }

TEST(ResourcePath, RelativeToTheModelFolder) {
  EXPECT_TRUE(same(resolve_resource("meshes/tetra.stl", LOOPSIM_TEST_DATA, {}), test::data("meshes/tetra.stl")));
}

TEST(ResourcePath, AbsoluteAndFileUri) {
  const std::string abs = fs::absolute(test::data("meshes/tetra.stl")).string();
  EXPECT_TRUE(same(resolve_resource(abs, "/", {}), abs));
  EXPECT_TRUE(same(resolve_resource("file://" + abs, "/", {}), abs));
}

TEST(ResourcePath, PackageFromSearchPathOrFromTheModelsAncestors) {
  const std::string want = test::data("packages/testpkg/meshes/tetra.stl");
  EXPECT_TRUE(same(resolve_resource("package://testpkg/meshes/tetra.stl", "/", {test::data("packages")}), want));
  // A folder that is the package itself.
  EXPECT_TRUE(same(resolve_resource("package://testpkg/meshes/tetra.stl", "/", {test::data("packages/testpkg")}), want));
  // A model inside its package finds the package among its ancestors.
  EXPECT_TRUE(same(resolve_resource("package://testpkg/meshes/tetra.stl", test::data("packages/testpkg/urdf"), {}), want));
  std::vector<std::string> searched;
  EXPECT_FALSE(resolve_resource("package://other/meshes/tetra.stl", "/", {test::data("packages")}, &searched));
  EXPECT_FALSE(searched.empty());
}

TEST(ResourcePath, EnvironmentPackagePath) {
  ::setenv("LOOPSIM_PACKAGE_PATH", test::data("packages").c_str(), 1);
  const auto path = default_package_path();
  ::unsetenv("LOOPSIM_PACKAGE_PATH");
  ASSERT_FALSE(path.empty());
  EXPECT_EQ(path.front(), test::data("packages"));
}

}  // namespace
}  // namespace loopsim
