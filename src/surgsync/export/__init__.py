"""Export clips to other tools' formats: LeRobot dataset v3.0 (export_lerobot.py).

    from surgsync.export.lerobot import export_lerobot
    export_lerobot(["/data/online_lab"], "/data/lerobot_lab")
"""
