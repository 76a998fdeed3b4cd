# gto_point_mass.yaml with the fairing dropped the way the sample missions did before
# mission-level events (issue 21): at the end of a phase that ends when the heating falls
# below 1135 W/m^2 (core_with_fairing, holding the attitude the air-lit phase ended with),
# the next phase ending at the core's burnout. Everything else is gto_point_mass.yaml's:
# vehicle, target, guess and the 40 variables (docs/optimization.md, Orbital-element
# targets; tests/validation/test_optimize_gto.py).
name: gto_point_mass_phase_fairing
description: Delta III-class vehicle, Cape Canaveral, direct ascent to GTO by orbital elements; point-mass aero; fairing dropped at a phase end
vehicle: vehicles/gto_point_mass.yaml
payload_mass_kg: 2200.0
launch_site: {altitude_m: 0.0, azimuth_deg: 95.0, latitude_deg: 28.562, longitude_deg: -80.577}
target:
  semi_major_axis_m: 24363500.0
  eccentricity: 0.7306
  inclination_deg: 28.75
  raan_deg: 179.3
  argument_of_perigee_deg: 88.0
placards: {max_dynamic_pressure_Pa: 60000.0, max_fairing_heating_W_m2: 1135.0}
integration: {max_time_s: 1500.0, step_s: 0.5}
phases:
  - name: vertical_rise
    ignite: [core, srm_ground]
    aero: stack
    end: {time_s: 6.0}
    steering: {law: hold}
  - name: ground_lit
    aero: stack
    end: {burnout: srm_ground}
    steering:
      law: attitude_table
      time_s: [0.0, 8.5, 17.0, 25.5, 34.0, 42.5, 51.0, 59.5, 68.0]
      pitch_deg: [90.0, 86.25, 82.5, 78.75, 75.0, 71.25, 67.5, 63.75, 60.0]
  - name: air_lit
    jettison: [srm_ground]
    ignite: [srm_air]
    aero: stack
    end: {burnout: srm_air}
    steering:
      law: attitude_table
      time_s: [0.0, 9.25, 18.5, 27.75, 37.0, 46.25, 55.5, 64.75, 74.0]
      pitch_deg: [60.0, 57.5, 55.0, 52.5, 50.0, 47.5, 45.0, 42.5, 40.0]
  - name: core_with_fairing
    jettison: [srm_air]
    aero: core
    end: {heating_below_W_m2: 1135.0}
    max_duration_s: 200.0
    steering: {law: hold}
  - name: core_alone
    jettison: [fairing]
    aero: core
    end: {burnout: core}
    steering:
      law: attitude_table
      time_s: [0.0, 13.75, 27.5, 41.25, 55.0, 68.75, 82.5, 96.25, 110.0]
      pitch_deg: [40.0, 37.5, 35.0, 32.5, 30.0, 27.5, 25.0, 22.5, 20.0]
  - name: upper_burn
    jettison: [core]
    ignite: [upper]
    aero: core
    end: {insertion: true}
    max_duration_s: 800.0
    steps: 200
    steering:
      law: attitude_table
      time_s: [0.0, 100.0, 200.0, 300.0, 400.0, 500.0, 600.0, 700.0]
      pitch_deg: [20.0, 17.143, 14.286, 11.429, 8.571, 5.714, 2.857, 0.0]
      yaw_deg: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
