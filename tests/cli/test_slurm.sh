#!/usr/bin/env bash
# The sweep plan on a real Slurm: a single-node Slurm started here (tools/slurm-local), a tiny
# J-turn study's --plan-only array submitted with sbatch and waited for, --collect'ed, and the table
# compared with the same study run locally: identical but for the timings. Exits 77 (ctest: skipped)
# with Slurm's own reason where it cannot start.
# Usage: test_slurm.sh LOOPSIM MODELS_DIR TOOLS_DIR
set -euo pipefail
exe=$1 models=$2 tools=$3
work=$(mktemp -d /tmp/loopsim_slurm.XXXXXX)
# The test's own status is kept: cleaning up after it (a daemon still closing its files) cannot fail it.
trap 'status=$?; "$tools/slurm-local" stop "$work/slurm" >/dev/null 2>&1 || true; rm -rf "$work" 2>/dev/null || { sleep 1; rm -rf "$work"; } || true; exit $status' EXIT
set +e
env_line=$("$tools/slurm-local" start "$work/slurm" 2>"$work/why")
rc=$?
set -e
if [[ $rc -ne 0 ]]; then
  echo "SKIPPED: $(cat "$work/why")"
  exit 77
fi
eval "$env_line"
study=(sweep "$models/scenes/jturn.yaml" --set render.enabled=false --set 'outputs.bodies=[]' --sample 3 --seed 5
       --range model_overrides.antiroll_bar.front_arb.stiffness=60000:110000 --range model_overrides.antiroll_bar.rear_arb.stiffness=40000:80000)
"$exe" "${study[@]}" --plan-only --out "$work/slurm_study" >/dev/null
# Submitted, then polled every 0.2 s until no task is pending or running (sbatch --wait polls every
# 10 s); every task must have COMPLETED (the controller keeps finished jobs' records for MinJobAge).
jid=$(sbatch --parsable "$work/slurm_study/sweep.sbatch")
for _ in $(seq 1500); do [[ -z "$(squeue -h -j "$jid" 2>/dev/null)" ]] && break; sleep 0.2; done
states=$(scontrol show job "$jid" | grep -o 'JobState=[A-Z_]*' | sort | uniq -c | tr '\n' ' ')
if [[ "$states" != *"3 JobState=COMPLETED"* ]]; then
  echo "FAIL: the array's tasks: $states"; cat "$work"/slurm_study/slurm-*.out; exit 1
fi
"$exe" sweep --collect "$work/slurm_study" >/dev/null
"$exe" "${study[@]}" --jobs 2 --out "$work/local_study" >/dev/null 2>&1
# The tables without the two timing columns.
strip() { awk -F, 'NR==1{for(i=1;i<=NF;i++) if($i=="wall_time_s"||$i=="cpu_time_s") drop[i]=1}
                   {s=""; for(i=1;i<=NF;i++) if(!drop[i]) s=s (s==""?"":",") $i; print s}' "$1"; }
strip "$work/slurm_study/sweep.csv" > "$work/a.csv"
strip "$work/local_study/sweep.csv" > "$work/b.csv"
if ! diff "$work/a.csv" "$work/b.csv"; then echo "FAIL: the Slurm table differs from the local one"; exit 1; fi
rows=$(($(wc -l < "$work/a.csv") - 1))
[[ $rows -eq 3 ]] || { echo "FAIL: $rows rows, not 3"; exit 1; }
grep -q ',ok,' "$work/a.csv" || { echo "FAIL: no ok run"; exit 1; }
[[ $(grep -c ',ok,' "$work/a.csv") -eq 3 ]] || { echo "FAIL: not every run ok"; cat "$work/a.csv"; exit 1; }
echo "Slurm and local tables identical ($rows runs, every column but the timings)"
