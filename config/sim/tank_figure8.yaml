# viso sim --preset tank_normal --config config/sim/tank_figure8.yaml --out SEQ
# A figure-eight through the tank centre with faster yaw changes; camera-sonar time offsets.
trajectory:
  pattern: figure8
  period_s: 60
  yaw_amp_deg: 4
camera:
  time_offset_s: 0.004
sonar:
  time_offset_s: -0.012