optimization:
  variables:
    - {lower: -30.0, name: ground_lit_pitch_1, scale: 10.0, target: 'ground_lit.pitch_deg[1]', upper: 90.0}
    - {lower: -30.0, name: ground_lit_pitch_2, scale: 10.0, target: 'ground_lit.pitch_deg[2]', upper: 90.0}
    - {lower: -30.0, name: ground_lit_pitch_3, scale: 10.0, target: 'ground_lit.pitch_deg[3]', upper: 90.0}
    - {lower: -30.0, name: ground_lit_pitch_4, scale: 10.0, target: 'ground_lit.pitch_deg[4]', upper: 90.0}
    - {lower: -30.0, name: ground_lit_pitch_5, scale: 10.0, target: 'ground_lit.pitch_deg[5]', upper: 90.0}
    - {lower: -30.0, name: ground_lit_pitch_6, scale: 10.0, target: 'ground_lit.pitch_deg[6]', upper: 90.0}
    - {lower: -30.0, name: ground_lit_pitch_7, scale: 10.0, target: 'ground_lit.pitch_deg[7]', upper: 90.0}
    - {lower: -30.0, name: ground_lit_pitch_8, scale: 10.0, target: 'ground_lit.pitch_deg[8]', upper: 90.0}
    - {lower: -30.0, name: air_lit_pitch_0, scale: 10.0, target: 'air_lit.pitch_deg[0]', upper: 90.0}
    - {lower: -30.0, name: air_lit_pitch_1, scale: 10.0, target: 'air_lit.pitch_deg[1]', upper: 90.0}
    - {lower: -30.0, name: air_lit_pitch_2, scale: 10.0, target: 'air_lit.pitch_deg[2]', upper: 90.0}
    - {lower: -30.0, name: air_lit_pitch_3, scale: 10.0, target: 'air_lit.pitch_deg[3]', upper: 90.0}
    - {lower: -30.0, name: air_lit_pitch_4, scale: 10.0, target: 'air_lit.pitch_deg[4]', upper: 90.0}
    - {lower: -30.0, name: air_lit_pitch_5, scale: 10.0, target: 'air_lit.pitch_deg[5]', upper: 90.0}
    - {lower: -30.0, name: air_lit_pitch_6, scale: 10.0, target: 'air_lit.pitch_deg[6]', upper: 90.0}
    - {lower: -30.0, name: air_lit_pitch_7, scale: 10.0, target: 'air_lit.pitch_deg[7]', upper: 90.0}
    - {lower: -30.0, name: air_lit_pitch_8, scale: 10.0, target: 'air_lit.pitch_deg[8]', upper: 90.0}
    - {lower: -30.0, name: core_alone_pitch_0, scale: 10.0, target: 'core_alone.pitch_deg[0]', upper: 90.0}
    - {lower: -30.0, name: core_alone_pitch_1, scale: 10.0, target: 'core_alone.pitch_deg[1]', upper: 90.0}
    - {lower: -30.0, name: core_alone_pitch_2, scale: 10.0, target: 'core_alone.pitch_deg[2]', upper: 90.0}
    - {lower: -30.0, name: core_alone_pitch_3, scale: 10.0, target: 'core_alone.pitch_deg[3]', upper: 90.0}
    - {lower: -30.0, name: core_alone_pitch_4, scale: 10.0, target: 'core_alone.pitch_deg[4]', upper: 90.0}
    - {lower: -30.0, name: core_alone_pitch_5, scale: 10.0, target: 'core_alone.pitch_deg[5]', upper: 90.0}
    - {lower: -30.0, name: core_alone_pitch_6, scale: 10.0, target: 'core_alone.pitch_deg[6]', upper: 90.0}
    - {lower: -30.0, name: core_alone_pitch_7, scale: 10.0, target: 'core_alone.pitch_deg[7]', upper: 90.0}
    - {lower: -30.0, name: core_alone_pitch_8, scale: 10.0, target: 'core_alone.pitch_deg[8]', upper: 90.0}
    - {lower: -30.0, name: upper_burn_pitch_0, scale: 10.0, target: 'upper_burn.pitch_deg[0]', upper: 90.0}
    - {lower: -30.0, name: upper_burn_pitch_1, scale: 10.0, target: 'upper_burn.pitch_deg[1]', upper: 90.0}
    - {lower: -30.0, name: upper_burn_pitch_2, scale: 10.0, target: 'upper_burn.pitch_deg[2]', upper: 90.0}
    - {lower: -30.0, name: upper_burn_pitch_3, scale: 10.0, target: 'upper_burn.pitch_deg[3]', upper: 90.0}
    - {lower: -30.0, name: upper_burn_pitch_4, scale: 10.0, target: 'upper_burn.pitch_deg[4]', upper: 90.0}
    - {lower: -30.0, name: upper_burn_pitch_5, scale: 10.0, target: 'upper_burn.pitch_deg[5]', upper: 90.0}
    - {lower: -30.0, name: upper_burn_pitch_6, scale: 10.0, target: 'upper_burn.pitch_deg[6]', upper: 90.0}
    - {lower: -30.0, name: upper_burn_pitch_7, scale: 10.0, target: 'upper_burn.pitch_deg[7]', upper: 90.0}
    - {lower: -20.0, name: upper_burn_yaw_1, scale: 10.0, target: 'upper_burn.yaw_deg[1]', upper: 20.0}
    - {lower: -20.0, name: upper_burn_yaw_3, scale: 10.0, target: 'upper_burn.yaw_deg[3]', upper: 20.0}
    - {lower: -20.0, name: upper_burn_yaw_5, scale: 10.0, target: 'upper_burn.yaw_deg[5]', upper: 20.0}
    - {lower: -20.0, name: upper_burn_yaw_7, scale: 10.0, target: 'upper_burn.yaw_deg[7]', upper: 20.0}
    - {lower: 80.0, name: azimuth, scale: 10.0, target: launch_site.azimuth_deg, upper: 110.0}
  optimizer: {max_iterations: 300, method: SLSQP, tolerance: 1.0e-08}
