#!/usr/bin/env bash
# Builds the Debian package of the build tree BUILD with CPack into a temporary directory and
# checks it without installing it: its control fields, that its files sit under /usr, and that
# examples/cpp_consumer builds against the unpacked tree and gives the CLI's phi3. Touches
# only its temporary directory.
set -euo pipefail
build=${1:?usage: deb_test.sh BUILD SOURCE CMAKE CPACK}
source=${2:?}
cmake=${3:-cmake}
cpack=${4:-cpack}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

"$cpack" -G DEB --config "$build/CPackConfig.cmake" -B "$tmp/out" > "$tmp/cpack.log" 2>&1 ||
  { cat "$tmp/cpack.log" >&2; exit 1; }
deb=$(ls "$tmp"/out/fleetrhc_*.deb)
version=$(sed -n 's/^project(fleetrhc VERSION \([0-9.]*\).*/\1/p' "$source/CMakeLists.txt")
test "$(dpkg-deb -f "$deb" Package)" = fleetrhc
test "$(dpkg-deb -f "$deb" Version)" = "$version"
maintainer=$(dpkg-deb -f "$deb" Maintainer)
[[ $maintainer =~ ^[^\<]+\ \<[^@\ ]+@[^\>\ ]+\>$ ]] || { echo "Maintainer: '$maintainer'" >&2; exit 1; }
depends=$(dpkg-deb -f "$deb" Depends)
deps="libeigen3-dev nlohmann-json3-dev libyaml-cpp-dev libsqlite3-dev coinor-libipopt-dev libcairo2-dev"
python_module=${FLEETRHC_TEST_PYTHON_MODULE:-1}  # 0 when the build has no Python module
[[ $python_module == 1 ]] && deps="$deps python3-numpy"
for dep in $deps; do
  [[ $depends == *"$dep"* ]] || { echo "Depends lacks $dep: $depends" >&2; exit 1; }
done
# A description of more than its one-line summary.
test "$(dpkg-deb -f "$deb" Description | wc -l)" -gt 2

dpkg-deb -c "$deb" | awk '{print $6}' > "$tmp/files"
for f in ./usr/bin/fleetrhc ./usr/include/fleetrhc/safety/phi3.h \
         ./usr/lib/cmake/fleetrhc/fleetrhcConfig.cmake ./usr/lib/pkgconfig/fleetrhc.pc \
         ./usr/share/doc/fleetrhc/copyright ./usr/share/doc/fleetrhc/CHANGELOG.md \
         ./usr/share/fleetrhc/examples/paper_drones.yaml; do
  grep -qx "$f" "$tmp/files" || { echo "the package lacks $f" >&2; exit 1; }
done
if [[ $python_module == 1 ]] && ! grep -q '^./usr/lib/python3/dist-packages/fleetrhc/_fleetrhc' "$tmp/files"; then
  echo "the package lacks the Python module" >&2; exit 1
fi
outside=$(awk '!/^\.\/usr/ && $0 != "./"' "$tmp/files")
[[ -z $outside ]] || { echo "files outside /usr: $outside" >&2; exit 1; }

# The unpacked tree is a working installation (the package is relocatable).
dpkg-deb -x "$deb" "$tmp/root"
"$cmake" -S "$source/examples/cpp_consumer" -B "$tmp/consumer" \
  -DCMAKE_PREFIX_PATH="$tmp/root/usr" -DCMAKE_BUILD_TYPE=Release > "$tmp/configure.log" 2>&1 ||
  { cat "$tmp/configure.log" >&2; exit 1; }
"$cmake" --build "$tmp/consumer" -j 2 > "$tmp/build.log" 2>&1 || { cat "$tmp/build.log" >&2; exit 1; }
"$tmp/consumer/phi3_of" "$source/examples/paper_drones.yaml" "$source/examples/paper_zeta.json" \
  > "$tmp/consumer.json"
"$tmp/root/usr/bin/fleetrhc" phi3 "$source/examples/paper_drones.yaml" \
  --zeta "$source/examples/paper_zeta.json" --json "$tmp/cli.json" > /dev/null
python3 - "$tmp/consumer.json" "$tmp/cli.json" <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
assert (a["phi3"], a["status"]) == (b["phi3"], b["status"]), (a["phi3"], b["phi3"])
PY
echo "deb: $(basename "$deb"): fields, files and the unpacked consumer ok"
