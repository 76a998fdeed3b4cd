# The Delta III-class launcher of gto_body_axis.yaml in the point-mass aerodynamic form:
# the same elements; drag C_D = C_A, lift slope C_L_alpha = C_N_alpha - C_A, the
# small-angle conversion of the body-axis coefficients (lift = N cos(alpha) - A sin(alpha),
# drag = A cos(alpha) + N sin(alpha)). The two forms then differ at second order in the
# angle of attack only: the point-mass drag lacks the C_N_alpha alpha^2 of the body-axis one.
name: gto_point_mass
description: Core + 6 ground-lit and 3 air-lit strap-ons, cryogenic upper stage; point mass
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
    drag_coefficient:            [0.60, 0.64, 0.82, 1.15, 1.18, 1.05, 0.90, 0.73, 0.64, 0.53, 0.47]
    lift_coefficient_slope_per_rad: [4.40, 4.46, 5.18, 7.05, 7.42, 6.95, 6.30, 5.47, 5.16, 5.07, 5.13]
  - name: core
    reference_area_m2: 4.676
    reference_length_m: 2.44
    mach:                        [0.0,  0.6,  0.9,  1.1,  1.3,  1.6,  2.0,  3.0,  4.0,  6.0,  10.0]
    drag_coefficient:            [0.30, 0.32, 0.42, 0.58, 0.58, 0.52, 0.45, 0.36, 0.32, 0.27, 0.25]
    lift_coefficient_slope_per_rad: [2.20, 2.28, 2.78, 3.92, 4.02, 3.68, 3.35, 2.84, 2.68, 2.73, 2.75]
