#!/usr/bin/env python3
"""rosrun surgsync sync_report.py <clip or data_root>: synchronization report (surgsync.sync_report)."""
import sys

from surgsync.sync_report import main

if __name__ == "__main__":
    sys.exit(main())
