"""The recorder benchmark behind `make bench` (bench/run.py): scenarios, measurement, analysis, report.

scenarios  the scenario table (bench/scenarios.yaml) and rosbag settings
procstat   CPU time and peak RSS of a process tree from /proc; bytes on disk
metrics    pure computations: recording window, fraction on disk, rates, bag latencies, ratios
rosmsg     header stamps and bgr8 pixels straight from serialized ROS messages (bag scanning)
runner     roscore, simulator, recorders, detached_match as processes (no rospy)
analysis   recorder outputs + publish logs -> result dicts (statistics: surgsync.sync_report)
report     the table, the paper comparison, the target checks
session    a whole run: every scenario, then bench/results/<date>.md and .json
"""
