#!/usr/bin/env bash
# One run on a Slurm allocation: the coordinator and the learner on the first node (with its GPU), one
# actor per remaining task. Scale actors with --ntasks. Submit from the clone after a release build:
#   HOVER_TOKEN=$(openssl rand -hex 16) sbatch --ntasks=9 --gpus=1 deploy/cluster/slurm.sh configs/quickstart.toml
# TLS on every connection: also export HOVER_TLS_CERT and HOVER_TLS_KEY (PEM, a certificate for the
# first node's host name) and HOVER_TLS_CA (the CA that signed it; the certificate itself when
# self-signed). The coordinator and the learner then serve TLS and every address below is https://.
#SBATCH --job-name=hover
#SBATCH --cpus-per-task=8
#SBATCH --output=hover-%j.log
set -euo pipefail
config=${1:?usage: slurm.sh RUN_CONFIG.toml}
bin=${HOVER_BIN:-target/release}
run_dir=${HOVER_RUN_DIR:-runs/slurm-$SLURM_JOB_ID}
: "${HOVER_TOKEN:?set HOVER_TOKEN to the shared secret of the run}"
export HOVER_TOKEN
head=$(scontrol show hostnames "$SLURM_JOB_NODELIST" | head -n 1)
scheme=http
if [[ -n "${HOVER_TLS_CERT:-}" ]]; then
  : "${HOVER_TLS_KEY:?HOVER_TLS_CERT is set: set HOVER_TLS_KEY too}"
  : "${HOVER_TLS_CA:?HOVER_TLS_CERT is set: set HOVER_TLS_CA (the CA clients trust) too}"
  export HOVER_TLS_CERT HOVER_TLS_KEY HOVER_TLS_CA
  scheme=https
fi
export HOVER_COORDINATOR="$scheme://$head:50051"

srun --nodes=1 --ntasks=1 --nodelist="$head" --overlap \
  "$bin/hover" coordinator serve --config "$config" --run-dir "$run_dir" --listen 0.0.0.0:50051 &
srun --nodes=1 --ntasks=1 --nodelist="$head" --overlap --gpus=1 \
  "$bin/hover-learner" --listen 0.0.0.0:50052 --advertise "$scheme://$head:50052" --out "$run_dir/learner" \
  --instance-id learner &
learner=$!
actors=$((SLURM_NTASKS - 1))
if (( actors > 0 )); then
  # --kill-on-bad-exit=0: one actor's crash does not end the job; the others go on.
  # The actors are clients only: without the server's key in their environment.
  srun --ntasks="$actors" --kill-on-bad-exit=0 bash -c \
    'unset HOVER_TLS_CERT HOVER_TLS_KEY; exec "$0/hover-actor" --instance-id "actor-$SLURM_PROCID"' "$bin" &
fi
# The learner exits 0 once the run is complete; then stop the rest.
wait "$learner"
"$bin/hover" status --coordinator "$HOVER_COORDINATOR"
kill $(jobs -p) 2>/dev/null || true
