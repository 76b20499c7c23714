#!/usr/bin/env python3
"""rosrun surgsync sync_audit.py <clip> [--json FILE] [--correct DATA_ROOT]: residual video-kinematics lag
of every camera from ordinary tool motion, optionally a re-timed copy of the clip (surgsync.audit)."""
import sys

from surgsync.audit.cli import main

if __name__ == "__main__":
    sys.exit(main())
