%YAML:1.0
sensor_type: dvl
comment: "a DVL facing down"
T_BS:
  cols: 4
  rows: 4
  data: [1, 0, 0, 0.05, 0, -1, 0, 0, 0, 0, -1, -0.16, 0, 0, 0, 1]
rate_hz: 15
beam_angle_deg: 22.5
beam_sigma_m_s: 0.01
scale_error: 0.002
range_min_m: 0.05
range_max_m: 50
