# The reference TCU's description (docs/tcu-description.md): what the library may rely on when it
# judges the built-in reference TCU.  `builtin:reference`; the default for `--tcu reference` and
# `hil tcu`.  tests/description/test_reference_description.py holds every entry to the code:
# the DTC tables of hil/tcu/dtc.py, the DIDs of hil/uds/description.py, the calibration's
# debounce, heal and aging values (hil/tcu/calibrations/paper_dsg.yaml) and the UDS server's
# services, sessions and timing (hil/tcu/uds_server.py).
tcu_description: 1
name: reference
capabilities: [upshift, downshift, kickdown, manual_mode, paddles, reverse, park, creep, launch,
               limp_home, traction_control, engine_intervention, grade_hold]
limp_home: hold_gear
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
  timing: {p2_ms: 50, p2_star_ms: 5000, s3_ms: 5000}
  aging_cycles: 3
  status_availability_mask: 0xFF
  dtc_defaults: {confirmation: immediate}
  dtcs:
    - {number: 0xC10087, class: ENGINE_MSG_LOST, name: U0100-87, debounce_ms: 50, heal_ms: 1000, warning_lamp: true, status_code: 0x0101}
    - {number: 0xD10087, class: ENGINE_TORQUE_MSG_LOST, name: U1100-87, debounce_ms: 50, heal_ms: 1000, status_code: 0x0102}
    - {number: 0xC10387, class: SELECTOR_MSG_LOST, name: U0103-87, debounce_ms: 50, heal_ms: 1000, status_code: 0x0103}
    - {number: 0xC12187, class: WHEEL_SPEED_MSG_LOST, name: U0121-87, debounce_ms: 50, heal_ms: 1000, status_code: 0x0104}
    - {number: 0xC12987, class: BRAKE_MSG_LOST, name: U0129-87, debounce_ms: 50, heal_ms: 1000, status_code: 0x0105}
    - {number: 0xD20087, class: SHAFT_SPEED_MSG_LOST, name: U1200-87, debounce_ms: 50, heal_ms: 1000, warning_lamp: true, status_code: 0x0111}
    - {number: 0xD20187, class: CLUTCH_PRESSURE_MSG_LOST, name: U1201-87, debounce_ms: 50, heal_ms: 1000, status_code: 0x0112}
    - {number: 0xD20287, class: RAIL_POSITION_MSG_LOST, name: U1202-87, debounce_ms: 50, heal_ms: 1000, warning_lamp: true, status_code: 0x0113}
    - {number: 0xD20387, class: TEMPERATURE_MSG_LOST, name: U1203-87, debounce_ms: 50, heal_ms: 1000, status_code: 0x0114}
    - {number: 0x072064, class: OUTPUT_SPEED_IMPLAUSIBLE, name: P0720-64, debounce_ms: 300, latched: true, warning_lamp: true, status_code: 0x0201}
    - {number: 0x071564, class: SHAFT1_SPEED_IMPLAUSIBLE, name: P0715-64, debounce_ms: 300, latched: true, warning_lamp: true, status_code: 0x0202}
    - {number: 0x276564, class: SHAFT2_SPEED_IMPLAUSIBLE, name: P2765-64, debounce_ms: 300, latched: true, warning_lamp: true, status_code: 0x0203}
    - {number: 0x050064, class: VEHICLE_SPEED_IMPLAUSIBLE, name: P0500-64, debounce_ms: 300, latched: true, warning_lamp: true, status_code: 0x0204}
    - {number: 0x074692, class: CLUTCH1_PRESSURE_LOW, name: P0746-92, debounce_ms: 250, latched: true, warning_lamp: true, status_code: 0x0301}
    - {number: 0x077692, class: CLUTCH2_PRESSURE_LOW, name: P0776-92, debounce_ms: 250, latched: true, warning_lamp: true, status_code: 0x0302}
    - {number: 0x081100, class: CLUTCH1_SLIP, name: P0811-00, debounce_ms: 300, latched: true, warning_lamp: true, status_code: 0x0303}
    - {number: 0x181100, class: CLUTCH2_SLIP, name: P1811-00, debounce_ms: 300, latched: true, warning_lamp: true, status_code: 0x0304}
    - {number: 0x086800, class: LINE_PRESSURE_LOW, name: P0868-00, debounce_ms: 500, latched: true, warning_lamp: true, status_code: 0x0305}
    - {number: 0x17414B, class: CLUTCH1_OVERTEMP, name: P1741-4B, debounce_ms: 0, status_code: 0x0306}
    - {number: 0x17424B, class: CLUTCH2_OVERTEMP, name: P1742-4B, debounce_ms: 0, status_code: 0x0307}
    - {number: 0x176192, class: SYNC_RAIL1_FAILED, name: P1761-92, latched: true, warning_lamp: true, status_code: 0x0401}
    - {number: 0x176292, class: SYNC_RAIL2_FAILED, name: P1762-92, latched: true, warning_lamp: true, status_code: 0x0402}
    - {number: 0x176392, class: SYNC_RAIL3_FAILED, name: P1763-92, latched: true, warning_lamp: true, status_code: 0x0403}
    - {number: 0x176492, class: SYNC_RAIL4_FAILED, name: P1764-92, latched: true, warning_lamp: true, status_code: 0x0404}
    - {number: 0xC40100, class: ENGINE_INTERVENTION_IGNORED, name: U0401-00, debounce_ms: 200, latched: true, warning_lamp: true, status_code: 0x0501}
    - {number: 0xC00187, class: NO_INPUTS_AT_START, name: U0001-87, debounce_ms: 1000, warning_lamp: true, status_code: 0x0601}
  dids:
    - name: software_version
      did: 0xF195
      fields: [{name: software_version, type: ascii, length: 16}]
    - name: vehicle_speed
      did: 0x0100
      fields: [{name: vehicle_speed, type: uint16, scale: 0.01, unit: km/h}]
    - name: engine_speed
      did: 0x0101
      fields: [{name: engine_speed, type: uint16, unit: rpm}]
    - name: gear
      did: 0x0102
      fields: [{name: actual, type: uint8}, {name: target, type: uint8}]
    - name: clutch_temperatures
      did: 0x0103
      fields:
        - {name: clutch1, type: int16, scale: 0.1, unit: degC}
        - {name: clutch2, type: int16, scale: 0.1, unit: degC}
    - name: clutch_kiss_points
      did: 0x0104
      fields:
        - {name: clutch1, type: uint16, scale: 0.001, unit: bar}
        - {name: clutch2, type: uint16, scale: 0.001, unit: bar}
    - name: dtc_count
      did: 0x0105
      fields: [{name: dtc_count, type: uint8}]
    - name: creep_torque
      role: calibration
      did: 0x0110
      write_sessions: [0x03]
      fields: [{name: creep_torque, type: uint8, unit: Nm, min: 0, max: 100}]
  snapshots:
    - {record: 0x01, dids: [vehicle_speed, engine_speed, gear, clutch_temperatures]}
