# The paper's car: VW Golf 2.0 TDI DSG (DQ250), Tamba, CONAT 2010 (shared/seed/).
# Every value is traced: "T1" = paper Table 1, "T2" = Table 2, "paper" = the paper's text,
# "issue" = the project's issue 2, "DQ250" = the public gearbox layout, "assumed" = our choice
# (the paper has no such value; the comment says why this number).
#
# Inertia bookkeeping (no double counting):
#   * rotating_mass_factor (1.02, T1) multiplies the vehicle mass and stands for everything that
#     turns at wheel speed (wheels, tyres, brake discs).  It is applied to the body only.
#   * The engine (0.15 kg m², T1) and the two input shafts are explicit bodies of their own and
#     are NOT inside the factor; through an engaged gear they add J·(ratio)²·efficiency.
#   * driven_wheel_inertia_kgm2 is the small part between gearbox and wheels (output gears,
#     differential, half-shafts) that spins up on its own when the tyres lose grip.
name: paper_dsg                      # the bare name load_vehicle() accepts

vehicle:
  mass_kg: 1316                      # T1 weight
  wheel_radius_m: 0.3                # T1 rolling radius
  drag_coefficient: 0.32             # T1 air resistance coefficient Cx
  frontal_area_m2: 2.22              # T1 maximum cross-sectional area
  air_density_kg_m3: 1.225           # issue: rho (the paper's k = rho·Cx/2)
  rolling_f0: 0.0161                 # T1 f0
  rolling_f1_h_per_km: -1.0002e-5    # T1 f1 [h/km], V in km/h
  rolling_f2_h2_per_km2: 2.9152e-7   # T1 f2 [h²/km²]
  drive_axle_load_coef: 1.0          # T1 drive axle load coefficient
  adhesion: 0.8                      # T1 coefficient of adhesion
  rotating_mass_factor: 1.02         # T1 coefficient of influence of the rotating mass
  gravity_mps2: 9.81                 # paper: gravitational acceleration
  driven_wheel_inertia_kgm2: 0.2     # assumed: differential + half-shafts (wheels are in 1.02)
  driven_axle: front                 # assumed: transverse engine, front-wheel drive (Golf)
  # The paper's sources of error as options (docs/plant-options.md, benchmarks/bench_paper_options.py):
  rolling_model: paper               # paper: f(V) = f0 + f1 V + f2 V² (T1); iso28580: a tyre's coefficient
  rolling_iso_cr_n_per_kn: null      # option (iso28580): the ISO 28580 coefficient at 25 °C, N/kN
  rolling_iso_drum_radius_m: null    # option (iso28580): the test drum's radius (ISO 28580: 1.0 m)
  ambient_temp_c: null               # option: air density (and an ISO coefficient) at this temperature
  cog_height_m: null                 # option: with wheelbase_m, load moves off the front axle as it pulls
  wheelbase_m: null                  # option: (Golf V: 2.578 m)
  # torsional stiffness and damping between final drive and wheels (both half-shafts and the
  # tyres' carcass, at the wheels); e.g. 15000 and 150: a 3.8 Hz shuffle in 1st, 5.7 Hz in 2nd
  halfshaft_stiffness_nm_per_rad: null   # option (docs/plant-options.md): null = rigid, as the paper
  halfshaft_damping_nm_s_per_rad: null   # option: null = no damping

engine:
  inertia_kgm2: 0.15                 # T1 inertia momentum of engine
  idle_rpm: 750                      # T2 first speed row: the governor's set point
  idle_floor_rpm: 700                # T1 idle engine speed: below it the governor gives all
  max_rpm: 5000                      # T1 maximum engine speed: fuel cut
  fuel_cut_hysteresis_rpm: 50        # assumed: fuel resumes 50 rpm below the cut
  stall_rpm: 300                     # assumed: below this the engine stalls (no restart)
  # Drag at zero load (assumed; the paper's map starts at 5 % load): a diesel's motoring torque,
  # T = -(drag_nm + drag_nm_per_krpm·n/1000): -13.75 Nm at 750 rpm, -35 Nm at 5000 rpm.
  # The plant adds it as a 0 % load column, so load 0..5 % blends drag into the T2 5 % column.
  drag_nm: 10.0                      # assumed
  drag_nm_per_krpm: 5.0              # assumed
  torque_lag_s: 0.03                 # assumed: 30 ms first order from target to crank torque
  governor_kp_nm_per_rpm: 0.5        # assumed: idle PI governor, ~30 rad/s crossover
  governor_ki_nm_per_rpm_s: 1.5      # assumed
  coolant_temp_c: 90.0               # assumed: warm engine (not modelled)
  torque_map:                        # T2 engine speed characteristic [Nm]
    speed_rpm: [750, 1000, 1592, 1792, 1993, 2292, 2490, 2686, 2986, 3482, 3980, 4179, 4377, 4577, 5000]  # T2 rows
    load: [0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]      # T2 columns (engine load)
    torque_nm:
      - [10, 20.5, 45, 75, 100, 120, 120, 120, 120, 120, 120]          # 750
      - [20, 30, 60, 90, 120, 140, 170, 170, 170, 170, 170]            # 1000
      - [0, 21.6, 46.2, 77, 120, 149, 195, 243, 263, 295.8, 295.8]     # 1592
      - [0, 19.4, 36, 75, 115, 145, 190, 236, 275, 311, 334.5]         # 1792
      - [0, 10, 31.2, 70, 110, 140, 189, 232, 270, 310.6, 338.8]       # 1993
      - [0, 0, 22, 61, 105, 134, 185, 226, 266, 305, 341.7]            # 2292
      - [0, 0, 20, 59, 100, 128, 180, 224, 259, 301, 339.7]            # 2490
      - [0, 0, 18.8, 50, 98, 125, 179, 223.8, 257, 300, 331.4]         # 2686
      - [0, 0, 9.6, 45, 90, 120, 170, 222, 255, 295, 323.3]            # 2986
      - [0, 0, 0, 30, 80, 109, 160, 210, 248, 286, 308.4]              # 3482
      - [0, 0, 0, 19, 64, 97, 148, 192, 236, 263, 286.9]               # 3980
      - [0, 0, 0, 16, 58, 91, 145, 185, 223.8, 254, 275.3]             # 4179
      - [0, 0, 0, 14, 50, 88, 138.5, 178, 214.5, 243, 251.3]           # 4377
      - [0, 0, 0, 9.5, 42, 80, 132, 175, 209.5, 223.8, 223.8]          # 4577
      - [0, 0, 0, 0, 21.5, 70, 113, 149, 153, 153, 153]                # 5000

