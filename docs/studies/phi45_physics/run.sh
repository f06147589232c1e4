#!/usr/bin/env bash
# Run one case of the phi = 0.45 physics study at one dt to a given strain, or take
# an existing run further (resumed bit for bit from its checkpoint):
#
#   docs/studies/phi45_physics/run.sh CASE DT STRAIN [RUNS_DIR]
#
# CASE is a scene of this folder (a_bm, b_nf, c_bm_mu1, c_bm_mu05, d_nf_mu1), DT the time step,
# STRAIN the total strain of the run (from the developed start state). The run goes
# to RUNS_DIR/CASE_dtDT (default RUNS_DIR: runs/phi45_physics); the scene with that
# dt (and the same strain between samples, 0.0053) is written beside it. Needs the
# start state runs/phi45/seed0/final_state.npz (docs/studies/phi45_replicas/phi45.toml).
set -euo pipefail
case_name=$1; dt=$2; strain=$3
root=$(cd "$(dirname "$0")/../../.." && pwd)
runs=${4:-$root/runs/phi45_physics}
out=$runs/${case_name}_dt$dt
scene=$runs/scenes/${case_name}_dt$dt.toml
mkdir -p "$runs/scenes"
every=$(python -c "print(max(1, round(0.0052875 / (0.052875 * $dt))))")
ckpt=$(python -c "print(max(1, round(0.5 / (0.052875 * $dt))))")
steps=$(python -c "print(round($strain / (0.052875 * $dt)))")
sed -e "s#\.\./\.\./\.\./runs/#$root/runs/#" \
    -e "s/^dt = .*/dt = $dt/" \
    -e "s/^sample_every = .*/sample_every = $every/" \
    -e "s/^checkpoint_every = .*/checkpoint_every = $ckpt/" \
    "$root/docs/studies/phi45_physics/$case_name.toml" > "$scene.new"
if [ -f "$out/checkpoint.npz" ]; then
    cmp -s "$scene.new" "$scene" || { echo "scene of $out changed" >&2; exit 2; }
    rm "$scene.new"
    lubdyn run "$scene" --out "$out" --resume --steps "$steps" --no-progress
else
    mv "$scene.new" "$scene"
    lubdyn run "$scene" --out "$out" --steps "$steps" --no-progress
fi
