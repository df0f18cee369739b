#!/usr/bin/env bash
# Physics cost of the paper's pickup episode: myogrip (rapier) against MuJoCo on the same
# hand, in one run on this machine. Installs `mujoco` from PyPI into a venv under the
# cargo target directory, exports the hand as MJCF with the myogrip binary, times the same
# scripted episode in both and prints both JSON lines and the ratio myogrip/MuJoCo
# (per step over the episode, and per step in contact; < 1 means myogrip is faster):
# ROUNDS alternating rounds, each side's fastest round compared, and the median of the
# per-round ratios beside it.
#
#   bench/mujoco_ratio.sh            (env: CARGO_TARGET_DIR, MUJOCO_VERSION, EPISODES, ROUNDS)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
target=${CARGO_TARGET_DIR:-$root/target}
venv=$target/bench-venv
episodes=${EPISODES:-5}
rounds=${ROUNDS:-5}

if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check "mujoco${MUJOCO_VERSION:+==$MUJOCO_VERSION}"

(cd "$root" && CARGO_TARGET_DIR=$target cargo build --quiet --release -p myogrip --bin myogrip)
bin=$target/release/myogrip
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$bin" export-mjcf --out "$work/hand.xml" --object Cuboid0

# The machine is shared and noisy: alternate the two simulators for $rounds rounds and
# compare each one's least-disturbed round (the minimum), printing every round.
: > "$work/mujoco.jsonl"
: > "$work/myogrip.jsonl"
for round in $(seq 1 "$rounds"); do
    mujoco_json=$("$venv/bin/python" "$root/bench/mujoco_episode.py" "$work/hand.xml" --episodes "$episodes")
    myogrip_json=$("$bin" bench sim --json --episodes "$episodes")
    echo "round $round mujoco:  $mujoco_json"
    echo "round $round myogrip: $myogrip_json"
    echo "$mujoco_json" >> "$work/mujoco.jsonl"
    echo "$myogrip_json" >> "$work/myogrip.jsonl"
done
python3 - "$work/myogrip.jsonl" "$work/mujoco.jsonl" <<'PY'
import json, statistics, sys
mine, theirs = ([json.loads(l) for l in open(p)] for p in sys.argv[1:3])
def best(runs, key):
    return min(r[key] for r in runs)
line = {"rounds": len(mine)}
for key, name in (("us_per_step_episode", "episode"), ("us_per_step_contact", "contact")):
    if all(r[key] for r in mine + theirs):
        line[f"myogrip_{name}_us"] = best(mine, key)
        line[f"mujoco_{name}_us"] = best(theirs, key)
        line[f"ratio_{name}"] = round(best(mine, key) / best(theirs, key), 3)
        line[f"ratio_{name}_median_of_rounds"] = round(
            statistics.median(a[key] / b[key] for a, b in zip(mine, theirs)), 3)
print("ratio myogrip/mujoco:", json.dumps(line))
PY
