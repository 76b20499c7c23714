"""Skill assessment on SurgSync clips (the paper's Table IV), with a study the simulator records.

scores    GRS-style ground-truth scores of a simulated operator (from its profile, with noise)
study     records a simulated study (users x profiles x tasks) into a data root, with scores.csv
features  per-frame streams of a clip: kinematics (14-D), gestures (one-hot), visual (ResNet)
folds     four folds stratified by GRS, each user's clips in one fold
model     the multi-path model (PyTorch), its losses and training
baseline  gradient-boosted trees on per-segment motion features
run       the end-to-end run behind ``rosrun surgsync skill_assessment.py``

docs/skill_assessment.md describes the whole; the simulated study proves the pipeline, it is no
clinical claim.
"""
