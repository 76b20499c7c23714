#!/usr/bin/env python3
"""rosrun surgsync dataset_summary.py <data_root> [--out DIR] [--no-plot]

The paper's Table I for a data root: clips, frames and duration by case type, skill level, task
and user, as text, CSV and a plot. Logic: surgsync.dataset_summary.
"""
import sys

from surgsync.dataset_summary import main

if __name__ == "__main__":
    sys.exit(main())
