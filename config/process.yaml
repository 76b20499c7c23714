# surgsync post-collection toolbox: `process.py <clip>` (python3 -m surgsync.process).
# Every stage parameter with its default; a --config file overrides any subset of these keys.
# Outputs go to <clip>/preprocess/<stage>/; the raw clip files are never modified.

stages: [rectify, reproject, depth, flow, quality]  # stages run when --stages is not given (resize too: add it)
workers: 2                   # frame worker processes; 1 runs every frame in the calling process
max_tasks_per_worker: 200    # a worker process is replaced after this many frames (bounds memory)
progress: true               # one tqdm progress bar per stage (on stderr)

rectify:
  alpha: 0.0                 # stereoRectify free scaling: 0 keeps only valid pixels, 1 keeps all
  target_size: null          # [width, height] of the rectified images; null keeps the calibrated size
  interpolation: linear      # remap interpolation: nearest | linear | cubic | area | lanczos4
  png_compression: 1         # PNG compression level of the rectified images (0-9)

resize:                      # any camera (mono clips, the side camera), independent of rectification
  cameras: null              # cameras resized: some of [left, right, side]; null: every camera the clip has
  scale: 0.5                 # size factor of each camera's own size, used when target_size is null
  target_size: null          # [width, height] for every resized camera; null: scale
  interpolation: area        # cv2.resize interpolation: nearest | linear | cubic | area | lanczos4
  png_compression: 1         # PNG compression level of the resized images (0-9)

reproject:
  arms: [PSM1, PSM2]         # PSMs projected; each needs <ARM>-registration-*.json in hand_eye_calibration/
  cameras: [left, right]     # cameras the point is projected into
  image_space: rectified     # rectified: P1/P2 of the rectify stage, heatmap times the rectified grey image
                             #   (the paper); raw: the clip's calibrated cameras with distortion;
                             #   resized: the resize stage's scaled cameras and images
  pose_topic: local_measured_cp  # kinematic pose of the tool in the PSM base frame (or measured_cp)
  point: yaw_link            # yaw_link: the tool-yaw link point of the arm's tool type (the paper's; the
                             #   wrist-yaw joint origin, docs/toolbox.md); tip: pose origin + tip_offset_m
  tool_types: null           # per arm, the dVRK tool definition name (SURGSYNC_SIM: the simulator's tool);
                             #   an arm not set here (null: none) takes the clip's meta_data.json tool_types
                             #   entry (simulator clips: SURGSYNC_SIM), else default_tool_type
  default_tool_type: LARGE_NEEDLE_DRIVER_400006  # arms that neither tool_types nor the clip name
  tip_offset_m: [0.0, 0.0, 0.0]  # with point: tip, the projected point in the reported tool frame
  sigma_px: [10.0, 10.0]     # heatmap sigma_x, sigma_y in pixels: G = exp(-(dx^2/sx^2 + dy^2/sy^2))
  min_depth_m: 0.001         # a tip nearer than this along the optical axis is flagged behind the camera
  ecm_motion: none           # none: registration holds for the whole clip; relative: it was taken at the
                             #   ECM pose ecm_reference and the camera moves with the ECM tip
  ecm_pose_topic: local_measured_cp  # ECM kinematic pose used when ecm_motion is relative
  ecm_reference: first_frame # first_frame or a 4x4 ECM pose (the pose_topic frame) at registration time
  ecm_tip_T_camera: null     # 4x4 pose of the left camera in the ECM tip frame; null is identity
  save_heatmap: true         # heatmap/<i>.png (8-bit, 255 = 1.0)
  save_attention: true       # attention/<i>.png: heatmap times the grey image

depth:
  backend: sgbm              # sgbm (OpenCV StereoSGBM, no weights) | foundation_stereo (the paper's model:
                             #   the user's checkout and checkpoint, needs torch) | learned (any model, factory)
  save_visualization: true   # vis/<i>.png colour map of the depth (invalid = black)
  visualization_range_m: null  # [near, far] of the colour map; null: 2nd-98th percentile per frame
  sgbm:
    min_disparity: 0
    num_disparities: 64      # search range in pixels, a multiple of 16
    block_size: 5            # odd matching window size
    uniqueness_ratio: 10
    speckle_window_size: 100
    speckle_range: 2
    disp12_max_diff: 1
    mode: sgbm               # sgbm | hh | sgbm_3way
  foundation_stereo:         # NVlabs/FoundationStereo through its own code (docs/toolbox.md, step by step)
    checkout: null           # folder of the user's clone of github.com/NVlabs/FoundationStereo
    checkpoint: null         # its weights, e.g. <checkout>/pretrained_models/23-51-11/model_best_bp2.pth
                             #   (the cfg.yaml of that folder is read too)
    device: cpu              # cpu | cuda (cuda runs mixed precision as the repository's demo)
    valid_iters: 32          # disparity refinement iterations (the demo's --valid_iters)
    hierarchical: false      # run_hierachical: coarse pass first, for images over about 1K (the demo's --hiera)
    small_ratio: 0.5         # scale of the coarse pass of hierarchical inference
  learned:
    factory: null            # "module:function" building the model: function(checkpoint, device) returns
                             #   a callable (left_bgr, right_bgr) -> disparity in pixels (float array)
    checkpoint: null         # local weights file of that model (none is shipped with surgsync)
    device: cpu

flow:
  backend: dis               # dis (OpenCV DIS) | raft (torchvision RAFT, needs torch and a local weights file)
  cameras: [left]            # flow between consecutive frames of each of these cameras
  dis_preset: medium         # ultrafast | fast | medium
  min_magnitude_px: 0.5      # magnitude-aware filter: flow shorter than this is set to zero; 0 disables
  save_visualization: true   # vis/<i>.png HSV colour coding (hue = direction, value = magnitude)
  visualization_max_px: null # magnitude shown at full brightness; null: per-frame maximum
  raft:
    model: large             # small | large: torchvision raft_small / raft_large (the weights must match)
    weights: null            # local state dict file (.pth) of that model, e.g. torchvision's Raft_Large_Weights
    iterations: 12
    device: cpu

quality:
  cameras: [left, right]     # Laplacian-variance sharpness per frame of these cameras
