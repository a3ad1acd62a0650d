# actuator.yaml (linear)
type: linear
wire_length_mm: 272
bias_mass_kg: 0.057
sma: {diameter_mm: 0.1, C_A_MPa_per_C: 7.0}
