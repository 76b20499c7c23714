# Right camera of the 320x240 test pair: 5 mm baseline (P[0][3] = -fx * B).
image_width: 320
image_height: 240
camera_name: test_right
camera_matrix: {rows: 3, cols: 3, data: [300.0, 0.0, 160.0, 0.0, 301.0, 120.0, 0.0, 0.0, 1.0]}
distortion_model: plumb_bob
distortion_coefficients: {rows: 1, cols: 5, data: [0.1, -0.05, 0.001, 0.002, 0.0]}
rectification_matrix: {rows: 3, cols: 3, data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]}
projection_matrix: {rows: 3, cols: 4, data: [300.0, 0.0, 160.0, -1.5, 0.0, 301.0, 120.0, 0.0, 0.0, 0.0, 1.0, 0.0]}
R_stereo: {rows: 3, cols: 3, data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]}
T_stereo: {rows: 3, cols: 1, data: [-0.005, 0.0, 0.0]}
