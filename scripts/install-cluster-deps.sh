#!/usr/bin/env bash
# Installs what `make cluster-test` and docs/cluster.md need beyond scripts/install-deps.sh: Slurm
# (Debian's slurm-wlm: slurmctld, slurmd and the client commands), MUNGE (Slurm's authentication)
# and GNU parallel, only those that are missing. `make test` does not need them.
set -euo pipefail
exec bash "$(dirname "$0")/install-deps.sh" slurm-wlm munge parallel
