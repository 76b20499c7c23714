#!/usr/bin/env python3
"""rosrun surgsync skill_assessment.py <data_root> [--scores scores.csv] [--task T]
                                       [--resnet-checkpoint resnet101.pth] [--json run.json]

Skill assessment on SurgSync clips (the paper's Table IV): the multi-path model per fold and a
kinematics-only tree baseline, SROCC per fold with mean +- std. Logic: surgsync.skill.run;
docs/skill_assessment.md.
"""
import sys

from surgsync.skill.run import main

if __name__ == "__main__":
    sys.exit(main())
