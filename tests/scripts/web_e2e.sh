#!/usr/bin/env bash
# End-to-end browser test of the web app: starts `stmc serve` on a free loopback port, then
# tests/scripts/web_e2e.mjs drives Debian's chromium headless with playwright-core: builds a
# 3-prompt timeline through the UI, checks the server's validation message on a strip and a
# body-part conflict flag, generates (DDIM, few steps), checks the viewer canvas draws the
# skeleton, that the playhead moves during playback, scrubbing, the BVH and timeline-text
# downloads, and importing the text back; then the user test's defects (issue 24: layout,
# messages, stale results, focus, cues, keyboard and ARIA, unknown words, import errors), the
# editing tools, editing a result, takes and projects, a saved take's downloads from a second
# (restarted) server it starts itself (hence --stmc, --model, --web), mute / solo (saved too),
# the blend in the inspector, the mouse flow and the keyboard-only flow each at 800x600,
# 1280x800 and 1920x1080 (every control they use in the window or scrollable to; the rest
# runs at 1400x860), and axe-core audits of the page (no serious or critical violation) in 8
# states.
# STMC_E2E_KEEP_GOING=1 reports every failed check instead of stopping at the first.
# Args: path to the stmc binary, a scratch folder. Exit 77 (skip) without node, chromium, the
# npm packages (npm ci --prefix web, done by scripts/setup.sh) or a model.
# Model: $STMC_MODEL, else the shipped models/stmc-small.safetensors.
# STMC_WEB_SCREENSHOTS=DIR also writes the docs' screenshots (docs/images) there.
set -euo pipefail
stmc=$1
dir=$2
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
chromium=${STMC_CHROMIUM:-/usr/bin/chromium}

skip() { echo "SKIP: $*"; exit 77; }
command -v node > /dev/null 2>&1 || skip "node is not installed (Debian: apt-get install nodejs npm)"
[ -x "$chromium" ] || skip "no chromium at $chromium (Debian: apt-get install chromium)"
[ -f "$root/web/node_modules/playwright-core/package.json" ] &&
  [ -f "$root/web/node_modules/three/build/three.module.js" ] &&
  [ -f "$root/web/node_modules/axe-core/axe.min.js" ] ||
  skip "the web app's npm packages are missing (run: npm ci --prefix web)"
model=${STMC_MODEL:-$root/models/stmc-small.safetensors}
[ -f "$model" ] || skip "no model: set STMC_MODEL or add models/stmc-small.safetensors"

rm -rf "$dir" && mkdir -p "$dir"
# --port 0: the server picks a free port and prints its URL.
"$stmc" serve --host 127.0.0.1 --port 0 --model "$model" --web "$root/web" \
  > "$dir/server.log" 2>&1 &
server=$!
cleanup() { kill "$server" 2> /dev/null || true; wait "$server" 2> /dev/null || true; }
trap cleanup EXIT
url=
for _ in $(seq 1 600); do
  url=$(grep -o 'http://127\.0\.0\.1:[0-9]*' "$dir/server.log" | head -n 1 || true)
  [ -n "$url" ] && break
  kill -0 "$server" 2> /dev/null || { echo "FAIL: stmc serve exited:"; cat "$dir/server.log"; exit 1; }
  sleep 0.1
done
[ -n "$url" ] || { echo "FAIL: stmc serve printed no URL in 60 s:"; cat "$dir/server.log"; exit 1; }

shots=()
[ -n "${STMC_WEB_SCREENSHOTS:-}" ] && shots=(--shots "$STMC_WEB_SCREENSHOTS")
# --stmc, --model, --web: the test starts a second server (a restarted one) itself.
if ! node "$here/web_e2e.mjs" --url "$url" --out "$dir" \
     --chromium "$chromium" --stmc "$stmc" --model "$model" --web "$root/web" "${shots[@]}"; then
  echo "--- server log ($dir/server.log) ---"
  tail -n 40 "$dir/server.log"
  echo "screenshot of the failure: $dir/failure.png"
  exit 1
fi
