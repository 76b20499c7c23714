image_width: 1920
image_height: 1080
camera_name: right
camera_matrix:
  rows: 3
  cols: 3
  data: [1100.0, 0.0, 960.0, 0.0, 1100.0, 540.0, 0.0, 0.0, 1.0]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.03, 0.01, 0.0, 0.0, 0.0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
projection_matrix:
  rows: 3
  cols: 4
  data: [1100.0, 0.0, 960.0, -5.5, 0.0, 1100.0, 540.0, 0.0, 0.0, 0.0, 1.0, 0.0]
R_stereo:
  rows: 3
  cols: 3
  data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
T_stereo:
  rows: 3
  cols: 1
  data: [-0.005, 0.0, 0.0]
