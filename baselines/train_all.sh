#!/usr/bin/env bash
# The trainings behind the README's RL table, as two queues for a 2-core machine.
# Each queue runs `mtg-envs train` job after job (logs in out/train/logs/); a killed
# queue is continued by running this script again with RESUME=1 (runs with a
# checkpoint resume, finished runs are skipped).
#
#   MTG_ENVS_DATA=../shared/data/opensim-gait10dof18musc bash baselines/train_all.sh
set -u
cd "$(dirname "$0")/.."
OUT=${OUT:-out/train}
BIN=${BIN:-.venv/bin/mtg-envs}
mkdir -p "$OUT/logs"

run() {  # run CONFIG SEED: train unless done; resume if a checkpoint exists
  local cfg=$1 seed=$2 dir="$OUT/$1/seed$2"
  if [ -f "$dir/model.zip" ] && grep -q '"status": "done"' "$dir/run.json" 2>/dev/null; then
    return 0
  fi
  local extra=""
  [ -f "$dir/checkpoints/latest.json" ] && extra="--resume"
  "$BIN" train "$cfg" --seeds "$seed" --out "$OUT" $extra >> "$OUT/logs/$cfg-seed$seed.log" 2>&1
}

extend() {  # extend CONFIG SEED STEPS: resume a finished run to a larger budget (a linear
  # learning-rate schedule restarts from the fraction of the new budget left)
  local dir="$OUT/$1/seed$2"
  grep -q "\"total_timesteps\": $3" "$dir/run.json" 2>/dev/null &&
    grep -q '"status": "done"' "$dir/run.json" && return 0
  "$BIN" train "$1" --seeds "$2" --out "$OUT" --resume --timesteps "$3" \
    >> "$OUT/logs/$1-seed$2.log" 2>&1
}

queue_a() {  # the headline pair (warm start from the OCP against scratch), then the rest
  for s in 0 1; do run gait-td-warm-ppo $s; run gait-td-ppo $s; done
  run gait-td-assist-warm-ppo 0
  run gait-mtg-warm-ppo 0
  run gait-mtg-assist-warm-ppo 0
  run gait-mtg-fitted-warm-ppo 0  # needs out/fit_mtg/tables/ (mtg-envs fit-mtg)
  extend gait-mtg-fitted-warm-ppo 0 3000000  # still improving at 1M: on to 3M
  extend gait-mtg-warm-ppo 0 3000000         # Table 3 on the same budget
  extend gait-mtg-assist-warm-ppo 0 3000000
  run gait-td-warm-ppo 2; run gait-td-ppo 2
}

queue_b() {  # one policy per simulation (seeds 0, 1), then the goal-conditioned ones
  for sim in I II III IV; do run pendulum-td-$sim-ppo 0; run pendulum-mtg-$sim-ppo 0; done
  run pendulum-td-I-ppo 1; run pendulum-mtg-I-ppo 1
  run pendulum-td-goal-ppo 0; run pendulum-mtg-goal-ppo 0
  for sim in II III IV; do run pendulum-td-$sim-ppo 1; run pendulum-mtg-$sim-ppo 1; done
  for sim in I II III IV; do run pendulum-td-$sim-ppo 2; run pendulum-mtg-$sim-ppo 2; done
}

queue_a & queue_b & wait
