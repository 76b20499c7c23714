"""The raw clip format (SurgSync's released dataset layout): schema, writer, reader, validator.

    from surgsync.clip import ClipWriter, RawClip, validate_clip
"""
from .calibration import (CameraCalibration, camera_yaml_dict, dump_camera_yaml, hand_eye_files_dict,
                          read_camera_yaml, read_hand_eye, read_stereo_json, stereo_params_dict)
from .errors import ClipError, ClipExistsError, ClipFormatError
from .reader import RawClip, frame_indices
from .schema import (Variant, contact_record, gesture_record, kinematic_record, meta_data_record,
                     parse_kinematic_record, parse_time_syn, phase_record, stamp_from_dict, stamp_to_dict,
                     step_record, time_syn_record)
from .validate import Severity, ValidationIssue, errors, validate_clip
from .writer import ClipWriter, encode_png, next_clip_dir

__all__ = [name for name in dir() if not name.startswith("_")]
