# TCU signal map of the dct-hil default configuration: the reference TCU's view of the buses.
#
# Ties the controller's inputs and outputs (field names of hil.tcu.values.TcuInputs and
# TcuOutputs) to MESSAGE.SIGNAL names of the DBCs on the two buses, so the same TCU works with a
# foreign DBC by swapping this file.  Checked against the DBCs when the TCU starts.
#
#   receive:  MESSAGE: {SIGNAL: input_field}    frames the TCU reads (supervised: timeout,
#                                                counter, CRC; an invalid message makes its
#                                                input group invalid)
#   send:     MESSAGE: {SIGNAL: output_field}   frames the TCU sends at their GenMsgCycleTime
#   e2e:      how protected messages are recognised (as in the bench's signal map)
#   diagnostics: where the TCU serves UDS (optional; default: bus vehicle, request 0x7E1,
#             response 0x7E9, functional 0x7DF, frames padded to 8 bytes; 'none': no UDS)
version: 1
e2e:
  profile: crc8_sae_j1850
  crc_signal: "{message}_CRC"
  counter_signal: "{message}_Counter"
  data_id_attribute: DataID
buses:
  vehicle:
    receive:
      ENG_1:
        EngineSpeed: engine_speed_rpm
        EngineTorqueActual: engine_torque_nm
        AcceleratorPedal: pedal_pct
        EngineInterventionActive: engine_intervention_active
        EngineRunning: engine_running
      ENG_2:
        EngineTorqueDemand: engine_torque_demand_nm
        EngineTorqueMax: engine_torque_max_nm
        EngineTorqueDrag: engine_torque_drag_nm
        CoolantTemp: coolant_temp_c
      SELECTOR:
        SelectorLever: selector_lever
        PaddleUp: paddle_up
        PaddleDown: paddle_down
      ESP_WHEELS:
        WheelSpeedFL: wheel_speed_fl_kmh
        WheelSpeedFR: wheel_speed_fr_kmh
        WheelSpeedRL: wheel_speed_rl_kmh
        WheelSpeedRR: wheel_speed_rr_kmh
      ESP_BRAKE:
        BrakePedalPressed: brake_pedal_pressed
        DrivingDirection: driving_direction
        BrakePressure: brake_pressure_bar
        VehicleSpeed: vehicle_speed_kmh
        LongitudinalAccel: longitudinal_accel_mps2
      IGNITION:                     # optional: without it the TCU's operation cycle starts
        Terminal15: ignition        # at power-up (see hil/tcu/node.py)
    send:
      TCU_ENG_REQ:
        InterventionType: engine_intervention
        TorqueRequest: engine_torque_request_nm
      TCU_STATUS:
        GearActual: gear_actual
        GearTarget: gear_target
        SelectorActual: selector_actual
        ShiftActive: shift_active
        LimpHome: limp_home
        TcuState: tcu_state
        ActiveDtc: active_dtc
        DtcCount: dtc_count
      TCU_DISPLAY:
        DisplayGear: display_gear
        DisplayMode: display_mode
  plant:
    receive:
      MECH_SPEEDS:
        Shaft1Speed: shaft1_speed_rpm
        Shaft2Speed: shaft2_speed_rpm
        OutputSpeed: output_speed_rpm
      MECH_CLUTCH:
        Clutch1Pressure: clutch1_pressure_bar
        Clutch2Pressure: clutch2_pressure_bar
        LinePressure: line_pressure_bar
      MECH_RAILS:
        Rail1Position: rail1_position_mm
        Rail2Position: rail2_position_mm
        Rail3Position: rail3_position_mm
        Rail4Position: rail4_position_mm
      MECH_TEMPS:
        OilTemp: oil_temp_c
        Clutch1Temp: clutch1_temp_c
        Clutch2Temp: clutch2_temp_c
    send:
      TCU_CLUTCH_CMD:
        Clutch1PressureCmd: clutch1_pressure_cmd_bar
        Clutch2PressureCmd: clutch2_pressure_cmd_bar
      TCU_RAIL_CMD:
        Rail1Target: rail1_target_mm
        Rail2Target: rail2_target_mm
        Rail3Target: rail3_target_mm
        Rail4Target: rail4_target_mm
