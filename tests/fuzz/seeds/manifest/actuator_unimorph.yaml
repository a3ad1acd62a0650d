type: unimorph
holder_height_mm: 0.5
holders_mm: [10, 20, 30, 40, 50]
gravity: true
payload_kg: 0.001
beam:
  length_mm: 50
  profile_mm: [[0, 10, 0.2], [25, 8, 0.15], [50, 6, 0.1]]
sma:
  diameter_mm: 0.1
  prestrain: 0.03
