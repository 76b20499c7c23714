#!/usr/bin/env python3
"""rosrun surgsync validate_clip.py <clip>...: check clips against the raw clip format.

Prints each finding with its code and exits 1 when a clip has errors. Logic: surgsync.clip.validate.
"""
import sys

from surgsync.clip.validate import main

if __name__ == "__main__":
    sys.exit(main())
