#!/usr/bin/env bash
# cmake --install into a temporary prefix, then from outside the tree: an outside CMake project
# with find_package(loopsim), the same program through pkg-config, `loopsim check` from the
# prefix's bin, and `import loopsim` from the prefix's Python folder.
# Usage: test_install.sh BUILD_DIR SOURCE_DIR [PYTHON_DIR_UNDER_PREFIX]
set -euo pipefail
build=$1 src=$2 pydir=${3:-}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cmake --install "$build" --prefix "$tmp/prefix" >/dev/null
scene="$src/models/examples/pendulum.yaml"

# find_package(loopsim) from an outside project
cmake -S "$src/tests/install/project" -B "$tmp/outside" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$tmp/prefix" >/dev/null
cmake --build "$tmp/outside" >/dev/null
out=$("$tmp/outside/pendulum_steps" "$scene" pivot)
echo "find_package: $out"
grep -q "ok at t = 4 s" <<<"$out"

# pkg-config: the same source, one compiler line
export PKG_CONFIG_PATH="$tmp/prefix/lib/pkgconfig"
g++ -O1 "$src/tests/install/project/main.cpp" -o "$tmp/pc_steps" $(pkg-config --cflags --libs loopsim)
out2=$("$tmp/pc_steps" "$scene" pivot)
echo "pkg-config:   $out2"
[[ "$out" == "$out2" ]]

# the CLI from the prefix
"$tmp/prefix/bin/loopsim" check "$src/models/examples/four_bar.urdf" | grep -q "four_bar"

# the Python package from the prefix
if [[ -n "$pydir" ]]; then
  PYTHONPATH="$tmp/prefix/$pydir" PYTHONDONTWRITEBYTECODE=1 /usr/bin/env python3 -c "
import loopsim, sys
assert loopsim.__file__.startswith('$tmp/prefix'), loopsim.__file__
print('python:', loopsim.__version__, loopsim.check('$src/models/examples/four_bar.urdf')['dof_rank'])"
fi
