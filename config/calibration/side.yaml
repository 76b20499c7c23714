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
  data: [0.34174306308670443, -0.0, 0.9397934234884371, 0.3691857237017749, 0.9196080754026028, -0.1342493540733727, -0.8642416214502248, 0.39283710065919314, 0.3142696805273545]
T_stereo:
  rows: 3
  cols: 1
  data: [-0.09397934234884373, 0.01342493540733727, 0.2231314731744217]
