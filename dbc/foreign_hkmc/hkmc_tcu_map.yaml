# TCU map of the HKMC-style example: the reference TCU's view of hkmc_vehicle.dbc; the plant
# bus is the shipped one (extends).  The cycle times and E2E settings match hkmc_map.yaml (the
# bench checks that at start-up).  Not carried by this matrix, so left out (the TCU runs without
# them, README "Your own DBC"): drag torque, driving direction, display gear and mode, shift
# flag, selector echo.  The brake input group spans two messages: TCS13 and CLU11.
version: 1
extends: builtin:default_tcu_map.yaml
input_groups: {brake: [TCS13, CLU11]}
buses:
  vehicle:
    dbc: hkmc_vehicle.dbc
    e2e: {crc_signal: [CHECKSUM, "{message}_Chksum"], counter_signal: [COUNTER, "{message}_AliveCnt"]}
    messages:
      EMS11: {cycle_ms: 10, e2e: {data_id: 0x316}}
      EMS12: {cycle_ms: 10}
      LVR12: {cycle_ms: 20}
      WHL_SPD11: {cycle_ms: 20, e2e: {data_id: 0x386}}
      TCS13: {cycle_ms: 20, e2e: {data_id: 0x394, crc_signal: CheckSum_TCS13, counter_signal: AliveCounterTCS}}
      CLU11: {cycle_ms: 20, e2e: {counter_signal: CF_Clu_AliveCnt1}}
      TCU11: {cycle_ms: 10, e2e: {data_id: 0x111}}
      TCU12: {cycle_ms: 20, e2e: {data_id: 0x112}}
    receive:
      EMS11: {N: engine_speed_rpm, TQI_ACOR: engine_torque_nm, PV_AV_CAN: pedal_pct,
              F_TQ_INTV: engine_intervention_active, ENG_RUN: engine_running}
      EMS12: {TQ_STND: engine_torque_demand_nm, TQ_MAX: engine_torque_max_nm, TEMP_ENG: coolant_temp_c}
      LVR12: {CF_Lvr_Gear: selector_lever, CF_Lvr_PaddleUp: paddle_up, CF_Lvr_PaddleDn: paddle_down}
      WHL_SPD11: {WHL_SPD_FL: wheel_speed_fl_kmh, WHL_SPD_FR: wheel_speed_fr_kmh,
                  WHL_SPD_RL: wheel_speed_rl_kmh, WHL_SPD_RR: wheel_speed_rr_kmh}
      TCS13: {DriverBraking: brake_pedal_pressed, BrakePres: brake_pressure_bar,
              LONG_ACCEL: longitudinal_accel_mps2}
      CLU11: {CF_Clu_Vanz: vehicle_speed_kmh}
    send:
      TCU11: {TQ_INTV_TYPE: engine_intervention, TQ_INTV_VAL: engine_torque_request_nm}
      TCU12: {CUR_GR: gear_actual, TAR_GR: gear_target, TCU_STAT: {field: tcu_state, values: {Init: Initialising}},
              F_LIMP: limp_home, DTC_CODE: active_dtc, DTC_CNT: dtc_count}
