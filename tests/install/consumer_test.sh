#!/usr/bin/env bash
# Installs the build tree BUILD into a temporary prefix, builds examples/cpp_consumer against
# it with find_package(fleetrhc), and checks that its phi3 of the paper's zeta is the CLI's
# (same value, status and controls), that pkg-config finds the package, and that asking for a
# component that does not exist fails find_package. Touches only its temporary directory.
set -euo pipefail
build=${1:?usage: consumer_test.sh BUILD SOURCE CMAKE}
source=${2:?}
cmake=${3:-cmake}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
prefix="$tmp/prefix"

"$cmake" --install "$build" --prefix "$prefix" > "$tmp/install.log"
test -f "$prefix/lib/cmake/fleetrhc/fleetrhcConfig.cmake"
test -f "$prefix/lib/cmake/fleetrhc/fleetrhcConfigVersion.cmake"
test -x "$prefix/bin/fleetrhc"
test -f "$prefix/include/fleetrhc/safety/phi3.h"

"$cmake" -S "$source/examples/cpp_consumer" -B "$tmp/consumer" -DCMAKE_PREFIX_PATH="$prefix" \
  -DCMAKE_BUILD_TYPE=Release > "$tmp/configure.log"
"$cmake" --build "$tmp/consumer" -j 2 > "$tmp/build.log"

config="$source/examples/paper_drones.yaml"
zeta="$source/examples/paper_zeta.json"
"$tmp/consumer/phi3_of" "$config" "$zeta" > "$tmp/consumer.json"
"$prefix/bin/fleetrhc" phi3 "$config" --zeta "$zeta" --json "$tmp/cli.json" > /dev/null
python3 - "$tmp/consumer.json" "$tmp/cli.json" <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
for key in ("phi3", "min_distance", "status", "controls", "upper_bound"):
    assert a.get(key) == b.get(key), f"{key}: consumer {a.get(key)!r} != cli {b.get(key)!r}"
assert a["status"] in ("optimal", "local"), a["status"]
print(f"consumer phi3 = {a['phi3']:.6f} m^2 ({a['status']}) = the CLI's")
PY

# pkg-config: the flags resolve inside the moved prefix.
PKG_CONFIG_PATH="$prefix/lib/pkgconfig" pkg-config --cflags fleetrhc | grep -q -- "-I$prefix/lib/pkgconfig/../../include"
PKG_CONFIG_PATH="$prefix/lib/pkgconfig" pkg-config --modversion fleetrhc | grep -qx "$(sed -n 's/^project(fleetrhc VERSION \([0-9.]*\).*/\1/p' "$source/CMakeLists.txt")"

# An unknown component is reported, not silently ignored.
mkdir -p "$tmp/unknown"
cat > "$tmp/unknown/CMakeLists.txt" <<'CM'
cmake_minimum_required(VERSION 3.22)
project(unknown LANGUAGES CXX)
find_package(fleetrhc REQUIRED COMPONENTS no_such_component)
CM
if "$cmake" -S "$tmp/unknown" -B "$tmp/unknown/build" -DCMAKE_PREFIX_PATH="$prefix" > "$tmp/unknown.log" 2>&1; then
  echo "find_package(fleetrhc COMPONENTS no_such_component) succeeded" >&2
  exit 1
fi
grep -q "no_such_component" "$tmp/unknown.log"
echo "install, consumer, pkg-config and components: ok"
