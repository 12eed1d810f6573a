# Fault timing: TCU_CLUTCH_CMD is lost for 1 s, starting at instants spread across the 1-2
# upshift of a 40 % launch (the shift starts at about 2.68 s and lasts 0.29 s: fill, torque
# phase, inertia phase, lock).  Every phase must end in the same safe state: supervision
# declares the message invalid, pressures drop to 0, both clutches open, the TCU raises a
# hydraulics DTC.  `--budget 60` makes the sweep finer (at most 60 start times).
campaign: clutch_loss_1_2_shift
description: >
  A 1 s loss of TCU_CLUTCH_CMD (the clutch pressure commands) starting before, during and after
  the 1-2 upshift; the safe-state checks of faults/clutch_cmd_stop at every start time.
base: ../scenarios/faults/clutch_cmd_stop.yaml
seed: 2
set:
  duration_s: 5
checks:
  - supervision declares TCU_CLUTCH_CMD invalid within 3 cycles
  - pressure commands released within the timeout
  - clutches open within 200 ms
  - clutches stay open while the commands are missing
  - TCU reports the hydraulics fault
  - TCU leaves normal operation
  - no tie-up while the commands return
parameters:
  fault_start_s:
    path: faults[label=clutch commands lost].start_s
    range: [2.55, 3.05]
    count: 11
design: grid
report:
  worst: 3
  rank: {margin: clutches open within 200 ms}
  metrics: [vmax_kmh, shift_count, max_gear, clutch1_peak_temp_c, clutch2_peak_temp_c]
