#!/usr/bin/env bash
# Unit tests of the web editor's timeline model (web/js/timeline_model.js) under node's test
# runner: editing rules, snapping, conflicts, timeline JSON. Needs node only (no npm packages).
# Args: path to the stmc binary (unused), a scratch folder (unused). Exit 77 (skip) without node.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
command -v node > /dev/null 2>&1 || { echo "SKIP: node is not installed (Debian: apt-get install nodejs)"; exit 77; }
node --test "$here/web_model_test.mjs"
