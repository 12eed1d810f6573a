# Signal map of the HKMC-style example: the bench on a vehicle bus in a Hyundai/Kia-like house
# style (hkmc_vehicle.dbc, loaded unmodified) and the shipped mechatronic bus.
#
# What the DBC lacks or says differently, said here:
#   - no GenMsgCycleTime attributes: cycle_ms per message;
#   - E2E: CRC-8 SAE J1850 in the LAST byte, data id given per message (the DBC has no DataID
#     attribute); counters and checksums under several names (bus patterns, and per message
#     where a name does not follow them); EMS12, LVR12 and CLU11 carry a counter only;
#   - the selector's value table has other codes (D = 5, N = 6, R = 7): bound by name;
#   - TEMP_ENG is in "deg": unit: degC says what it means; TQ_FRIC has no start value: constant.
# The plant bus is inherited from the shipped map (extends).
version: 1
extends: builtin:default_map.yaml
buses:
  vehicle:
    dbc: hkmc_vehicle.dbc
    e2e: {crc_signal: [CHECKSUM, "{message}_Chksum"], counter_signal: [COUNTER, "{message}_AliveCnt"]}
    send:
      EMS11:
        cycle_ms: 10
        e2e: {data_id: 0x316}
        signals: {N: engine_speed_rpm, TQI_ACOR: engine_torque_nm, PV_AV_CAN: pedal_pct,
                  F_TQ_INTV: engine_intervention_active, ENG_RUN: engine_running}
      EMS12:
        cycle_ms: 10
        signals: {TQ_STND: engine_torque_demand_nm, TQ_MAX: engine_torque_max_nm,
                  TQ_FRIC: {constant: 0}, TEMP_ENG: {quantity: coolant_temp_c, unit: degC}}
      LVR12:
        cycle_ms: 20
        signals: {CF_Lvr_Gear: selector_lever, CF_Lvr_PaddleUp: paddle_up, CF_Lvr_PaddleDn: paddle_down}
      WHL_SPD11:
        cycle_ms: 20
        e2e: {data_id: 0x386}
        signals: {WHL_SPD_FL: wheel_speed_fl_kmh, WHL_SPD_FR: wheel_speed_fr_kmh,
                  WHL_SPD_RL: wheel_speed_rl_kmh, WHL_SPD_RR: wheel_speed_rr_kmh}
      TCS13:
        cycle_ms: 20
        e2e: {data_id: 0x394, crc_signal: CheckSum_TCS13, counter_signal: AliveCounterTCS}
        signals: {DriverBraking: brake_pedal_pressed, BrakePres: brake_pressure_bar,
                  LONG_ACCEL: longitudinal_accel_mps2}
      CLU11:
        cycle_ms: 20
        e2e: {counter_signal: CF_Clu_AliveCnt1}
        signals: {CF_Clu_Vanz: vehicle_speed_kmh}
    receive:
      TCU11:
        cycle_ms: 10
        e2e: {data_id: 0x111}
        on_invalid: safe
        signals:
          TQ_INTV_TYPE: {input: engine_intervention, safe: 0}
          TQ_INTV_VAL: {input: engine_torque_request_nm, safe: 0.0}
      TCU12:
        cycle_ms: 20
        e2e: {data_id: 0x112}
        on_invalid: hold
        signals:
          CUR_GR: {observe: tcu_gear_actual}
          TAR_GR: {observe: tcu_gear_target}
          TCU_STAT: {observe: tcu_state, values: {Init: Initialising}}
          F_LIMP: {observe: tcu_limp_home}
          DTC_CODE: {observe: tcu_active_dtc}
          DTC_CNT: {observe: tcu_dtc_count}
