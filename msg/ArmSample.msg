# One arm's samples in a SyncedFrame, each with its own header stamp (CRTK topic names). A topic
# that is not in the packet (jaw on the ECM, or not recorded) has a zero stamp and empty arrays.
string arm                            # PSM1 | PSM2 | PSM3 | ECM
sensor_msgs/JointState measured_js
geometry_msgs/PoseStamped measured_cp
geometry_msgs/TwistStamped measured_cv
geometry_msgs/PoseStamped local_measured_cp
sensor_msgs/JointState setpoint_js
geometry_msgs/PoseStamped setpoint_cp
sensor_msgs/JointState jaw_measured_js
sensor_msgs/JointState jaw_setpoint_js
float64 measured_frequency_hz         # observed measured_js rate (0: unknown)
