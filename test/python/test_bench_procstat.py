"""surgsync.bench.procstat: /proc parsing, process trees, CPU and memory of a tree, bytes on disk."""
import os
import subprocess
import sys

import pytest

from surgsync.bench.procstat import (CLOCK_TICKS_PER_S, ProcStat, TreeMonitor, TreeUsage, bytes_on_disk,
                                     descendants, parse_proc_stat, parse_vm_hwm_bytes)


def stat_line(pid, command, ppid, utime, stime):
    # 52 fields as the kernel writes them; only pid, comm, ppid, utime, stime matter here
    rest = ["S", str(ppid)] + ["0"] * 9 + [str(utime), str(stime)] + ["0"] * 37
    return f"{pid} ({command}) " + " ".join(rest) + "\n"


def test_stat_parsing_survives_commands_with_spaces_and_parentheses():
    stat = parse_proc_stat(stat_line(42, "odd ) name (x", 7, 150, 50))
    assert stat == ProcStat(pid=42, command="odd ) name (x", ppid=7, cpu_ticks=200, system_ticks=50)


def test_stat_of_this_process_reads_real_fields():
    with open(f"/proc/{os.getpid()}/stat") as f:
        stat = parse_proc_stat(f.read())
    assert stat.pid == os.getpid() and stat.ppid == os.getppid()


def test_vm_hwm_in_bytes_and_zero_without_it():
    assert parse_vm_hwm_bytes("Name:\tx\nVmPeak:\t 900 kB\nVmHWM:\t  1234 kB\nVmRSS:\t 10 kB\n") == 1234 * 1024
    assert parse_vm_hwm_bytes("Name:\tkthreadd\nState:\tS\n") == 0
    with pytest.raises(ValueError, match="unit"):
        parse_vm_hwm_bytes("VmHWM:\t 1 MB\n")


def test_descendants_follow_the_tree_and_nothing_else():
    parent_of = {1: 0, 10: 1, 11: 10, 12: 10, 13: 12, 20: 1, 21: 20}
    assert descendants(10, parent_of) == {10, 11, 12, 13}
    assert descendants(13, parent_of) == {13}


def test_monitor_sums_the_tree_excludes_the_launcher_and_keeps_the_last_values():
    table = {1: ProcStat(1, "init", 0, 5), 100: ProcStat(100, "roslaunch", 1, 30),
             101: ProcStat(101, "recorder", 100, 40), 102: ProcStat(102, "writer", 101, 10),
             200: ProcStat(200, "other", 1, 999)}
    hwm = {100: 50, 101: 400, 102: 100}
    monitor = TreeMonitor(100, rescan_polls=2, read_table=lambda: dict(table),
                          read_stat=lambda pid: table.get(pid), read_hwm=lambda pid: hwm.get(pid, 0))
    monitor.poll()  # full scan
    table[101] = ProcStat(101, "recorder", 100, 90)
    monitor.poll()  # known pids only
    del table[102]  # the writer exited: its last values stay counted
    monitor.poll()
    usage = monitor.usage
    assert usage.cpu_s(exclude=[100]) == pytest.approx((90 + 10) / CLOCK_TICKS_PER_S)
    assert usage.peak_rss_sum_bytes(exclude=[100]) == 500
    assert usage.processes(exclude=[100]) == {101: "recorder", 102: "writer"}


def test_usage_splits_the_kernel_share_and_sums_processes_of_one_command():
    usage = TreeUsage()
    usage.update(ProcStat(1, "nodelet", 0, 300, system_ticks=120), 0)
    usage.update(ProcStat(2, "nodelet", 1, 100, system_ticks=30), 0)
    usage.update(ProcStat(3, "dvrk_sim", 1, 50, system_ticks=5), 0)
    assert usage.system_s() == pytest.approx(155 / CLOCK_TICKS_PER_S)
    assert usage.system_s(exclude=[1]) == pytest.approx(35 / CLOCK_TICKS_PER_S)
    assert usage.cpu_s_by_command(exclude=[3]) == {"nodelet": pytest.approx(400 / CLOCK_TICKS_PER_S)}


def test_monitor_measures_a_real_busy_child():
    busy = "import time\nt = time.process_time()\nwhile time.process_time() - t < 0.3: pass\ntime.sleep(0.3)"
    child = subprocess.Popen([sys.executable, "-c", busy])
    with TreeMonitor(child.pid, period_s=0.02) as monitor:
        child.wait()
    assert monitor.usage.cpu_s() >= 0.25
    assert monitor.usage.peak_rss_sum_bytes() > 1_000_000


def test_bytes_on_disk_counts_files_below_a_folder(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "x.bin").write_bytes(b"1" * 5000)
    (tmp_path / "y.bin").write_bytes(b"2" * 10)
    disk = bytes_on_disk(tmp_path)
    assert disk["apparent"] == 5010 and disk["files"] == 2
    assert disk["allocated"] >= 5000  # whole blocks
    assert bytes_on_disk(tmp_path / "y.bin")["apparent"] == 10
