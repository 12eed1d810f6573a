# The second example TCU's description (docs/tcu-description.md): its own DTC numbering, DIDs,
# snapshot record, debounce, heal and aging (examples/second_tcu/diagnostics.py), in the
# library's vocabulary.  Given with
#     hil run SCENARIO --tcu external --sil unix:/tmp/second.sock \
#         --tcu-description examples/second_tcu/tcu_description.yaml
# tests/sil/test_second_tcu.py holds it to diagnostics.py and runs it against the library.
tcu_description: 1
name: second_tcu example
# The driving is the reference controller's (see tcu.py), so it has the reference's behaviours.
capabilities: [upshift, downshift, kickdown, manual_mode, paddles, reverse, park, creep, launch,
               limp_home, traction_control, engine_intervention, grade_hold]
limp_home: hold_gear
# TCU_STATUS.ActiveDtc shows the status_code of the newest active DTC, DtcCount the DTCs stored
status_fields: [gear_actual, gear_target, selector_actual, shift_active, limp_home, tcu_state,
                active_dtc, dtc_count, display_gear, display_mode]
diagnostics:
  sessions: [0x01, 0x03]
  services:
    DiagnosticSessionControl: [0x01, 0x03]
    ECUReset: [0x01]
    ClearDiagnosticInformation: []
    ReadDTCInformation: [0x01, 0x02, 0x04, 0x06, 0x0A]
    ReadDataByIdentifier: []
    WriteDataByIdentifier: []
    TesterPresent: [0x00]
  timing: {p2_ms: 25, p2_star_ms: 2000, s3_ms: 4000}
  aging_cycles: 5
  status_availability_mask: 0xFF
  # network DTCs: debounced 80 ms after the node's supervision holds the message invalid, healed
  # after 400 ms valid; two per message: timeout (FTB 0x87) and corrupt (FTB 0x81)
  dtc_defaults: {confirmation: immediate}
  dtcs:
    # network: debounced 80 ms after the supervision holds the message invalid (its timeout,
    # docs/tcu-interface.md section 3, comes first), healed after 400 ms valid; two DTCs per message:
    # timeout (no frame for 250 ms, FTB 0x87) and corrupt (frames arrive, none valid, FTB 0x81)
    - {number: 0xC40187, class: ENGINE_MSG_LOST, name: engine message timeout, debounce_ms: 80, heal_ms: 400, warning_lamp: true, status_code: 0x1107}
    - {number: 0xC40181, class: ENGINE_MSG_LOST, name: engine message corrupt, debounce_ms: 80, heal_ms: 400, warning_lamp: true, status_code: 0x1101}
    - {number: 0xC40287, class: ENGINE_TORQUE_MSG_LOST, name: engine torque message timeout, debounce_ms: 80, heal_ms: 400, status_code: 0x1117}
    - {number: 0xC40281, class: ENGINE_TORQUE_MSG_LOST, name: engine torque message corrupt, debounce_ms: 80, heal_ms: 400, status_code: 0x1111}
    - {number: 0xC40387, class: SELECTOR_MSG_LOST, name: selector message timeout, debounce_ms: 80, heal_ms: 400, status_code: 0x1127}
    - {number: 0xC40381, class: SELECTOR_MSG_LOST, name: selector message corrupt, debounce_ms: 80, heal_ms: 400, status_code: 0x1121}
    - {number: 0xC40487, class: WHEEL_SPEED_MSG_LOST, name: wheel speed message timeout, debounce_ms: 80, heal_ms: 400, status_code: 0x1137}
    - {number: 0xC40481, class: WHEEL_SPEED_MSG_LOST, name: wheel speed message corrupt, debounce_ms: 80, heal_ms: 400, status_code: 0x1131}
    - {number: 0xC40587, class: BRAKE_MSG_LOST, name: brake message timeout, debounce_ms: 80, heal_ms: 400, status_code: 0x1147}
    - {number: 0xC40581, class: BRAKE_MSG_LOST, name: brake message corrupt, debounce_ms: 80, heal_ms: 400, status_code: 0x1141}
    - {number: 0xD60187, class: SHAFT_SPEED_MSG_LOST, name: shaft speeds timeout, debounce_ms: 80, heal_ms: 400, warning_lamp: true, status_code: 0x1157}
    - {number: 0xD60181, class: SHAFT_SPEED_MSG_LOST, name: shaft speeds corrupt, debounce_ms: 80, heal_ms: 400, warning_lamp: true, status_code: 0x1151}
    - {number: 0xD60287, class: CLUTCH_PRESSURE_MSG_LOST, name: clutch pressures timeout, debounce_ms: 80, heal_ms: 400, status_code: 0x1167}
    - {number: 0xD60281, class: CLUTCH_PRESSURE_MSG_LOST, name: clutch pressures corrupt, debounce_ms: 80, heal_ms: 400, status_code: 0x1161}
    - {number: 0xD60387, class: RAIL_POSITION_MSG_LOST, name: rail positions timeout, debounce_ms: 80, heal_ms: 400, status_code: 0x1177}
    - {number: 0xD60381, class: RAIL_POSITION_MSG_LOST, name: rail positions corrupt, debounce_ms: 80, heal_ms: 400, status_code: 0x1171}
    - {number: 0xD60487, class: TEMPERATURE_MSG_LOST, name: temperatures timeout, debounce_ms: 80, heal_ms: 400, status_code: 0x1187}
    - {number: 0xD60481, class: TEMPERATURE_MSG_LOST, name: temperatures corrupt, debounce_ms: 80, heal_ms: 400, status_code: 0x1181}
    # components: the controller's monitors, with their debounce; latched to the cycle's end where
    # the monitor latches; no heal time of this TCU's own (not declared)
    - {number: 0x2A0164, class: OUTPUT_SPEED_IMPLAUSIBLE, debounce_ms: 300, latched: true, warning_lamp: true, status_code: 0x2A01}
    - {number: 0x2A0264, class: SHAFT1_SPEED_IMPLAUSIBLE, debounce_ms: 300, latched: true, warning_lamp: true, status_code: 0x2A02}
    - {number: 0x2A0364, class: SHAFT2_SPEED_IMPLAUSIBLE, debounce_ms: 300, latched: true, warning_lamp: true, status_code: 0x2A03}
    - {number: 0x2A0464, class: VEHICLE_SPEED_IMPLAUSIBLE, debounce_ms: 300, latched: true, status_code: 0x2A04}
    - {number: 0x2A1192, class: CLUTCH1_PRESSURE_LOW, debounce_ms: 250, latched: true, warning_lamp: true, status_code: 0x2A05}
    - {number: 0x2A1292, class: CLUTCH2_PRESSURE_LOW, debounce_ms: 250, latched: true, warning_lamp: true, status_code: 0x2A06}
    - {number: 0x2A1300, class: CLUTCH1_SLIP, debounce_ms: 300, latched: true, warning_lamp: true, status_code: 0x2A07}
    - {number: 0x2A1400, class: CLUTCH2_SLIP, debounce_ms: 300, latched: true, warning_lamp: true, status_code: 0x2A08}
    - {number: 0x2A1592, class: LINE_PRESSURE_LOW, debounce_ms: 500, latched: true, warning_lamp: true, status_code: 0x2A09}
    - {number: 0x2A2198, class: CLUTCH1_OVERTEMP, debounce_ms: 0, status_code: 0x2A0A}
    - {number: 0x2A2298, class: CLUTCH2_OVERTEMP, debounce_ms: 0, status_code: 0x2A0B}
    - {number: 0x2A3171, class: SYNC_RAIL1_FAILED, latched: true, warning_lamp: true, status_code: 0x2A0C}
    - {number: 0x2A3271, class: SYNC_RAIL2_FAILED, latched: true, warning_lamp: true, status_code: 0x2A0D}
    - {number: 0x2A3371, class: SYNC_RAIL3_FAILED, latched: true, warning_lamp: true, status_code: 0x2A0E}
    - {number: 0x2A3471, class: SYNC_RAIL4_FAILED, latched: true, warning_lamp: true, status_code: 0x2A0F}
    - {number: 0x2A4100, class: ENGINE_INTERVENTION_IGNORED, debounce_ms: 200, latched: true, warning_lamp: true, status_code: 0x2A10}
    - {number: 0xC40087, class: NO_INPUTS_AT_START, debounce_ms: 1000, warning_lamp: true, status_code: 0x2A11}
  dids:
    - name: software_version
      did: 0xF1A0
      fields: [{name: version, type: ascii, length: 12}]
    - name: vehicle_speed
      did: 0x4A10
      fields: [{name: speed, type: uint16, scale: 0.1, unit: km/h}]
    - name: engine_speed
      did: 0x4A11
      fields: [{name: speed, type: uint16, scale: 0.25, unit: rpm}]
    - name: gear                     # a bit-field DID: two nibbles, then two flags and 6 spare bits
      did: 0x4A12
      fields:
        - {name: actual, type: bits, bits: 4}
        - {name: target, type: bits, bits: 4}
        - {name: shift_active, type: bits, bits: 1}
        - {name: limp_home, type: bits, bits: 1}
        - {name: reserved, type: bits, bits: 6}
    - name: clutch_temperatures
      did: 0x4A13
      fields:
        - {name: clutch1, type: uint8, offset: -40, unit: degC}
        - {name: clutch2, type: uint8, offset: -40, unit: degC}
    - name: clutch_kiss_points
      did: 0x4A14
      fields:
        - {name: clutch1, type: uint8, scale: 0.02, unit: bar}
        - {name: clutch2, type: uint8, scale: 0.02, unit: bar}
    - name: dtc_count
      did: 0x4A15
      fields: [{name: count, type: uint16}]
    - name: creep_torque
      role: calibration
      did: 0x4B00
      write_sessions: [0x03]
      fields: [{name: torque, type: uint16, scale: 0.5, unit: Nm, min: 0, max: 60}]
  snapshots:
    - {record: 0x10, dids: [gear, vehicle_speed, engine_speed]}
