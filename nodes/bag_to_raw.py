#!/usr/bin/env python3
"""rosrun surgsync bag_to_raw.py <bag>... --out DATA_ROOT [--camera-ns /endoscope] [--arms 'PSM1 PSM2 ECM']

Converts ROS 1 bags into an offline raw log (raw_logger's format) for detached_match.py.
Logic: surgsync.bagimport; usage: docs/bag_import.md.
"""
import sys

from surgsync.bagimport.cli import main

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
