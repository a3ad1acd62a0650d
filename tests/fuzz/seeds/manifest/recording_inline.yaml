video: frames/%05d.tif
capture_fps: 500
power_log: log.csv
channels: {current: 2}
ambient_C: 22.5
actuator:
  type: unimorph
  offset_mm: 1.2
  beam: {length_mm: 45}
