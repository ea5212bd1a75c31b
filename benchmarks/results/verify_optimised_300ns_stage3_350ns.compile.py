# The full protocol with the optimiser's 300 ns Stage I and a 350 ns Stage III (1000 ns), for
# `demol verify /tmp/opt300_full.json --shots 0 --out benchmarks/results/verify_optimised_300ns_stage3_350ns.json`.
# Run from the repository root; Stage I 300 ns and Stage III 350 ns calibrations are in
# benchmarks/results/front_calibrations (made by the same compile with calibrate=True).
from demol_compiler.calibration.store import SHIPPED_DIR, CalibrationStore
from demol_compiler.model.device import load_device
from demol_compiler.model.instruction import DemolitionMeasure
from demol_compiler.pipeline.compiler import compile_schedule
from demol_compiler.schedule import save_schedule

dev = load_device("paper")
dev = dev.model_copy(update={"pipeline": dev.pipeline.model_copy(update={"options": {
    "readout_reset": {"duration": 300.0}, "qubit_reset": {"duration": 350.0}}})})
store = CalibrationStore(["benchmarks/results/front_calibrations", SHIPPED_DIR])
s = compile_schedule(dev, DemolitionMeasure(qubit="q0"), calibrate=True, store=store)
save_schedule(s, "/tmp/opt300_full.json")
print(s.duration, s.provenance.calibration)
