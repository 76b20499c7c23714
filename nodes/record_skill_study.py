#!/usr/bin/env python3
"""rosrun surgsync record_skill_study.py <data_root> [--users-per-level 4] [--tasks ...]

Records a simulated skill study: every simulated user (operator profiles novice, intermediate,
expert) does every task once on the simulator, recorded by the online recorder; writes each clip's
skill_scores.json and <data_root>/scores.csv. Logic: surgsync.skill.study; docs/skill_assessment.md.
"""
import sys

from surgsync.skill.study import main

if __name__ == "__main__":
    sys.exit(main())
