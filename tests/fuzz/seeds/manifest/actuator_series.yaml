type: series
offset_mm: 0.8
wiring: per_segment
segments: [{length_mm: 50, offset_mm: 1.0, side: +1}, {length_mm: 30, side: -1}]
beam: {width_mm: 10, thickness_mm: 0.1}
