# Unpowered point mass with point-mass aerodynamics (drag against the air-relative velocity,
# lift normal to it in the plane of body axis and velocity): constant coefficients.
name: glider
description: point-mass drag and lift test vehicle
fixed_mass_kg: 500.0
aerodynamics:
  - name: glider
    reference_area_m2: 0.8
    mach: [0.0]
    drag_coefficient: [0.6]
    lift_coefficient_slope_per_rad: [2.0]
