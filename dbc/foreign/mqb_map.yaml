# Signal map of the dct-hil foreign-DBC example: the bench on DBCs it did not design.
#
# Same structure and the same plant quantities as dbc/default_map.yaml, bound to a vehicle bus in
# the style of a VW MQB K-matrix (mqb_vehicle.dbc) and a mechatronic I/O bus in the same house
# style (mqb_mechatronik.dbc): other names and IDs, Motorola byte order, other scalings and
# offsets, a multiplexed message, and VW-style E2E.
#
#   e2e:  profile vw_crc8_h2f (hil/can/profiles_vw.py): byte 0 CRC-8H2F over the payload and the
#         message's magic byte for the frame's counter; counter BZ 0..15.  Counter and CRC
#         signals are found by the name patterns; the data ID (which selects the message's 16
#         magic bytes, VW_DATA_ID_LISTS) is the DBC's E2E_DataID message attribute.
#
# Mech_Messwerte_01 is multiplexed (MX_MW_Seite selects page 0 oil, 1 clutch 1, 2 clutch 2); it
# repeats values of Mech_Temperaturen_01 and Mech_Druecke_01 at a finer resolution, as a
# measurement message would, so the TCU does not depend on it.
version: 1
e2e:
  profile: vw_crc8_h2f
  crc_signal: "{message}_CRC"
  counter_signal: "{message}_BZ"
  data_id_attribute: E2E_DataID
buses:
  vehicle:
    dbc: mqb_vehicle.dbc
    send:
      Motor_20:
        MO_Drehzahl: engine_speed_rpm
        MO_Ist_Moment: engine_torque_nm
        MO_Fahrpedalrohwert: pedal_pct
        MO_Eingriff_aktiv: engine_intervention_active
        MO_Motor_laeuft: engine_running
      Motor_11:
        MO_Moment_Wunsch: engine_torque_demand_nm
        MO_Moment_Max: engine_torque_max_nm
        MO_Schleppmoment: engine_torque_drag_nm
        MO_Kuehlmittel_Temp: coolant_temp_c
      Waehlhebel_04:
        WH_Position: selector_lever
        WH_Tip_Plus: paddle_up
        WH_Tip_Minus: paddle_down
      ESP_19:
        ESP_VL_Radgeschw: wheel_speed_fl_kmh
        ESP_VR_Radgeschw: wheel_speed_fr_kmh
        ESP_HL_Radgeschw: wheel_speed_rl_kmh
        ESP_HR_Radgeschw: wheel_speed_rr_kmh
      ESP_21:
        ESP_Fahrer_bremst: brake_pedal_pressed
        ESP_Fahrtrichtung: driving_direction
        ESP_Bremsdruck: brake_pressure_bar
        ESP_v_Signal: vehicle_speed_kmh
        ESP_Laengsbeschl: longitudinal_accel_mps2
    receive:
      Getriebe_13:
        on_invalid: safe
        signals:
          GE_Eingriff_Art: {input: engine_intervention, safe: 0}
          GE_Moment_Anf: {input: engine_torque_request_nm, safe: 0.0}
      Getriebe_11:
        on_invalid: hold
        signals:
          GE_Gang_Ist: {observe: tcu_gear_actual}
          GE_Gang_Ziel: {observe: tcu_gear_target}
          GE_WH_Status: {observe: tcu_selector}
          GE_Schaltung_aktiv: {observe: tcu_shift_active}
          GE_Notlauf: {observe: tcu_limp_home}
          GE_Zustand: {observe: tcu_state}
          GE_Fehlercode: {observe: tcu_active_dtc}
          GE_Fehleranzahl: {observe: tcu_dtc_count}
      Getriebe_14:
        on_invalid: hold
        signals:
          GE_Anzeige_Gang: {observe: tcu_display_gear}
  plant:
    dbc: mqb_mechatronik.dbc
    send:
      Mech_Drehzahlen_01:
        MX_n_Welle1: shaft1_speed_rpm
        MX_n_Welle2: shaft2_speed_rpm
        MX_n_Abtrieb: output_speed_rpm
      Mech_Druecke_01:
        MX_p_K1: clutch1_pressure_bar
        MX_p_K2: clutch2_pressure_bar
        MX_p_System: line_pressure_bar
      Mech_Schaltstangen_01:
        MX_s_Stange1: rail1_position_mm
        MX_s_Stange2: rail2_position_mm
        MX_s_Stange3: rail3_position_mm
        MX_s_Stange4: rail4_position_mm
      Mech_Temperaturen_01:
        MX_T_Oel: oil_temp_c
        MX_T_K1: clutch1_temp_c
        MX_T_K2: clutch2_temp_c
      Mech_Messwerte_01:
        MX_MW_T_Oel: oil_temp_c
        MX_MW_p_System: line_pressure_bar
        MX_MW_T_K1: clutch1_temp_c
        MX_MW_p_K1: clutch1_pressure_bar
        MX_MW_T_K2: clutch2_temp_c
        MX_MW_p_K2: clutch2_pressure_bar
    receive:
      Mech_Kupplung_Soll_01:
        on_invalid: safe
        signals:
          MX_p_K1_Soll: {input: clutch1_pressure_cmd_bar, safe: 0.0}
          MX_p_K2_Soll: {input: clutch2_pressure_cmd_bar, safe: 0.0}
      Mech_Schaltstangen_Soll_01:
        on_invalid: safe
        signals:
          MX_s_Stange1_Soll: {input: rail1_target_mm, safe: rail1_position_mm}
          MX_s_Stange2_Soll: {input: rail2_target_mm, safe: rail2_position_mm}
          MX_s_Stange3_Soll: {input: rail3_target_mm, safe: rail3_position_mm}
          MX_s_Stange4_Soll: {input: rail4_target_mm, safe: rail4_position_mm}
