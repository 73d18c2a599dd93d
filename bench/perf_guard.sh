#!/usr/bin/env bash
# The engine's speed at a base commit against the working tree, in one run.
#
# Builds dem_drum_scene at BASE_COMMIT (its own source copy and build folder)
# and at the working tree (a build folder of its own, same flags), then turns
# the flowing alpha = 5 bed (bench/data/flowing_alpha5_n10k.data, 10,000
# particles) in both, alternately (base, work, base, work, ...) at each
# thread count, and prints the median particle-steps per second of each and
# their ratio work / base. The final states are compared too: a change that
# keeps the law gives the same kinetic energy and contacts to the last digit.
#
# usage: bench/perf_guard.sh [options] BASE_COMMIT
#   --threads LIST     thread counts, default "1,2"
#   --repeats N        runs of each build per thread count, default 3
#   --steps N          timed steps per run, default 3000 (a few seconds)
#   --spin-steps N     untimed steps before them, default 200
#   --dashpot MODE     explicit or implicit (the run's dashpots), default explicit
#   --workdir DIR      builds and runs, default build/perf_guard
#   --smoke            a check that the pieces fit: 1 thread, 1 repeat, 20 + 50 steps
# Exit status: 0 done, 2 bad input, 1 a build or run failed.
# Not a test (timings drift between hours): run it before a change to dem/
# lands and give the ratio in the change's note.
set -euo pipefail

repository="$(cd "$(dirname "$0")/.." && pwd)"
threads="1,2"
repeats=3
steps=3000
spin_steps=200
dashpot=explicit
workdir="$repository/build/perf_guard"
base=""

refuse() {
  echo "perf_guard: $*" >&2
  exit 2
}

while (($#)); do
  case "$1" in
  --threads | --repeats | --steps | --spin-steps | --dashpot | --workdir)
    (($# >= 2)) || refuse "$1 needs a value"
    case "$1" in
    --threads) threads="$2" ;;
    --repeats) repeats="$2" ;;
    --steps) steps="$2" ;;
    --spin-steps) spin_steps="$2" ;;
    --dashpot) dashpot="$2" ;;
    --workdir) workdir="$2" ;;
    esac
    shift 2
    ;;
  --smoke)
    threads=1 repeats=1 steps=50 spin_steps=20
    shift
    ;;
  -h | --help)
    sed -n '2,21p' "$0" | sed 's/^# \{0,1\}//'
    exit 0
    ;;
  -*) refuse "unknown option '$1' (see --help)" ;;
  *)
    [[ -z "$base" ]] || refuse "one base commit, not '$base' and '$1'"
    base="$1"
    shift
    ;;
  esac
done
[[ -n "$base" ]] || refuse "which base commit? usage: bench/perf_guard.sh [options] BASE_COMMIT"
base_commit="$(git -C "$repository" rev-parse --verify --quiet "$base^{commit}")" ||
  refuse "'$base' is not a commit of $repository"
[[ "$threads" =~ ^[1-9][0-9]*(,[1-9][0-9]*)*$ ]] || refuse "--threads '$threads': a list such as 1,2"
for value in "$repeats" "$steps"; do
  [[ "$value" =~ ^[1-9][0-9]*$ ]] || refuse "--repeats and --steps take a positive integer, not '$value'"
done
[[ "$spin_steps" =~ ^[0-9]+$ ]] || refuse "--spin-steps takes an integer >= 0, not '$spin_steps'"
[[ "$dashpot" == explicit || "$dashpot" == implicit ]] ||
  refuse "--dashpot '$dashpot': explicit or implicit"

mkdir -p "$workdir"
workdir="$(cd "$workdir" && pwd)"
log="$workdir/build.log"
: >"$log"

# Both builds with the same generator, flags and tests off; only the target.
build() { # build SOURCE BUILD_DIR
  cmake -S "$1" -B "$2" -DCMAKE_BUILD_TYPE=Release -DBUILD_TESTING=OFF >>"$log" 2>&1 &&
    cmake --build "$2" --target dem_drum_scene -j2 >>"$log" 2>&1 ||
    {
      echo "perf_guard: building $1 failed; the log: $log" >&2
      tail -n 30 "$log" >&2
      exit 1
    }
}