clutches:
  torque_gain_nm_per_bar: 60.0       # issue: T_cap = k·max(0, p - p_kiss), ~550 Nm at 10 bar
  kiss_pressure_bar: 0.8             # issue: kiss point
  dead_time_s: 0.010                 # issue: valve + fill dead time
  lag_s: 0.030                       # issue: first-order pressure lag
  line_pressure_bar: 18.0            # issue: nominal line pressure (caps clutch pressure)
  pump_full_speed_rpm: 500           # assumed: engine-driven pump, full pressure from 500 rpm
  drag_nm_per_rad_s: 0.01            # assumed: open wet-clutch drag, ~0.8 Nm at 750 rpm slip
  heat_capacity_j_per_k: 800         # assumed: steel + friction plates of one clutch pack
  cooling_w_per_k: 60                # assumed: cooling-oil flow through the pack

gearbox:
  gear_ratios: [3.462, 2.05, 1.3, 0.902, 0.914, 0.756]   # T1 gear ratio 1/2/3/4/5/6
  reverse_ratio: 3.99                # DQ250 (not in the paper)
  final_drives: [4.059, 4.059, 4.059, 4.059, 3.136, 3.136]  # T1 TP1/TP2; DQ250: 1-4 / 5-6
  reverse_final_drive: 3.136         # DQ250: reverse on the 5-6 output shaft
  efficiency: 0.92                   # T1 main transmission efficiency
  gear_efficiencies: null            # T1 has one value; a list of 6 overrides it per gear
  reverse_efficiency: null           # null: same as efficiency
  shaft1_inertia_kgm2: 0.035         # assumed: odd shaft (clutch 1 disc carrier, gears 1/3/5/R)
  shaft2_inertia_kgm2: 0.030         # assumed: even hollow shaft (clutch 2 disc carrier, 2/4/6)
  shaft_drag_nm_per_rad_s: 0.003     # assumed: bearings + churning, ~0.6 Nm at 2000 rpm

synchronisers:
  fork_speed_mm_per_s: 100           # issue: fork servo speed (neutral to engaged ~80 ms)
  neutral_band_mm: 1.0               # issue: interlock band around neutral
  sync_point_mm: 3.0                 # issue: end of free travel, cone contact
  engaged_mm: 6.0                    # issue: dogs transmit torque beyond this travel
  end_stop_mm: 8.5                   # assumed: mechanical end of travel (targets are +-8 mm)
  sync_speed_threshold_rpm: 30       # issue: blocker releases below this speed difference
  cone_torque_nm: 30                 # issue: cone torque at the input shaft (20-40 Nm)
  dog_release_torque_nm: 40          # assumed: dogs under more load than this cannot come out
  # the force profile (docs/plant-options.md): the cone's torque builds at the first rate once the
  # sleeve touches it and falls at the second ahead of the synchronisation, so neither the cone's
  # grip nor its release is a step in wheel torque (null, null: full torque at once, a step)
  cone_rise_nm_per_s: 400            # assumed: 30 Nm in 75 ms; jerk of a 1st-gear preselection 13 m/s3
  cone_release_nm_per_s: 400         # assumed: the same ramp down

brakes:
  force_per_bar_n: 129.1             # issue: ~1 g at 100 bar (1316 kg · 9.81 / 100 bar)
  pedal_switch_bar: 1.0              # assumed: brake-light switch threshold

thermal:
  initial_oil_temp_c: 80.0           # issue: start at 80 °C oil
  oil_heat_capacity_j_per_k: 12000   # assumed: ~7 l of DSG fluid
  oil_cooler_w_per_k: 150            # assumed: oil-to-coolant heat exchanger
  oil_cooler_reference_c: 80.0       # assumed: the cooler holds the oil near 80 °C

sensors:                             # resolutions match the default DBC signal factors
  speed_rpm: 0.25                    # EngineSpeed, Shaft1/2Speed, OutputSpeed
  wheel_speed_kmh: 0.075             # WheelSpeedFL..RR
  vehicle_speed_kmh: 0.01            # VehicleSpeed
  torque_nm: 0.25                    # EngineTorque*
  pedal_pct: 0.4                     # AcceleratorPedal
  pressure_bar: 0.01                 # Clutch1/2Pressure, LinePressure
  brake_pressure_bar: 0.1            # BrakePressure
  position_mm: 0.01                  # Rail1..4Position
  temperature_c: 0.5                 # OilTemp, Clutch1/2Temp
  coolant_temp_c: 1.0                # CoolantTemp
  accel_mps2: 0.03125                # LongitudinalAccel
  standstill_kmh: 0.1                # assumed: ESP standstill threshold for DrivingDirection
