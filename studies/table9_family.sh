#!/usr/bin/env bash
# The pre-registered Table 9 family study and its counterfactuals (docs/reproduction.md,
# "Pre-registration: Table 9 over a family of layouts"). Every command resumes: run this
# script again, in this session or a later one, and it skips the finished units.
#
#   bash studies/table9_family.sh [OUT] [JOBS]   (default OUT=studies/table9_family, JOBS=2)
#
# The order below is not part of the design (results do not depend on it): the
# informative readings run first, the literal one, where nothing converges and every unit
# costs the full 80,000 actions, runs last.
#
# Each step's folder gets report.md with the claim tests per layout. A resume under a
# different commit needs --allow-code-change: pass it (ALLOW=1) only when
# `git diff OLD NEW -- src/sgeval/predictors src/sgeval/experiments/units.py
# src/sgeval/evaluators src/sgeval/formulas src/sgeval/envs src/sgeval/agents` is empty,
# which the pre-registration requires.
set -euo pipefail
OUT=${1:-studies/table9_family}
JOBS=${2:-2}
SGEVAL=${SGEVAL:-sgeval}
EXTRA=()
if [[ "${ALLOW:-0}" == 1 ]]; then EXTRA+=(--allow-code-change); fi
LAYOUTS=default,variant-never-wall,variant-corridor-start,seed-0,seed-1,seed-2,seed-3,seed-4,seed-5,seed-6,seed-7
COMMON=(--experiment table9 --engine fast --seeds 3 --trials 800 --switch-after 400 --jobs "$JOBS" --no-progress "${EXTRA[@]}")

# 1. The family: 11 layouts x 3 readings x 3 methods x 3 seeds = 297 units.
"$SGEVAL" sweep "${COMMON[@]}" --grid layout=$LAYOUTS --grid A14=per-action --out "$OUT/A14-per-action"
"$SGEVAL" sweep "${COMMON[@]}" --grid layout=$LAYOUTS --grid A12=weight-0.5 --out "$OUT/A12-weight-0.5"

# 2. Counterfactuals on layout default, prototype and proposed (2 arms x 2 readings x 6 runs).
CF=(--grid layout=default --methods prototype proposed)
for reading in A14=per-action A12=weight-0.5; do
  tag=${reading/=/-}
  "$SGEVAL" sweep "${COMMON[@]}" "${CF[@]}" --grid "$reading" --epsilon-after-switch 0.1 --out "$OUT/cf-eps-0.1-$tag"
  "$SGEVAL" sweep "${COMMON[@]}" "${CF[@]}" --grid "$reading" --reset-changed-q --out "$OUT/cf-reset-q-$tag"
done

# 3. Exact-engine check: layout default, A14=per-action, the 9 units again with --engine exact.
"$SGEVAL" sweep "${COMMON[@]/fast/exact}" --grid layout=default --grid A14=per-action --out "$OUT/exact-check"

# 4. The literal reading of the family (the most expensive step).
"$SGEVAL" sweep "${COMMON[@]}" --grid layout=$LAYOUTS --out "$OUT/literal"