base_source="$workdir/base_${base_commit:0:12}"
if [[ ! -f "$base_source/.complete" ]]; then
  rm -rf "$base_source"
  mkdir -p "$base_source"
  git -C "$repository" archive "$base_commit" | tar -x -C "$base_source"
  touch "$base_source/.complete"
fi
echo "perf_guard: building the base ${base_commit:0:12} and the working tree ..." >&2
build "$base_source" "$base_source/build"
build "$repository" "$workdir/work_build"
declare -A binary=([base]="$base_source/build/bench/dem_drum_scene"
  [work]="$workdir/work_build/bench/dem_drum_scene")

# The benchmark's scene (scene.json) for the flowing start, as dem_vs_liggghts.py writes it.
scene="$workdir/scene"
mkdir -p "$scene"
python3 - "$repository/bench" "$scene" <<'EOF'
import sys
sys.path.insert(0, sys.argv[1])
import dem_vs_liggghts as benchmark
scene_directory = sys.argv[2]
sys.argv = ["dem_vs_liggghts.py", "--n", "10000", "--alpha", "5"]
benchmark.write_scene(scene_directory, benchmark.parse_arguments())
EOF
cp "$repository/bench/data/flowing_alpha5_n10k.data" "$scene/start.data"

results="$workdir/runs.tsv"
printf 'build\tthreads\trepeat\tparticle_steps_per_second\tkinetic_energy\tparticle_contacts\n' >"$results"
IFS=, read -r -a thread_counts <<<"$threads"
for count in "${thread_counts[@]}"; do
  for ((repeat = 1; repeat <= repeats; ++repeat)); do
    for which in base work; do
      run="$workdir/run_${which}_${count}_${repeat}"
      mkdir -p "$run"
      (cd "$run" && "${binary[$which]}" run --scene "$scene/scene.json" --data "$scene/start.data" \
        --spin-steps "$spin_steps" --steps "$steps" --threads "$count" --dashpot "$dashpot" \
        --output result.json >run.out 2>&1) || {
        echo "perf_guard: the $which run at $count threads failed; $run/run.out:" >&2
        tail -n 20 "$run/run.out" >&2
        exit 1
      }
      python3 - "$run/result.json" "$which" "$count" "$repeat" >>"$results" <<'EOF'
import json, sys
r = json.load(open(sys.argv[1]))
print("\t".join(sys.argv[2:5] + [repr(r["particle_steps_per_second"]), repr(r["kinetic_energy"]),
                                 str(r["particle_contacts"])]))
EOF
    done
  done
done

python3 - "$results" "$base_commit" "$steps" "$spin_steps" "$dashpot" <<'EOF'
import csv, platform, statistics, sys
rows = list(csv.DictReader(open(sys.argv[1]), delimiter="\t"))
base, steps, spin, dashpot = sys.argv[2][:12], sys.argv[3], sys.argv[4], sys.argv[5]
cpu = next((line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo")
            if line.startswith("model name")), platform.processor())
print(f"perf_guard: {base} (base) against the working tree, flowing alpha = 5 bed, 10,000 "
      f"particles, {spin} + {steps} steps, {dashpot} dashpots, {cpu}")
print("| threads | base M particle-steps/s (median) | work (median) | work / base | same final state |")
print("| --- | --- | --- | --- | --- |")
for threads in sorted({int(r["threads"]) for r in rows}):
    def of(build):
        return [r for r in rows if r["build"] == build and int(r["threads"]) == threads]
    rate = {b: statistics.median(float(r["particle_steps_per_second"]) for r in of(b))
            for b in ("base", "work")}
    same = all((r["kinetic_energy"], r["particle_contacts"]) ==
               (of("base")[0]["kinetic_energy"], of("base")[0]["particle_contacts"])
               for r in of("base") + of("work"))
    print(f"| {threads} | {rate['base'] / 1e6:.2f} | {rate['work'] / 1e6:.2f} | "
          f"{rate['work'] / rate['base']:.3f} | {'yes' if same else 'no'} |")
EOF
echo "perf_guard: every run in $results" >&2
