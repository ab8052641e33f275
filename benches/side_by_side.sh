#!/usr/bin/env bash
# One run, one table: poekin on the classic PSM (frame tool_tip) next to the libm floor and
# Pinocchio C++, on the same core in the same minutes, so that the machine's load moves all
# columns alike. Not part of CI (it needs the `pin` wheel; see benches/pinocchio/README.md).
#
#   bash benches/side_by_side.sh            # CORE=0 by default; PINOCCHIO_PREFIX to override
#
# Rows: scalar generated FK, fused FK + space Jacobian, the batch per configuration (default
# build: the AVX2/FMA or AVX-512 path is chosen at run time; closure and frame API; at
# 10 000 configurations and again at 1000, whose 0.4 MB of outputs fit in L2; with the
# `memory` row, the batch FK + Jacobian's output stores alone),
# closed-form IK (`poekin bench`, its rows interleaved, 31 rounds over 10 000
# configurations, with each row's median ratio over rounds to the five `f64::sin_cos` calls
# of one FK timed in the same rounds), those libm calls alone, and
# generated inverse dynamics and regressor, by value and `regressor_into` a reused matrix
# (`cargo bench --bench dynamics`, criterion median)
# against Pinocchio's `rnea` and `computeJointTorqueRegressor` on the same arm and states.
# Without Pinocchio the table has its poekin and libm columns only.
set -euo pipefail
cd "$(dirname "$0")/.."
CORE=${CORE:-0}
P=${PINOCCHIO_PREFIX:-$(ls -d /tmp/pinvenv/lib/python3*/site-packages/cmeel.prefix 2>/dev/null | head -1)}
OUT=target/side_by_side
mkdir -p "$OUT"

cargo build --release --quiet --bin poekin
have_pin=0
if [ -n "$P" ] && [ -d "$P/include/pinocchio" ]; then
  have_pin=1
  flags=(-std=c++17 -O3 -DNDEBUG -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS
    -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30
    -DBOOST_FUSION_INVOKE_MAX_ARITY=12 -I"$P/include" -I"$P/include/eigen3")
  libs=(-L"$P/lib" -lpinocchio_default -Wl,-rpath,"$P/lib")
  for b in psm_classic psm_dynamics; do
    if [ ! -x "$OUT/$b" ] || [ "benches/pinocchio/$b.cpp" -nt "$OUT/$b" ]; then
      g++ "${flags[@]}" "benches/pinocchio/$b.cpp" -o "$OUT/$b" "${libs[@]}"
    fi
  done
else
  echo "Pinocchio not found (set PINOCCHIO_PREFIX to the wheel's cmeel.prefix); poekin and libm only" >&2
fi

echo "load before: $(cut -d' ' -f1-3 /proc/loadavg)" | tee "$OUT/load.txt"
taskset -c "$CORE" target/release/poekin bench psm-spec/psm-classic.toml --json >"$OUT/poekin.json"
# The batch again with outputs small enough for the core's L2 cache (1000 configurations write
# 0.4 MB; the default 10 000 write 4.2 MB, and the `memory` row times those stores alone).
taskset -c "$CORE" target/release/poekin bench psm-spec/psm-classic.toml --configs 1000 --json \
  >"$OUT/poekin_1000.json"
if [ $have_pin = 1 ]; then
  taskset -c "$CORE" "$OUT/psm_classic" >"$OUT/pinocchio_kinematics.txt"
  taskset -c "$CORE" "$OUT/psm_dynamics" >"$OUT/pinocchio_dynamics.txt"
fi
taskset -c "$CORE" cargo bench --quiet --bench dynamics -- psm_classic_dynamics/generated \
  >"$OUT/criterion.txt" 2>&1
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)" | tee -a "$OUT/load.txt"

python3 - "$OUT" "$have_pin" <<'EOF'
import json, re, sys, pathlib
out, have_pin = pathlib.Path(sys.argv[1]), sys.argv[2] == "1"
b = json.loads((out / "poekin.json").read_text())
# ns and the per-round ratio to the libm floor (poekin bench interleaves its rows and takes
# each row's ratio within a round, so the ratio is not ns / libm ns of the medians).
row = {(r["engine"], r["function"]): r for r in b["rows"]}
b1000 = json.loads((out / "poekin_1000.json").read_text())
row1000 = {(r["engine"], r["function"]): r for r in b1000["rows"]}
def lanes(engine):
    r = row.get((engine, "fk"))
    return f"{r['lanes']} lanes ({r['kernel']})" if r else "?"
