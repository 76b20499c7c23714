#!/usr/bin/env python3
"""Contact-sensor accuracy of a clip: the sensor's labels against the corrected ones, per PSM.

  contact_accuracy.py CLIP                      corrected clip: sensor labels from the GUI's backup
                                                annotation/contact_detection_sensor/
  contact_accuracy.py CLIP --corrected COPY     sensor clip and a corrected copy of it
Logic: surgsync.contact_accuracy.
"""
import argparse
import json
import sys

from surgsync import contact_accuracy
from surgsync.clip.errors import ClipError
from surgsync.clip.schema import CONTACT_ARMS


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("clip", help="clip folder (<data_root>/<dataset>/<index>)")
    parser.add_argument("--corrected", help="corrected copy of CLIP; default: CLIP's own GUI backup")
    parser.add_argument("--psms", nargs="+", default=list(CONTACT_ARMS), help="arms to compare")
    parser.add_argument("--json", action="store_true", help="print the figures as JSON")
    args = parser.parse_args(argv)
    try:
        report = contact_accuracy.clip_accuracy(args.clip, args.corrected, args.psms)
    except ClipError as err:
        print(f"contact_accuracy: error: {err}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(contact_accuracy.report_dict(report), indent=2))
    else:
        print(contact_accuracy.format_report(report))
    return 0


if __name__ == "__main__":
    sys.exit(main())
