#!/usr/bin/env bash
# Regenerates the shipped paper schedules and their verification report (lab frame, 5 x 25,
# 600 SME shots). The compile takes seconds (shipped calibration); the verification is long
# (tens of minutes on 2 cores). Run from the repository root: bash schedules/regenerate.sh
set -euo pipefail
cd "$(dirname "$0")/.."
demol compile paper --qubit q0 --out schedules/paper_q0.json
demol compile paper --qubit q0 --out schedules/paper_q0.h5
demol verify schedules/paper_q0.h5 --shots 600 --eta 1.0 --also-eta 0.5 --out schedules/paper_q0.verify.json --plots schedules/paper_q0_plots
# its drift budget (issue 27; docs/robustness.md): 52 direct perturbed runs at 5 x 12, 200 SME shots each,
# 66 min on a loaded 2-core machine; the runs are kept in paper_q0.drift_runs.jsonl (a rerun reuses them).
# The shipped report is the plain report above with this run's `robustness` block added.
demol verify schedules/paper_q0.h5 --robustness --robustness-steps 6 --robustness-checkpoint schedules/paper_q0.drift_runs.jsonl \
  --out /tmp/paper_q0.robust.json --plots /tmp/paper_q0_robust_plots
# the robust calibration of the default drift window (issue 27; shipped in the store, 621 s), its schedule and
# its frequency and xy-gain budgets (13 min); the chain model's trade-off over wider windows (38 s)
#   demol calibrate paper --qubit q0 --robust --store demol_compiler/data/calibrations --no-check
demol compile paper --qubit q0 --robust --out schedules/paper_q0_robust.h5
demol verify schedules/paper_q0_robust.h5 --shots 200 --robustness --robustness-shots 0 --drift qubit_frequency \
  --drift gain:q0.xy --robustness-checkpoint schedules/paper_q0_robust.drift_runs.jsonl --out schedules/paper_q0_robust.verify.json
#   demol calibrate paper --qubit q0 --robust-window qubit_frequency=0.1,amplitude=2,resonator_linewidth=10 \
#     --store demol_compiler/data/calibrations --no-check          # 25 min
demol compile paper --qubit q0 --robust-window qubit_frequency=0.1,amplitude=2,resonator_linewidth=10 \
  --out schedules/paper_q0_robust_kappa.h5
demol verify schedules/paper_q0_robust_kappa.h5 --shots 200 --robustness --robustness-shots 0 \
  --drift resonator_linewidth --drift gain:q0.xy --drift bath_temperature \
  --robustness-checkpoint schedules/paper_q0_robust_kappa.drift_runs.jsonl --out schedules/paper_q0_robust_kappa.verify.json
python benchmarks/robust_tradeoff.py --out benchmarks/results/robust_tradeoff.json --plot docs/robust_tradeoff.png
# the paper device on instrument channels (user-guide "Instruments"; about 7-10 min each)
for dev in paper_qblox paper_zi; do
  demol compile $dev --qubit q0 --out schedules/${dev}_q0.h5
  demol verify schedules/${dev}_q0.h5 --shots 600 --out schedules/${dev}_q0.verify.json
done
# the five-qubit chip on one feedline (issue 25): its calibrations are shipped (made with
# `for q in q0 q1 q2 q3 q4; do demol calibrate paper5 --qubit $q --store demol_compiler/data/calibrations --no-check; done`,
# 2-4 min a qubit on 2 cores); the compile takes seconds
demol compile paper5 --qubits all --out schedules/paper5.h5
# per qubit with its neighbours playing and alone, 5 x 25, 600 shots (44 min on 2 workers, loaded 2-core machine)
demol verify schedules/paper5.h5 --shots 600 --workers 2 --out schedules/paper5.verify.json
# Stage I trade-off front (SME per design; about 8 min each on 2 cores)
python benchmarks/stage1_front.py --out schedules/stage1_front.jsonl
# higher-truncation check of the full protocol (about 1 h on 2 cores)
demol simulate schedules/paper_q0.h5 --initial g,e,e+0.1f --levels 6,35 --observe-every 10 --quiet --out schedules/paper_q0.full_6x35.json
# stage-alone checks at 6 x 35 (about 20 min)
python benchmarks/stage_checks.py schedules/paper_q0.h5 --levels 6,35 --out schedules/paper_q0.stages_6x35.json
python benchmarks/plot_stage1_front.py schedules/stage1_front.jsonl docs/stage1_front.png
