#!/usr/bin/env bash
# The pre-registered Table 9 family study and its counterfactuals (docs/reproduction.md,
# "Pre-registration: Table 9 over a family of layouts"). Every command resumes: run this
# script again, in this session or a later one, and it skips the finished units.
#
#   bash studies/table9_family.sh [OUT] [JOBS]   (default OUT=studies/table9_family, JOBS=2)
#   python studies/summarize_family.py [OUT]     (the tables of docs/reproduction.md)
#
# One run folder per (reading, layout), so that the study can stop anywhere and the
# order can put the informative runs first; the order is not part of the design (no
# result depends on it). The literal reading, where nothing converges and every unit
# costs the full 80,000 actions, runs last.
#
# Steps 2 and 4 run JOBS folders at a time, each with --jobs 1 (a unit's result does not
# depend on --jobs), so that no core waits while the last unit of a folder runs alone.
# Stop the study with SIGTERM to its process group: finished units stay.
#
# A resume under a different commit needs --allow-code-change: pass it (ALLOW=1) only
# when `git diff OLD NEW -- src/sgeval/predictors src/sgeval/evaluators src/sgeval/formulas
# src/sgeval/envs src/sgeval/agents src/sgeval/experiments/units.py` shows no change of
# arithmetic, which the pre-registration requires.
set -euo pipefail
OUT=${1:-studies/table9_family}
JOBS=${2:-2}
SGEVAL=${SGEVAL:-sgeval}
EXTRA=()
if [[ "${ALLOW:-0}" == 1 ]]; then EXTRA+=(--allow-code-change); fi
COMMON=(--experiment table9 --seeds 3 --trials 800 --switch-after 400 --no-progress "${EXTRA[@]}")
OTHERS=(variant-corridor-start seed-0 seed-1 seed-2 seed-3 seed-4 seed-5 seed-6 seed-7)

family() {  # family READING LAYOUT [JOBS]   (READING: literal, or ID=reading)
  local reading=$1 layout=$2 jobs=${3:-$JOBS} grid=()
  [[ "$reading" != literal ]] && grid=(--grid "$reading")
  "$SGEVAL" sweep "${COMMON[@]}" --jobs "$jobs" --engine fast --grid "layout=$layout" \
    "${grid[@]}" --out "$OUT/family/${reading/=/-}/$layout"
}

families() {  # families "READING LAYOUT"...: JOBS folders at a time, one core each
  local spec running=0 failed=0
  for spec in "$@"; do
    # shellcheck disable=SC2086  # READING LAYOUT: two words
    family $spec 1 &
    running=$((running + 1))
    if ((running >= JOBS)); then
      wait -n || failed=1
      running=$((running - 1))
    fi
  done
  while ((running > 0)); do
    wait -n || failed=1
    running=$((running - 1))
  done
  return "$failed"
}

counterfactual() {  # counterfactual READING ARM FLAG...
  local reading=$1 arm=$2
  shift 2
  "$SGEVAL" sweep "${COMMON[@]}" --jobs "$JOBS" --engine fast --grid layout=default \
    --grid "$reading" --methods prototype proposed "$@" \
    --out "$OUT/counterfactual/${reading/=/-}/$arm"
}

# 1. The counterfactuals' baselines and arms (layout default; never-wall is an arm too).
for reading in A14=per-action A12=weight-0.5; do
  family "$reading" default
done
for reading in A14=per-action A12=weight-0.5; do
  counterfactual "$reading" eps-0.1 --epsilon-after-switch 0.1
  counterfactual "$reading" reset-q --reset-changed-q
  family "$reading" variant-never-wall
done

# 2. The rest of the family under the two readings that converge on layout a.
SPECS=()
for layout in "${OTHERS[@]}"; do
  for reading in A14=per-action A12=weight-0.5; do
    SPECS+=("$reading $layout")
  done
done
families "${SPECS[@]}"

# 3. The exact-engine check: layout default, A14=per-action, the 9 units with --engine exact.
"$SGEVAL" sweep "${COMMON[@]}" --jobs "$JOBS" --engine exact --grid layout=default \
  --grid A14=per-action \
  --out "$OUT/exact-check"

# 4. The literal reading of the family (the most expensive step).
SPECS=()
for layout in default variant-never-wall "${OTHERS[@]}"; do
  SPECS+=("literal $layout")
done
families "${SPECS[@]}"
