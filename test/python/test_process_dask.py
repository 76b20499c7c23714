"""Stages on a dask.distributed cluster (--scheduler) give the same outputs as one process."""
import pytest

import clip_factory as factory
from surgsync.process import pipeline
from surgsync.process.config import load_config
from surgsync.process.errors import ProcessError
from surgsync.process.executor import run_cluster

distributed = pytest.importorskip("distributed", reason="python3-distributed is not installed")
# tornado 6.2 under distributed 2022.12 (Debian 12) warns about its own event-loop set-up
pytestmark = pytest.mark.filterwarnings("ignore:make_current is deprecated:DeprecationWarning")


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None,
                                  silence_logs=40) as local:
        yield local


def test_stages_on_a_cluster_match_the_serial_run(tmp_path, cluster):
    on_cluster = factory.make_clip(tmp_path, frames=4)
    serial = factory.make_clip(tmp_path, frames=4)
    config = load_config(overrides={"workers": 1, "progress": False})
    pipeline.process_clip(serial, config, ["quality", "flow", "depth"])
    outcome = pipeline.process_clip(on_cluster, config, ["quality", "flow", "depth"],
                                    scheduler=cluster.scheduler_address)
    assert set(outcome) == {"rectify", "quality", "flow", "depth"}
    assert outcome["quality"]["frames"] == 4 and not outcome["quality"]["skipped"]
    for name in ("preprocess/quality/sharpness.csv", "preprocess/flow/left/flow/2.npy",
                 "preprocess/depth/depth/3.npy", "preprocess/rectify/right/0.png"):
        assert (on_cluster / name).read_bytes() == (serial / name).read_bytes(), name


def test_command_line_scheduler_option(tmp_path, cluster):
    clip = factory.make_clip(tmp_path, frames=2)
    assert pipeline.main([str(clip), "--stages", "quality", "--scheduler", cluster.scheduler_address, "--quiet"]) == 0
    assert pipeline.read_marker(clip, "quality")["frames"] == 2


def test_unreachable_scheduler_is_a_clear_error():
    with pytest.raises(ProcessError, match="cannot connect to the dask scheduler"):
        list(run_cluster(lambda context, task: task, None, [1], "tcp://127.0.0.1:9", connect_timeout_s=1))
