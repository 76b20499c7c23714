#!/usr/bin/env python3
"""rosrun surgsync annotate.py <clip>: the annotation GUI (no ROS master needed).

Options and their defaults: config/annotate.yaml; the window: surgsync.annotate.view.
"""
import sys

from surgsync.annotate.view.app import main

if __name__ == "__main__":
    sys.exit(main())
