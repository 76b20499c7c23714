"""Skill assessment end to end on a tiny simulated study (make test): clips written through
surgsync.clip from the simulator's Python mirror with operator profiles, scores from the profiles,
one epoch of the multi-path model (with a visual path from a random small ResNet checkpoint) and
the tree baseline. Checks shapes, fold stratification and finite outputs, not a score level: the
full study (docs/skill_assessment.md) is the measured result."""
import json

import numpy as np
import pytest

from clip_factory import _sim_topics
from surgsync.clip import ClipWriter, kinematic_record, meta_data_record, schema, time_syn_record
from surgsync.sim.trajectory import arm_state, operator_profile
from surgsync.skill import features, folds, run
from surgsync.skill.scores import GRS_ITEMS, ScoreError, grs_scores, write_scores_csv
from surgsync.skill.study import SKILL_LEVEL_NAMES, plan_study

T0_NS = 1_796_000_000_000_000_000
FRAME_NS = 33_333_333
LEVELS = ("novice", "expert")


def _write_clip(root, user, level, frames, gestures=False):
    profile = operator_profile(level, user)
    rng = np.random.default_rng(user)
    with ClipWriter.create(root, "online") as writer:
        for i in range(frames):
            left_ns = T0_NS + user * 10**12 + i * FRAME_NS
            sample_ns = left_ns // 1_000_000 * 1_000_000
            kinematics, stamps = {}, {}
            for arm in schema.REQUIRED_ARMS:
                topics = _sim_topics(arm, arm_state(arm, sample_ns, seed=user, profile=profile))
                kinematics[arm] = kinematic_record(arm, topics, 1000.0)
                stamps[arm] = {topic: sample_ns for topic in topics}
            gesture = {"PSM1": "G1" if i < frames // 2 else "G3", "PSM2": None} if gestures else None
            writer.write_frame(i, kinematics=kinematics,
                               time_syn=time_syn_record({"left": left_ns}, stamps), contact={},
                               images={"left": rng.integers(0, 255, (24, 32, 3), np.uint8)},
                               gesture=gesture)
        writer.finalize(meta_data_record(user_id=f"u{user}", skill_level=SKILL_LEVEL_NAMES[level],
                                         case_type="Digital Simulation", task="suturing"))
    scores = grs_scores(profile, noise_seed=user)
    return dict(scores, clip=str(writer.path.relative_to(root)), user_id=f"u{user}",
                skill_level=SKILL_LEVEL_NAMES[level], task="suturing")


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    root = tmp_path_factory.mktemp("skill_study")
    rows = [_write_clip(root, user, LEVELS[user % 2], 72, gestures=user == 0) for user in range(8)]
    write_scores_csv(root / "scores.csv", rows)
    return root, rows


def test_streams_have_the_paper_shapes(study):
    root, rows = study
    with_gestures = features.load_clip(root / rows[0]["clip"], window_frames=24)
    plain = features.load_clip(root / rows[1]["clip"], window_frames=24)
    assert with_gestures.kinematics.shape == (72, 14) and with_gestures.gestures.shape == (72, 14)
    assert np.isfinite(plain.kinematics).all()
    # jaw openings, as the simulator moved them
    state = arm_state("PSM2", (T0_NS + 10**12) // 1_000_000 * 1_000_000, seed=1,
                      profile=operator_profile("expert", 1))
    assert plain.kinematics[0, 13] == pytest.approx(state.jaw_position_rad)
    # gesture annotations: one-hot G1 then G3, and the segments follow them
    assert with_gestures.segment_source == "gesture" and with_gestures.segments == [(0, 36), (36, 72)]
    assert with_gestures.gestures[0, 0] == 1 and with_gestures.gestures[-1, 2] == 1
    assert with_gestures.gestures.sum() == 72
    # none: zeros, fixed windows
    assert plain.segment_source == "window" and plain.gestures.sum() == 0
    assert plain.segments[0] == (0, 24) and plain.segments[-1] == (48, 72)


def test_folds_keep_users_whole_and_mix_levels():
    rows = [{"user_id": f"u{u}", "skill_level": LEVELS[u % 2], "grs_total": 6 + u}
            for u in range(8) for _ in range(3)]
    fold_sets = folds.stratified_folds(rows, 4)
    assert sorted(i for f in fold_sets for i in f) == list(range(len(rows)))
    for fold in fold_sets:
        assert len({rows[i]["user_id"] for i in fold}) == 2
        assert {rows[i]["skill_level"] for i in fold} == set(LEVELS)
    with pytest.raises(folds.FoldError, match="at least 4 users"):
        folds.stratified_folds(rows[:9], 4)


def test_study_plan_balances_levels_and_tasks():
    clips = plan_study(2, ["suturing", "knot_tying"])
    assert len(clips) == 12 and len({c.user_id for c in clips}) == 6
    assert len({c.trajectory_seed for c in clips}) == 12
    assert {c.operator_seed for c in clips if c.user_id == "sim_user_01"} == {1001}


def test_one_epoch_end_to_end_with_visual_path(study, tmp_path, capsys):
    torch = pytest.importorskip("torch")
    torchvision = pytest.importorskip("torchvision")
    root, rows = study
    checkpoint = tmp_path / "resnet18_random.pth"
    torch.manual_seed(0)
    torch.save(torchvision.models.resnet18().state_dict(), checkpoint)
    out = tmp_path / "run.json"
    code = run.main([str(root), "--epochs", "1", "--crop-frames", "24", "--resnet-checkpoint",
                     str(checkpoint), "--resnet-arch", "resnet18", "--resnet-image-size", "32",
                     "--json", str(out)])
    printed = capsys.readouterr().out
    assert code == 0, printed
    assert "data: 8 clips of 8 users" in printed and str(root) in printed
    result = json.loads(out.read_text())
    assert [f["clips"] for f in result["folds"]] == [2, 2, 2, 2]
    assert set(result["results"]) == {"kinematic path", "multi-path (kin+ges+vis)",
                                      "baseline: trees on motion"}
    for name, scores in result["results"].items():
        assert len(scores["srocc"]) == 4
        assert all(v is None or -1 <= v <= 1 for v in scores["srocc"])
        assert len(scores["predictions"]) == 8
        assert all(np.isfinite(p["predicted_total"]) for p in scores["predictions"].values())
    assert result["hyper_parameters"]["epochs"] == 1 and result["seed"] == 0
    cached = list(root.glob("online/*/preprocess/skill_visual/resnet18_*.npy"))
    assert len(cached) == 8 and np.load(cached[0]).shape == (72, 512)


def test_bad_input_is_a_clear_error(study, tmp_path, capsys):
    root, _ = study
    assert run.main([str(root), "--scores", str(tmp_path / "missing.csv")]) == 1
    assert "no such scores file" in capsys.readouterr().err
    (tmp_path / "bad.csv").write_text("clip,user_id\nonline/0,u0\n")
    assert run.main([str(root), "--scores", str(tmp_path / "bad.csv")]) == 1
    assert "missing column" in capsys.readouterr().err
    assert run.main([str(root), "--resnet-checkpoint", str(tmp_path / "none.pth")]) == 1
    assert "no such ResNet checkpoint" in capsys.readouterr().err
    with pytest.raises(ScoreError):
        grs_scores(operator_profile("none"), 0)
    assert GRS_ITEMS[0] == "respect_for_tissue"


def test_motion_channels_and_centring():
    from surgsync.skill.model import centre
    kinematics = np.zeros((3, 14), np.float32)
    kinematics[:, 6:9] = [[3, 4, 0], [0, 0, 0], [0, 0, 0]]   # PSM1 velocity
    kinematics[:, 12] = [0.1, 0.5, 0.2]                      # PSM1 jaw
    channels = features.motion_channels(kinematics)
    np.testing.assert_allclose(channels[:, 0], [5, 0, 0])           # |v|
    np.testing.assert_allclose(channels[:, 2], [0, 5, 0])           # |dv|
    np.testing.assert_allclose(channels[:, 4], [0, 0.4, 0.3], atol=1e-6)  # |d jaw|
    kinematics[:, 0] = [1, 2, 3]
    centred = centre([kinematics, np.ones((3, 2))], 6)
    np.testing.assert_allclose(centred[0][:, 0], [-1, 0, 1])
    assert centred[0][0, 12] == pytest.approx(0.1) and kinematics[0, 0] == 1  # a copy
