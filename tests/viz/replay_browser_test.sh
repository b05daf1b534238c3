#!/usr/bin/env bash
# The replay page in a real headless browser (Debian's chromium): `fleetrhc simulate` writes
# DIR/replay.html; loaded without network, it draws (a non-blank canvas), has a toggle per
# vehicle, moving the slider changes the picture, and the numbers it shows are summary.json's.
# Touches only its temporary directory.
set -euo pipefail
cli=${1:?usage: replay_browser_test.sh FLEETRHC SOURCE}
source=${2:?}
browser=$(command -v chromium || command -v chromium-browser || true)
if [ -z "$browser" ]; then
  echo "chromium not found (scripts/install-deps.sh installs it)" >&2
  exit 77
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$cli" simulate "$source/examples/paper_join.yaml" --animation none --snapshots 0 --quiet \
  --out "$tmp/run" > /dev/null
test -s "$tmp/run/replay.html"
# Self-contained: nothing fetched from anywhere.
if grep -Eq '(src|href)="(https?:)?//' "$tmp/run/replay.html"; then
  echo "replay.html refers to the network" >&2
  exit 1
fi
HOME="$tmp" "$browser" --headless --no-sandbox --disable-gpu --no-first-run \
  --user-data-dir="$tmp/profile" --virtual-time-budget=3000 --dump-dom \
  "file://$tmp/run/replay.html" > "$tmp/dom.html" 2> "$tmp/browser.log"
python3 - "$tmp/dom.html" "$tmp/run/summary.json" <<'PY'
import html, json, re, sys
dom = open(sys.argv[1], encoding="utf-8").read()
summary = json.load(open(sys.argv[2], encoding="utf-8"))
body = re.search(r"<body([^>]*)>", dom).group(1)
attrs = dict(re.findall(r'data-([a-z-]+)="([^"]*)"', body))
assert attrs.get("ready") == "1", f"the script did not finish: {attrs}"
assert int(attrs["inked-pixels"]) > 2000, f"a blank canvas: {attrs}"
assert attrs["slider-moves"] == "true", "moving the slider left the picture as it was"
assert int(attrs["vehicles"]) == 4, f"expected a toggle per vehicle: {attrs}"
shown = {k: html.unescape(v) for k, v in re.findall(r'<td id="n_([a-z_]+)">([^<]*)</td>', dom)}
for key in ("scenario", "steps", "min_separation", "violations", "fallbacks", "solver_failures",
            "rho_min", "r"):
    want = summary[key]
    got = shown[key]
    if isinstance(want, (int, float)) and not isinstance(want, bool):
        assert float(got) == float(want), f"{key}: page {got} != summary.json {want}"
    else:
        assert got == str(want), f"{key}: page {got!r} != summary.json {want!r}"
print(f"replay.html: {attrs['inked-pixels']} inked pixels, {attrs['vehicles']} vehicles, "
      f"numbers = summary.json")
PY
