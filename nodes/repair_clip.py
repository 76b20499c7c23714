#!/usr/bin/env python3
"""rosrun surgsync repair_clip.py [--dry-run] <clip>...: finalize clips cut short by a crash.

Removes incomplete frames, renumbers the rest, marks the report cut_short and removes the in-progress
marker; exits 0 when repaired or nothing to do, 1 when a clip could not be repaired, 2 on usage
errors. Logic: surgsync.clip.repair.
"""
import sys

from surgsync.clip.repair import main

if __name__ == "__main__":
    sys.exit(main())
