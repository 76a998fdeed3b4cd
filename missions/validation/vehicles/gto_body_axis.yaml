# Delta III-class launcher for the geostationary-transfer optimisation check (estimates of
# the class, round numbers; docs/optimization.md, Orbital-element targets): a kerosene core
# with nine strap-on solids, six lit on the ground and three in the air when the first six
# burn out, and a hydrogen upper stage. Body-axis aerodynamics; gto_point_mass.yaml is the
# same vehicle in the point-mass form.
name: gto_body_axis
description: Core + 6 ground-lit and 3 air-lit strap-ons, cryogenic upper stage; body axes
elements:
  - name: core
    kind: liquid
    engines: 1                      # RS-27A class
    dry_mass_kg: 10000.0
    propellant_mass_kg: 95000.0
    thrust_vac_N: 1.085e6
    isp_vac_s: 302.0
    nozzle_exit_area_m2: 1.1
  - name: srm_ground                # six motors lit at liftoff, burning together
    kind: solid
    engines: 6
    dry_mass_kg: 12000.0            # 2 t per motor (estimate)
    propellant_mass_kg: 101400.0    # 16.9 t per motor
    thrust_vac_N: 6.2e5             # per motor
    isp_vac_s: 279.0
    nozzle_exit_area_m2: 0.8
  - name: srm_air                   # three motors lit at the ground group's burnout
    kind: solid
    engines: 3
    dry_mass_kg: 6000.0
    propellant_mass_kg: 50700.0
    thrust_vac_N: 6.4e5             # per motor: a longer, vacuum-optimised nozzle
    isp_vac_s: 285.0
    nozzle_exit_area_m2: 1.2
  - name: upper
    kind: liquid
    engines: 1                      # RL10B-2 class
    dry_mass_kg: 2500.0
    propellant_mass_kg: 16800.0
    thrust_vac_N: 1.10e5
    isp_vac_s: 462.0
    nozzle_exit_area_m2: 3.6
jettison_items:
  - name: fairing
    mass_kg: 2200.0
aerodynamics:
  # Core and strap-ons on the core's reference area (2.44 m diameter).
  - name: stack
    reference_area_m2: 4.676
    reference_length_m: 2.44
    mach:                        [0.0,  0.6,  0.9,  1.1,  1.3,  1.6,  2.0,  3.0,  4.0,  6.0,  10.0]
    axial_coefficient_power_on:  [0.60, 0.64, 0.82, 1.15, 1.18, 1.05, 0.90, 0.73, 0.64, 0.53, 0.47]
    normal_force_slope_per_rad:  [5.0,  5.1,  6.0,  8.2,  8.6,  8.0,  7.2,  6.2,  5.8,  5.6,  5.6]
  - name: core
    reference_area_m2: 4.676
    reference_length_m: 2.44
    mach:                        [0.0,  0.6,  0.9,  1.1,  1.3,  1.6,  2.0,  3.0,  4.0,  6.0,  10.0]
    axial_coefficient_power_on:  [0.30, 0.32, 0.42, 0.58, 0.58, 0.52, 0.45, 0.36, 0.32, 0.27, 0.25]
    normal_force_slope_per_rad:  [2.5,  2.6,  3.2,  4.5,  4.6,  4.2,  3.8,  3.2,  3.0,  3.0,  3.0]
