# Heavy-lift ascent from Cape Canaveral to a 185 km circular parking orbit, flying the
# phase sequence of Luke's paper (../shared/seed/, DESIGN.md 2.3) through a stressing
# winter design wind (a synthetic shape; its dispersions fly measured winds: below). The
# steering values were hand-tuned (see docs/sample_vehicles.md); `launchtool optimize`
# shapes them properly.
name: heavy_185km
description: Titan IV-class vehicle, CCAFS LC-40 class site, due east, 185 km circular
vehicle: vehicles/heavy_titan4_class.yaml
wind: ../winds/design_cape_winter_95.csv   # SYNTHETIC stressing design shape, not measured (winds/README.md)
payload_mass_kg: 17700.0
launch_site:
  latitude_deg: 28.562       # Cape Canaveral, LC-40 class
  longitude_deg: -80.577
  altitude_m: 0.0
  azimuth_deg: 90.0
target:
  altitude_m: 185000.0
  flight_path_angle_deg: 0.0   # circular: cut off at local circular speed, gamma = 0
  tolerances: {altitude_m: 1000.0, flight_path_angle_deg: 0.05}
placards:
  max_dynamic_pressure_Pa: 40000.0
  max_q_alpha_Pa_rad: 1745.0       # 100 kPa deg (docs/sample_vehicles.md)
  max_fairing_heating_W_m2: 1135.0
integration:
  step_s: 0.5
  max_time_s: 1200.0
phases:
  - name: vertical_rise
    closed_loop: true          # first-stage flight: rotational model in enhanced/6dof
    ignite: [srm]
    aero: stack
    end: {time_s: 5.0}
    steering: {law: hold}
  - name: roll_program          # roll to the flight azimuth: no effect on a point mass
    closed_loop: true
    aero: stack
    end: {time_s: 10.0}
    steering: {law: hold}
  - name: pitch_over
    closed_loop: true
    aero: stack
    end: {time_s: 20.0}
    steering: {law: pitch_over, rate_deg_s: 3.0}
  - name: alpha_ramp
    closed_loop: true
    aero: stack
    end: {time_s: 25.0}
    steering: {law: alpha_ramp}
  - name: load_relief
    closed_loop: true
    aero: stack
    end: {time_s: 90.0}
    steering: {law: zero_alpha}
  - name: srm_late_burn
    closed_loop: true
    aero: stack
    end: {time_s: 128.0}
    steering: {law: pitch_rate, rate_deg_s: -0.3262}
  - name: core1_ignition        # core stage 1 is air-lit while the SRMs tail off
    closed_loop: true
    ignite: [core1]
    aero: stack
    end: {burnout: srm}
    steering: {law: pitch_rate, rate_deg_s: -0.3262}
  - name: core1_with_fairing
    jettison: [srm]
    aero: core
    # The fairing goes by its own event (events: below) wherever the flight is. This phase
    # ends there too, or at core-stage burnout when the heating falls later (in some
    # winds): then core1_burn lasts no time and the fairing rides into the core2 burn.
    end: {first_of: [{heating_below_W_m2: 1135.0}, {burnout: core1}]}
    max_duration_s: 200.0
    steering: {law: pitch_rate, rate_deg_s: -0.3262}
  - name: core1_burn
    aero: core
    end: {burnout: core1}
    steps: 60              # vacuum-like flight: 2.7 s steps change the margin < 1 g
    steering: {law: pitch_rate, rate_deg_s: -0.3262}
  - name: core2_burn
    jettison: [core1]
    ignite: [core2]
    aero: core
    end: {insertion: true}
    max_duration_s: 400.0
    steps: 60              # 3.5 s steps: the margin is converged to < 1 g (step halving)
    steering: {law: pitch_rate, rate_deg_s: 0.1839}
events:
  # The fairing is dropped when the free-molecular heating falls below its limit, whatever
  # stage is burning then (docs/physics_3dof.md, Events).
  - name: fairing_jettison
    when: {heating_below_W_m2: 1135.0}
    jettison: [fairing]
optimization:
  variables:
    # The kick may be as small as 5 deg: the day's design lofts a weak-wind day's first
    # stage this way to hold max q (docs/flight_day.md); the plan's optimum is interior.
    - {name: x1_pitch_over_rate, target: pitch_over.rate_deg_s, lower: 0.5, upper: 5.0}
    - {name: srm_late_pitch_rate, target: srm_late_burn.rate_deg_s, lower: -1.5, upper: 0.5, scale: 0.1}
    - {name: core1_ignition_pitch_rate, target: core1_ignition.rate_deg_s, lower: -1.5, upper: 0.5, scale: 0.1}
    - {name: core1_fairing_pitch_rate, target: core1_with_fairing.rate_deg_s, lower: -1.5, upper: 0.5, scale: 0.1}
    - {name: core1_pitch_rate, target: core1_burn.rate_deg_s, lower: -1.5, upper: 0.5, scale: 0.1}
    - {name: core2_pitch_rate, target: core2_burn.rate_deg_s, lower: -1.5, upper: 1.0, scale: 0.1}
  optimizer: {method: SLSQP, max_iterations: 300}
