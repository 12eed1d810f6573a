# TCU_CLUTCH_CMD stops while driving in 3rd: the mechatronic unit must fall back to its safe
# state on its own (valves unpowered, clutch pressures decay, both clutches open) within the
# message timeout.  The TCU cannot see that its frames are lost; it sees clutch pressures that
# no longer follow its commands and must report that and stop using the clutches.
scenario: clutch_cmd_stop
description: >
  The bench stops receiving TCU_CLUTCH_CMD for 1 s at 6 s (as if the TCU's frame were lost on
  the plant bus).  Supervision must declare it invalid after 3 cycles (30 ms), apply 0 bar to
  both clutches, and the clutches must stop transmitting torque within 200 ms; the TCU must
  raise a clutch hydraulics DTC and leave normal operation within 500 ms, and keep the engine
  off its fuel cut (a torque limit request) while the drive is lost.
duration_s: 10
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.8, brake_pressure_bar: 0}
  - {at_s: 1.0, pedal_pct: 40}
faults:
  - can: stop
    message: TCU_CLUTCH_CMD
    start_s: 6.0
    duration_s: 1.0
    label: clutch commands lost
checks:
  - name: supervision declares TCU_CLUTCH_CMD invalid within 3 cycles
    eventually: valid.TCU_CLUTCH_CMD == 0
    after_fault: clutch commands lost
    within_ms: 32
  - name: TCU_CLUTCH_CMD valid again once it returns
    always: valid.TCU_CLUTCH_CMD == 1
    from_s: 7.1
  - name: pressure commands released within the timeout
    eventually: clutch1_pressure_cmd_bar == 0 and clutch2_pressure_cmd_bar == 0
    after_fault: clutch commands lost
    within_ms: 50
  - name: clutches open within 200 ms
    eventually: abs(clutch1_torque_nm) < 5 and abs(clutch2_torque_nm) < 5
    after_fault: clutch commands lost
    within_ms: 200
  - name: clutches stay open while the commands are missing
    always: abs(clutch1_torque_nm) < 5 and abs(clutch2_torque_nm) < 5
    during_fault: clutch commands lost
    skip_ms: 200
  - name: TCU reports the hydraulics fault
    dtc: [CLUTCH1_PRESSURE_LOW, CLUTCH2_PRESSURE_LOW, CLUTCH1_SLIP, CLUTCH2_SLIP, LINE_PRESSURE_LOW]
    after_fault: clutch commands lost
    within_ms: 500
  - name: TCU leaves normal operation
    eventually: tcu_state >= 3
    after_fault: clutch commands lost
    within_ms: 500
  # with the drive lost and the driver still on the pedal, the unloaded engine would run to its
  # fuel cut and stay there (3 s at 5000 rpm before issue 13): the TCU limits its torque
  - name: engine not held on the fuel cut
    never: fuel_cut == 1
    after_fault: clutch commands lost
    skip_ms: 500
  - name: engine limited while the drive is lost
    measure: engine_speed_rpm
    stat: max
    unit: rpm
    after_fault: clutch commands lost
    skip_ms: 1000
    at_most: 4600
  - name: no tie-up while the commands return
    never: clutch1_locked and clutch2_locked and shaft1_gear != 0 and shaft2_gear != 0
  - name: UDS CLUTCH1_PRESSURE_LOW failed and confirmed, with its snapshot
    uds_dtc: CLUTCH1_PRESSURE_LOW
    status: [testFailed, confirmedDTC]
    after_fault: clutch commands lost
    within_ms: 2000
    snapshot: {gear.actual: [3, 3], vehicle_speed: [30, 45]}