pin = {}
if have_pin:
    for f in ("pinocchio_kinematics.txt", "pinocchio_dynamics.txt"):
        for line in (out / f).read_text().splitlines():
            m = re.match(r"pinocchio (.*?)(?: \(.*\))?: ([0-9.]+) ns", line)
            if m:
                pin[m.group(1)] = float(m.group(2))
def crit(name):
    p = pathlib.Path("target/criterion/psm_classic_dynamics") / name / "new/estimates.json"
    return json.loads(p.read_text())["median"]["point_estimate"]
def pk(engine, function, rows=row):
    r = rows.get((engine, function))
    return (r["median_ns"], r["over_libm_sin_cos"]) if r else (None, None)
n = b["configurations"]
rows = [
    ("generated FK (scalar)", *pk("generated", "fk"), pin.get("fk")),
    ("generated FK + space Jacobian (fused)", *pk("generated", "fk_jacobian"), pin.get("fk + frame Jacobian")),
    (f"batch FK, per configuration, closure API, {lanes('simd_x4_fn')}", *pk("simd_x4_fn", "fk"), None),
    (f"batch FK + Jacobian, per configuration, closure API, {lanes('simd_x4_fn')}", *pk("simd_x4_fn", "fk_jacobian"), None),
    (f"batch FK, per configuration, frame API, {lanes('simd_frame_fn')}", *pk("simd_frame_fn", "fk"), None),
    (f"batch FK + Jacobian, per configuration, frame API, {lanes('simd_frame_fn')}", *pk("simd_frame_fn", "fk_jacobian"), None),
    (f"the batch FK + Jacobian's output stores alone, per configuration ({n} configurations)", *pk("memory", "store fk_jacobian"), None),
    (f"batch FK, closure API, {lanes('simd_x4_fn')}, 1000 configurations (0.4 MB of outputs)", *pk("simd_x4_fn", "fk", row1000), None),
    (f"batch FK + Jacobian, closure API, {lanes('simd_x4_fn')}, 1000 configurations", *pk("simd_x4_fn", "fk_jacobian", row1000), None),
    (f"batch FK, frame API, {lanes('simd_frame_fn')}, 1000 configurations", *pk("simd_frame_fn", "fk", row1000), None),
    (f"batch FK + Jacobian, frame API, {lanes('simd_frame_fn')}, 1000 configurations", *pk("simd_frame_fn", "fk_jacobian", row1000), None),
    ("the output stores alone, 1000 configurations", *pk("memory", "store fk_jacobian", row1000), None),
    ("closed-form IK (generated)", *pk("generated", "ik_closed_form"), None),
    ("poekin_math sin_cos x5", *pk("poekin_math", "sin_cos x5"), None),
    ("libm f64::sin_cos x5", *pk("libm", "sin_cos x5"), None),
    # criterion, minutes after poekin bench: no ratio to a floor of the same rounds.
    ("generated inverse dynamics", crit("generated_inverse_dynamics"), None, pin.get("rnea")),
    ("generated regressor (by value)", crit("generated_regressor"), None, pin.get("computeJointTorqueRegressor")),
    ("generated regressor_into (reused matrix)", crit("generated_regressor_into"), None, pin.get("computeJointTorqueRegressor")),
    ("generated regressor_into_f64 (AVX2 build)", crit("generated_regressor_into_f64"), None, pin.get("computeJointTorqueRegressor")),
]
lines = ["| classic PSM | poekin ns | / libm sin_cos x5 (per round) | Pinocchio ns | Pinocchio / poekin |",
         "|---|---|---|---|---|"]
for name, ns, over, p in rows:
    if ns is None:  # no such row in this build
        continue
    ps = f"{p:.1f}" if p else "-"
    ratio = f"{p / ns:.2f}x" if p else "-"
    ov = f"{over:.2f}" if over is not None else "-"
    lines.append(f"| {name} | {ns:.1f} | {ov} | {ps} | {ratio} |")
text = "\n".join(lines)
print(text)
(out / "table.md").write_text(text + "\n")
EOF