# Monte Carlo dispersions (`launchtool dispersions`): 3-sigma levels of the kind published
# for large solid and liquid vehicles (sources and reasoning in docs/dispersions.md).
dispersions:
  samples: 2000
  seed: 0
  # Measured winds: each sample flies one draw of the January model of the Cape's 2019
  # Range Reference Atmosphere (winds/cape_canaveral/README.md), from its own seed.
  wind: {model: ../winds/cape_canaveral/cape_canaveral_rra2019.h5, month: 1}
  # The plan is optimised in January's mean wind (the mission's own wind above is a
  # synthetic stressing design profile, kept for placard checks, far from most draws).
  plan_wind: {model: ../winds/cape_canaveral/cape_canaveral_rra2019.h5, month: 1, profile: mean}
  # The flight-day procedure (the default procedure when this block is present; see
  # docs/flight_day.md): each sample's first stage is re-designed in its measured wind
  # (the draw above), q-alpha held at 0.9 of its limit for the wind change until launch.
  # Max q is held at its limit: the plan sits on it, and a wind change moves the
  # air-relative speed, which sets q, by a few per cent at most. A go day then flies in
  # the measured wind plus a change drawn over the lead time.
  flight_day:
    placard_fraction: 0.9
    placard_fractions: {max_dynamic_pressure_Pa: 1.0}
    lead_time_h: 4.0
    change_model: ../winds/cape_canaveral_change/cape_canaveral_wind_change.h5
  entries:
    - {target: elements.srm.thrust_scale, name: srm_thrust, perturbation: multiplicative, three_sigma: 0.01}
    - {target: elements.srm.isp_scale, name: srm_isp, perturbation: multiplicative, three_sigma: 0.005}
    - {target: elements.srm.propellant_mass_kg, name: srm_load, perturbation: multiplicative, three_sigma: 0.005}
    - {target: elements.srm.dry_mass_kg, name: srm_dry, perturbation: multiplicative, three_sigma: 0.01}
    - {target: elements.core1.thrust_scale, name: core1_thrust, perturbation: multiplicative, three_sigma: 0.01}
    - {target: elements.core1.flow_scale, name: core1_flow, perturbation: multiplicative, three_sigma: 0.01}
    - {target: elements.core1.propellant_mass_kg, name: core1_load, perturbation: multiplicative, three_sigma: 0.005}
    - {target: elements.core1.dry_mass_kg, name: core1_dry, perturbation: multiplicative, three_sigma: 0.01}
    - {target: elements.core2.thrust_scale, name: core2_thrust, perturbation: multiplicative, three_sigma: 0.01}
    - {target: elements.core2.isp_scale, name: core2_isp, perturbation: multiplicative, three_sigma: 0.003}
    - {target: elements.core2.propellant_mass_kg, name: core2_load, perturbation: multiplicative, three_sigma: 0.005}
    - {target: elements.core2.dry_mass_kg, name: core2_dry, perturbation: multiplicative, three_sigma: 0.01}
    - {target: payload_mass_kg, name: payload, perturbation: additive, three_sigma: 50.0}
    - {target: aero.stack.axial_scale, name: stack_axial, perturbation: multiplicative, three_sigma: 0.10}
    - {target: aero.stack.normal_scale, name: stack_normal, perturbation: multiplicative, three_sigma: 0.10}
    - {target: aero.core.axial_scale, name: core_axial, perturbation: multiplicative, three_sigma: 0.10}
    - target: atmosphere.density_scale
      name: density
      perturbation: multiplicative
      three_sigma: 0.05           # at the weight-1 altitudes
      profile: {altitude_m: [0.0, 10000.0, 30000.0, 60000.0], weight: [0.6, 0.4, 1.0, 2.0]}
    - {target: launch_site.azimuth_deg, name: azimuth, perturbation: additive, distribution: uniform, lower: -0.05, upper: 0.05}
  correlations:
    # One engine's thrust and flow move together (a mixture-ratio or chamber-pressure
    # shift changes both); Isp = thrust / flow varies less than either.
    - entries: [core1_thrust, core1_flow]
      matrix: [[1.0, 0.8], [0.8, 1.0]]
