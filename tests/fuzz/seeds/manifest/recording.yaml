# recording.yaml
name: unimorph-h0675-step-01
video: slomo_1671234567.mov
power_log: default.dlog
channels: {current: 1, voltages: {tap1: 2}}
sync: {led: auto, log_zero: waveform}
calibration:
  apriltag: {family: tag36h11, id: 0, size_mm: 20.0}
ambient_C: 21
actuator: actuator.yaml
