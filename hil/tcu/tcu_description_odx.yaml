# The reference TCU's description through its PDX (docs/tcu-description.md, "ODX and PDX"):
# DTC numbers and names, DIDs and their layouts, the snapshot record, sessions and services come
# from hil/tcu/reference.pdx (written by tools/gen_reference_pdx.py from the TCU's own tables);
# what ODX cannot say (fault classes, debounce, heal, latched, lamp, status codes, capabilities,
# status fields, timing, aging) is written here.  `builtin:reference_odx`;
# tests/description/test_odx.py holds it equal to `builtin:reference`.
tcu_description: 1
name: reference
capabilities: [upshift, downshift, kickdown, manual_mode, paddles, reverse, park, creep, launch,
               limp_home, traction_control, engine_intervention, grade_hold]
limp_home: hold_gear
status_fields: [gear_actual, gear_target, selector_actual, shift_active, limp_home, tcu_state,
                active_dtc, dtc_count, display_gear, display_mode]
diagnostics:
  odx: {pdx: reference.pdx, variant: DCT_REF}
  timing: {p2_ms: 50, p2_star_ms: 5000, s3_ms: 5000}
  aging_cycles: 3
  status_availability_mask: 0xFF
  dtc_defaults: {confirmation: immediate}
  dtcs:
    - {odx: ENGINE_MSG_LOST, class: ENGINE_MSG_LOST, debounce_ms: 50, heal_ms: 1000, warning_lamp: true, status_code: 0x0101}
    - {odx: ENGINE_TORQUE_MSG_LOST, class: ENGINE_TORQUE_MSG_LOST, debounce_ms: 50, heal_ms: 1000, status_code: 0x0102}
    - {odx: SELECTOR_MSG_LOST, class: SELECTOR_MSG_LOST, debounce_ms: 50, heal_ms: 1000, status_code: 0x0103}
    - {odx: WHEEL_SPEED_MSG_LOST, class: WHEEL_SPEED_MSG_LOST, debounce_ms: 50, heal_ms: 1000, status_code: 0x0104}
    - {odx: BRAKE_MSG_LOST, class: BRAKE_MSG_LOST, debounce_ms: 50, heal_ms: 1000, status_code: 0x0105}
    - {odx: SHAFT_SPEED_MSG_LOST, class: SHAFT_SPEED_MSG_LOST, debounce_ms: 50, heal_ms: 1000, warning_lamp: true, status_code: 0x0111}
    - {odx: CLUTCH_PRESSURE_MSG_LOST, class: CLUTCH_PRESSURE_MSG_LOST, debounce_ms: 50, heal_ms: 1000, status_code: 0x0112}
    - {odx: RAIL_POSITION_MSG_LOST, class: RAIL_POSITION_MSG_LOST, debounce_ms: 50, heal_ms: 1000, warning_lamp: true, status_code: 0x0113}
    - {odx: TEMPERATURE_MSG_LOST, class: TEMPERATURE_MSG_LOST, debounce_ms: 50, heal_ms: 1000, status_code: 0x0114}
    - {odx: OUTPUT_SPEED_IMPLAUSIBLE, class: OUTPUT_SPEED_IMPLAUSIBLE, debounce_ms: 300, latched: true, warning_lamp: true, status_code: 0x0201}
    - {odx: SHAFT1_SPEED_IMPLAUSIBLE, class: SHAFT1_SPEED_IMPLAUSIBLE, debounce_ms: 300, latched: true, warning_lamp: true, status_code: 0x0202}
    - {odx: SHAFT2_SPEED_IMPLAUSIBLE, class: SHAFT2_SPEED_IMPLAUSIBLE, debounce_ms: 300, latched: true, warning_lamp: true, status_code: 0x0203}
    - {odx: VEHICLE_SPEED_IMPLAUSIBLE, class: VEHICLE_SPEED_IMPLAUSIBLE, debounce_ms: 300, latched: true, warning_lamp: true, status_code: 0x0204}
    - {odx: CLUTCH1_PRESSURE_LOW, class: CLUTCH1_PRESSURE_LOW, debounce_ms: 250, latched: true, warning_lamp: true, status_code: 0x0301}
    - {odx: CLUTCH2_PRESSURE_LOW, class: CLUTCH2_PRESSURE_LOW, debounce_ms: 250, latched: true, warning_lamp: true, status_code: 0x0302}
    - {odx: CLUTCH1_SLIP, class: CLUTCH1_SLIP, debounce_ms: 300, latched: true, warning_lamp: true, status_code: 0x0303}
    - {odx: CLUTCH2_SLIP, class: CLUTCH2_SLIP, debounce_ms: 300, latched: true, warning_lamp: true, status_code: 0x0304}
    - {odx: LINE_PRESSURE_LOW, class: LINE_PRESSURE_LOW, debounce_ms: 500, latched: true, warning_lamp: true, status_code: 0x0305}
    - {odx: CLUTCH1_OVERTEMP, class: CLUTCH1_OVERTEMP, debounce_ms: 0, status_code: 0x0306}
    - {odx: CLUTCH2_OVERTEMP, class: CLUTCH2_OVERTEMP, debounce_ms: 0, status_code: 0x0307}
    - {odx: SYNC_RAIL1_FAILED, class: SYNC_RAIL1_FAILED, latched: true, warning_lamp: true, status_code: 0x0401}
    - {odx: SYNC_RAIL2_FAILED, class: SYNC_RAIL2_FAILED, latched: true, warning_lamp: true, status_code: 0x0402}
    - {odx: SYNC_RAIL3_FAILED, class: SYNC_RAIL3_FAILED, latched: true, warning_lamp: true, status_code: 0x0403}
    - {odx: SYNC_RAIL4_FAILED, class: SYNC_RAIL4_FAILED, latched: true, warning_lamp: true, status_code: 0x0404}
    - {odx: ENGINE_INTERVENTION_IGNORED, class: ENGINE_INTERVENTION_IGNORED, debounce_ms: 200, latched: true, warning_lamp: true, status_code: 0x0501}
    - {odx: NO_INPUTS_AT_START, class: NO_INPUTS_AT_START, debounce_ms: 1000, warning_lamp: true, status_code: 0x0601}
  dids:
    - {name: software_version, odx: Read_software_version}
    - {name: vehicle_speed, odx: Read_vehicle_speed}
    - {name: engine_speed, odx: Read_engine_speed}
    - {name: gear, odx: Read_gear}
    - {name: clutch_temperatures, odx: Read_clutch_temperatures}
    - {name: clutch_kiss_points, odx: Read_clutch_kiss_points}
    - {name: dtc_count, odx: Read_dtc_count}
    - {name: creep_torque, role: calibration, odx: Read_creep_torque, write_sessions: [0x03]}
