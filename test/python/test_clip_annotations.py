"""One annotation parser (surgsync.clip.annotations): the reader, the validator and the annotation
tool's label files accept and reject the same files."""
import json

import pytest

from surgsync.annotate.labels import LABEL_FILES_BY_KIND
from surgsync.clip import ClipFormatError, RawClip, annotations, validate_clip
from surgsync.clip.annotations import AnnotationKind

from test_clip import write_clip

# (kind, file content, typed value or None where the format forbids the file)
CASES = [
    (AnnotationKind.CONTACT, {"PSM1": 1, "PSM2": 0}, {"PSM1": 1, "PSM2": 0}),
    (AnnotationKind.CONTACT, {"PSM1": True, "PSM2": 0, "PSM3": 1}, {"PSM1": 1, "PSM2": 0}),
    (AnnotationKind.CONTACT, {"PSM1": None, "PSM2": 0}, None),
    (AnnotationKind.CONTACT, {"PSM1": 2, "PSM2": 0}, None),
    (AnnotationKind.CONTACT, {"PSM2": 0}, None),
    (AnnotationKind.CONTACT, [0, 1], None),
    (AnnotationKind.PHASE, {"phase": "3"}, "3"),
    (AnnotationKind.PHASE, {"phase": None}, None),
    (AnnotationKind.PHASE, {"phase": "None"}, None),
    (AnnotationKind.PHASE, {"phase": 3}, None),
    (AnnotationKind.STEP, {"phase": "3"}, None),
    (AnnotationKind.STEP, {"step": "41"}, "41"),
    (AnnotationKind.GESTURE, {"gesture": {"PSM1": "G2", "PSM2": None}}, {"PSM1": "G2", "PSM2": None}),
    (AnnotationKind.GESTURE, {"gesture": {"PSM1": "G2"}}, {"PSM1": "G2", "PSM2": None}),
    (AnnotationKind.GESTURE, {"gesture": {"PSM1": "None"}}, None),
    (AnnotationKind.GESTURE, {"gesture": {"PSM1": 5}}, None),
    (AnnotationKind.GESTURE, {"gesture": "G2"}, None),
]
# A null phase/step is a valid file; these contents are the ones the format forbids.
FORBIDDEN = {i for i, (kind, content, value) in enumerate(CASES)
             if value is None and not (kind in (AnnotationKind.PHASE, AnnotationKind.STEP)
                                       and isinstance(content, dict) and content.get(kind.value, 0) is None)}


@pytest.fixture(scope="module")
def clip_path(tmp_path_factory):
    return write_clip(tmp_path_factory.mktemp("annotations"), frames=2)


@pytest.mark.parametrize("case", range(len(CASES)))
def test_reader_validator_and_label_files_agree(clip_path, case):
    kind, content, value = CASES[case]
    forbidden = case in FORBIDDEN
    path = kind.path(clip_path, 1)
    existed = path.exists()
    original = path.read_bytes() if existed else None
    path.parent.mkdir(exist_ok=True)
    path.write_text(json.dumps(content))
    try:
        clip = RawClip(clip_path)
        read = {AnnotationKind.CONTACT: clip.contact, AnnotationKind.PHASE: clip.phase,
                AnnotationKind.STEP: clip.step, AnnotationKind.GESTURE: clip.gesture}[kind]
        codes = {i.code for i in validate_clip(clip_path, check_images=False)}
        label_file = LABEL_FILES_BY_KIND[kind.value]
        if forbidden:
            with pytest.raises(ClipFormatError, match=str(path.name)):
                read(1)
            with pytest.raises(ClipFormatError):
                label_file.parse(content)
            assert ("E_CONTACT" if kind is AnnotationKind.CONTACT else "E_LABEL") in codes
        else:
            assert read(1) == value
            assert annotations.parse(kind, content) == value
            assert not codes & {"E_CONTACT", "E_LABEL"}
            expected = tuple(value[a] for a in ("PSM1", "PSM2")) if isinstance(value, dict) else (value,)
            assert label_file.parse(content) == expected
    finally:
        if existed:
            path.write_bytes(original)
        else:
            path.unlink()


def test_a_frame_reads_as_one_typed_record(clip_path):
    frame = RawClip(clip_path).frame_annotations(1)
    assert frame == annotations.FrameAnnotations(contact={"PSM1": 1, "PSM2": 0}, phase=None, step=None,
                                                 gesture=None)
    assert annotations.read_frame(clip_path, 0).contact == {"PSM1": 0, "PSM2": 0}


def test_a_missing_annotation_is_a_clip_error_naming_the_file(clip_path, tmp_path):
    with pytest.raises(annotations.ClipError, match="99.json is missing"):
        annotations.read(clip_path, AnnotationKind.PHASE, 99)


def test_the_validator_reports_every_contact_problem_of_a_file_once(clip_path):
    path = AnnotationKind.CONTACT.path(clip_path, 0)
    original = path.read_bytes()
    path.write_text('{"PSM1": null, "PSM2": 7}')
    try:
        issues = [i for i in validate_clip(clip_path, check_images=False) if i.code == "E_CONTACT"]
    finally:
        path.write_bytes(original)
    assert len(issues) == 1
    assert "PSM1 is null" in issues[0].message and "PSM2 is 7" in issues[0].message
