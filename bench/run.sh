#!/usr/bin/env bash
# bench/run.sh [quick|full]: throughput, recoat against LAMMPS, error against run time, stability
# under stress. Writes bench/results/<mode>/*.json|csv|png and prints bench/results/<mode>/summary.md.
#   quick (~15 min on 2 cores): settle 5,000 particles; the quick recoating scene for throughput;
#         LAMMPS on 5,000 x 5,000 steps (settle, then spread that bed); errors and stress on
#         tests/server/tiny.json.
#   full  (~2.5 h): settle 5,000 and 20,000 x 20,000 steps; quick and paper-reference scenes;
#         LAMMPS on 20,000 x 20,000 (settle, then spread); errors on the quick scene for seeds 1-8
#         (three seeds could not pin the noise floor down: bench/README.md).
# Timed runs are never part of the test suite; this machine's timings drift by +-30 %.
set -euo pipefail
mode="${1:-quick}"
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
bash scripts/setup.sh > /dev/null
command -v lmp > /dev/null || apt-get install -y -q lammps > /dev/null || echo "bench: no LAMMPS (apt-get install lammps); skipping the comparison"
bash scripts/build.sh > /dev/null
out="bench/results/$mode"
mkdir -p "$out"
py=/usr/bin/python3
export OMP_WAIT_POLICY=ACTIVE  # one run at a time: spinning threads are the fast choice
bench=build/bench/settle_bench
recoat=build/runner/recoat

echo "== throughput: settling"
if [ "$mode" = full ]; then sizes=5000,20000; steps=20000; else sizes=5000; steps=5000; fi
$bench --particles $sizes --threads 1,2 --gamma 0,1e-4 --steps $steps > "$out/throughput-settle.json"
echo "== skipping what a scene does not need: re-sort and sleeping on a settled bed"
n=${sizes##*,}
for opt in "--sort 1 --sleep 0" "--sort 0 --sleep 0" "--sort 1 --sleep 1"; do
  $bench --particles $n --threads 2 --gamma 1e-4 --warmup 15000 --steps 1000 --repeat 3 $opt
done | $py -c "import sys,json; print(json.dumps([json.loads(l.strip().rstrip(',')) for l in sys.stdin if l.strip().startswith('{')], indent=1))" > "$out/throughput-options.json"

echo "== throughput: spreading (whole recoating process)"
scenes="examples/quick.json"; [ "$mode" = full ] && scenes="$scenes examples/paper-reference.json"
: > "$out/throughput-spread.csv.tmp"
for s in $scenes; do
  for t in 1 2; do
    for sleep in false true; do
      d=$(mktemp -d)
      $py -c "import json,sys; s=json.load(open('$s')); s.setdefault('numerics',{})['sleep']={'enabled':$([ $sleep = true ] && echo True || echo False)}; json.dump(s,open('$d/spec.json','w'))"
      $recoat run "$d/spec.json" -o "$d/out" --threads $t > /dev/null 2>&1
      $py -c "
import json; m=json.load(open('$d/out/metrics.json')); r=m['run']; n=m['particles']['total']
print(f\"$s,$t,$sleep,{n},{r['steps']},{r['wall_time']:.2f},{1e9*r['wall_time']/(n*r['steps']):.1f},{m['packing_fraction']['mean']:.4f},{m['layer_height']['mean_over_nominal']:.3f}\")" >> "$out/throughput-spread.csv.tmp"
      rm -rf "$d"
    done
  done
done
{ echo "scene,threads,sleep,particles,steps,wall_time_s,ns_per_particle_step,phi_mean,t_over_t0"; cat "$out/throughput-spread.csv.tmp"; } > "$out/throughput-spread.csv"
rm -f "$out/throughput-spread.csv.tmp"

if command -v lmp > /dev/null; then
  echo "== recoat against LAMMPS (settling, then spreading that bed; gamma 0)"
  if [ "$mode" = full ]; then ln=20000; ls=20000; else ln=5000; ls=5000; fi
  $py bench/lammps_compare.py $bench "$out/lammps.json" --particles $ln --steps $ls --repeat 3
fi

echo "== error against run time"
if [ "$mode" = full ]; then espec=examples/quick.json; eseeds=1,2,3,4,5,6,7,8; else espec=tests/server/tiny.json; eseeds=1,2,3; fi
$py bench/error_study.py $recoat $espec "$out/error" --seeds $eseeds --threads 2

echo "== stability under stress"
$py bench/stress.py $recoat tests/server/tiny.json "$out/stress" --threads 2
rm -rf "$out/error/runs" "$out/stress/runs"  # spec and result folders of every run: large, not kept

$py bench/summarize.py "$out" > "$out/summary.md"
cat "$out/summary.md"
