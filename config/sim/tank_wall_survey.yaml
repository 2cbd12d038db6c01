# viso sim --preset tank_normal --config config/sim/tank_wall_survey.yaml --out SEQ
# Swaying along the south wall at 1.5 m standoff (y = -4.5 m), facing it, changing depth.
trajectory:
  pattern: wall_survey
  size_x_m: 3.0
  size_y_m: 4.5
  period_s: 50
  depth_amp_m: 0.2
camera:
  tilt_down_deg: 10
sonar:
  tilt_down_deg: 5
