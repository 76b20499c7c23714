"""surgsync: time-synchronized multi-modal recording for the dVRK (Python library, no rospy here)."""

__version__ = "0.1.0"
