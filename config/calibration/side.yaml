image_width: 1920
image_height: 1080
camera_name: side
camera_matrix:
  rows: 3
  cols: 3
  data: [1300.0, 0.0, 960.0, 0.0, 1300.0, 540.0, 0.0, 0.0, 1.0]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [0.0, 0.0, 0.0, 0.0, 0.0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
projection_matrix:
  rows: 3
  cols: 4
  data: [1300.0, 0.0, 960.0, 0.0, 0.0, 1300.0, 540.0, 0.0, 0.0, 0.0, 1.0, 0.0]
R_stereo:
  rows: 3
  cols: 3
  data: [0.8320502943378436, -0.0, 0.5547001962252291, 0.22499533095588403, 0.9140435320082788, -0.337492996433826, -0.5070201265633938, 0.405616101250715, 0.7605301898450907]
T_stereo:
  rows: 3
  cols: 1
  data: [-0.05547001962252291, 0.0337492996433826, 0.12117781024865112]
