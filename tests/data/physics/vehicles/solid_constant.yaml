# Constant-thrust solid motor given by thrust and burn time: no Isp to write to 16 digits.
# The flow is propellant / burn time, so burnout falls at exactly 80 s.
name: solid_constant
description: constant-thrust solid motor by thrust and burn time
fixed_mass_kg: 500.0
elements:
  - name: motor
    kind: solid
    engines: 2
    dry_mass_kg: 1500.0
    propellant_mass_kg: 6000.0
    thrust_vac_N: 110000.0
    burn_time_s: 80.0
aerodynamics:
  - name: clean
    reference_area_m2: 1.0
    mach: [0.0]
    axial_coefficient_power_on: [0.0]
