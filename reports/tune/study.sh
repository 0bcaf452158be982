#!/usr/bin/env bash
# The committed tune study (issue 13): kernels x N x Re at alpha = 0.1, k = 1, tolerances
# 0.5 %, 1 %, 2 % (one scan serves all three), plus alpha = 0.02, a jittered start, the
# lattice mass and PySPH's WCSPHScheme for one scene each. The plan is c0tool.study.speed.study_plan
# (the report lists it with what is done); cases run in the plan's order (N = 16 first, then
# N = 10 and the variants; not by cost), each with --find smallest --criteria all. Every
# case resumes: rerun this script and every run in reports/tune/<case>.json is used again.
# Usage: reports/tune/study.sh [JOBS]   (from anywhere; c0tool[verify] installed)
set -euo pipefail
cd "$(dirname "$0")/../.."
JOBS=${1:-2}
PYTHON=${PYTHON:-python3}
"$PYTHON" -m c0tool.study.speed | while read -r args; do
  # shellcheck disable=SC2086  # the plan's arguments are words without spaces
  # exit 2 is a refusal before any run (a scene whose tolerances the lattice alone decides,
  # e.g. wendland-c2 with mass rho0): say so, keep its committed file, go on
  "$PYTHON" -m c0tool -q tune $args --jobs "$JOBS" --out reports/tune < /dev/null || {
    rc=$?; [ "$rc" -eq 2 ] || exit "$rc"; }
done
